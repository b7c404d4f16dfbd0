"""A block's code as statement objects: the form the block passes work on.

A block's source (emu/z80/blocks.py writes it from the handler templates) is
parsed once with :mod:`ast` into a list of statements:

* :class:`Assign` ``a = b = value`` (``targets``: names, or a tuple of names
  ``d, e = e, d``), :class:`AugAssign` ``t += 4``;
* :class:`Do` an expression run for what it does (a call: ``write_slow(ea, v)``,
  ``io_write(port, a, t_base + t + 10)``);
* :class:`Exit` ``return`` / ``continue`` (``kind``), the end of a path;
* :class:`If` ``test``, ``body``, ``orelse`` (an ``elif`` is an If alone in
  orelse), :class:`Loop` ``while True:`` and its body;
* :class:`Mark` where an instruction of a path begins (it compiles to
  nothing): the passes that look from one instruction to the next
  (``segments``) find the path's instructions by them.

Each statement answers what the passes ask (worked out from its ast, once):
the names it loads and stores anywhere in it (``loads``, ``stores``),
whether it calls out of the CPU (``calls_out``: the bus, a port, the
invalidation of code) and whether a path leaves the block in it
(``exits``).  Expressions stay ``ast`` nodes; passes build new statements
rather than change one in place.  :func:`unparse` writes the list back as
Python source (``ast.unparse``).
"""

from __future__ import annotations

import ast
import copy
import weakref

from emu.z80 import lookups as _lookups

#: The calls that leave the CPU: the bus's hooks and write path, the ports,
#: the invalidation of compiled code.
CALLOUTS = frozenset(("bus_read", "bus_write", "io_read", "io_write", "invalidate", "write_slow"))
#: The source location every node the IR makes gets, so the block compiles
#: from its ast without a pass that fills locations in (the parsed nodes keep theirs).
LOCATION = {"lineno": 1, "col_offset": 0, "end_lineno": 1, "end_col_offset": 0}


class Stmt:
    """One statement; subclasses say what it holds."""

    # _node: the ast statement it was parsed from, when it is a simple
    # statement of a cached line (to_ast gives that node again)
    __slots__ = ("_loads", "_stores", "_calls_out", "_node")

    def expressions(self) -> list[ast.AST]:
        """Its own expression nodes (not those of nested statements)."""
        return []

    def bodies(self) -> list[list["Stmt"]]:
        """Its nested statement lists."""
        return []

    def _summarise(self) -> None:
        loads, stores = set(), set()
        if type(self) is Assign:        # (its targets without the nodes expressions() makes)
            stack = [self.value]
            for target in self.targets:
                if type(target) is str:
                    stores.add(target)
                elif type(target) is tuple:
                    stores.update(target)
                else:
                    stack.append(target)    # memory[ea]: the names it reads
        else:
            stack = list(self.expressions())
        calls = _names_in(stack, loads, stores)
        if type(self) is AugAssign:
            loads.add(self.target)
            stores.add(self.target)
        for body in self.bodies():
            for statement in body:
                loads |= statement.loads
                stores |= statement.stores
                calls = calls or statement.calls_out
        self._loads, self._stores, self._calls_out = frozenset(loads), frozenset(stores), calls

    @property
    def loads(self) -> frozenset:
        """Every name it reads, at any depth."""
        try:
            return self._loads
        except AttributeError:
            self._summarise()
            return self._loads

    @property
    def stores(self) -> frozenset:
        """Every name it assigns, at any depth."""
        try:
            return self._stores
        except AttributeError:
            self._summarise()
            return self._stores

    @property
    def calls_out(self) -> bool:
        try:
            return self._calls_out
        except AttributeError:
            self._summarise()
            return self._calls_out

    def mentions(self, name: str) -> bool:
        return name in self.loads or name in self.stores

    @property
    def exits(self) -> bool:
        """Whether a path leaves the block (or goes round its loop) in it."""
        return any(s.exits for body in self.bodies() for s in body)


def _names_in(stack: list[ast.AST], loads: set, stores: set) -> bool:
    """Add the names the nodes on ``stack`` (and under them) read to
    ``loads`` and assign to ``stores``; whether any calls out of the CPU
    (CALLOUTS).  ast.walk without its generators (a block has thousands of
    nodes); ``stack`` is used up."""
    calls = False
    while stack:
        node = stack.pop()
        kind = type(node)
        if kind is ast.Name:
            (stores if type(node.ctx) is ast.Store else loads).add(node.id)
            continue
        if kind is ast.Constant:
            continue
        if kind is ast.Call and type(node.func) is ast.Name and node.func.id in CALLOUTS:
            calls = True
        for field in node._fields:
            value = getattr(node, field, None)
            if type(value) is list:
                stack.extend(v for v in value if isinstance(v, ast.AST))
            elif isinstance(value, ast.AST):
                stack.append(value)
    return calls


def expression_summary(expr: ast.expr) -> tuple[frozenset, bool]:
    """The names an expression mentions and whether it calls out of the CPU,
    remembered per node (ir.parse gives every use of an ``if`` test the same
    node; at most MAX_CACHED_LINES kept, then cleared)."""
    seen = _EXPRESSIONS.get(expr)
    if seen is None:
        if len(_EXPRESSIONS) > MAX_CACHED_LINES:
            _EXPRESSIONS.clear()
        names: set = set()
        calls = _names_in([expr], names, names)
        seen = _EXPRESSIONS[expr] = (frozenset(names), calls)
    return seen


_EXPRESSIONS: dict[ast.expr, tuple[frozenset, bool]] = {}


class Assign(Stmt):
    """``targets[0] = targets[1] = ... = value``; a target is a name (str),
    a tuple of names (tuple of str) or an element of an array (an
    ast.Subscript: ``memory[ea]``)."""

    __slots__ = ("targets", "value")

    def __init__(self, targets, value: ast.expr) -> None:
        self.targets = list(targets)
        self.value = value

    def target_names(self) -> list[str]:
        out = []
        for target in self.targets:
            if isinstance(target, tuple):
                out += list(target)
            elif isinstance(target, str):
                out.append(target)
        return out

    def expressions(self):
        return [self.value] + [_target_node(t) for t in self.targets]

    def __repr__(self) -> str:
        return f"Assign({unparse([self])!r})"


class AugAssign(Stmt):
    """``target op= value``."""

    __slots__ = ("target", "op", "value")

    def __init__(self, target: str, op: ast.operator, value: ast.expr) -> None:
        self.target, self.op, self.value = target, op, value

    def expressions(self):
        return [self.value]

    def __repr__(self) -> str:
        return f"AugAssign({unparse([self])!r})"


class Do(Stmt):
    """An expression statement (a call)."""

    __slots__ = ("expr",)

    def __init__(self, expr: ast.expr) -> None:
        self.expr = expr

    def expressions(self):
        return [self.expr]

    def __repr__(self) -> str:
        return f"Do({unparse([self])!r})"


class Exit(Stmt):
    """``return [value]`` or ``continue``: where a path leaves the block (or
    goes round its loop)."""

    __slots__ = ("kind", "value")

    def __init__(self, kind: str, value: ast.expr | None = None) -> None:
        self.kind, self.value = kind, value

    def expressions(self):
        return [] if self.value is None else [self.value]

    @property
    def exits(self) -> bool:
        return True

    def __repr__(self) -> str:
        return f"Exit({unparse([self])!r})"


class Mark(Stmt):
    """Where an instruction of a path begins (``addr``), and what it is to
    the passes that look along a path: ``kind`` PLAIN (it goes on to the
    next instruction on this level), FORK (a branch whose taken path is
    nested under it) or LAST (the path's last instruction, or one that sets
    PC itself).  Written as ``__mark__(addr, kind)`` by the block's writer;
    it compiles to nothing."""

    __slots__ = ("addr", "kind")
    PLAIN, FORK, LAST = 0, 1, 2

    def __init__(self, addr: int, kind: int) -> None:
        self.addr, self.kind = addr, kind

    def __repr__(self) -> str:
        return f"Mark({self.addr:04X}, {self.kind})"


def segments(body: list[Stmt]):
    """The instructions of the path on this level: (Mark, its statements)
    for each Mark in ``body``, in order (statements before the first Mark
    belong to no instruction of this path)."""
    out = []
    for statement in body:
        if isinstance(statement, Mark):
            out.append((statement, []))
        elif out:
            out[-1][1].append(statement)
    return out


class If(Stmt):
    __slots__ = ("test", "body", "orelse")

    def __init__(self, test: ast.expr, body: list, orelse: list | None = None) -> None:
        self.test, self.body, self.orelse = test, list(body), list(orelse or [])

    def expressions(self):
        return [self.test]

    def bodies(self):
        return [self.body, self.orelse]

    def __repr__(self) -> str:
        return f"If({ast.unparse(self.test)!r}, {len(self.body)} + {len(self.orelse)})"


class Loop(Stmt):
    """``while True:`` (the block's loop: a pass per round)."""

    __slots__ = ("body",)

    def __init__(self, body: list) -> None:
        self.body = list(body)

    def bodies(self):
        return [self.body]

    def __repr__(self) -> str:
        return f"Loop({len(self.body)})"


def rebuilt(statement: Stmt, bodies: list[list[Stmt]], test: ast.expr | None = None) -> Stmt:
    """``statement`` (an If or a Loop) with its nested bodies replaced by
    ``bodies`` (and an If's test by ``test``, if given): the statement
    itself when every body holds the same statements and the test is the
    same node, so what it knows of itself (loads, stores) is kept."""
    same = all(_same_items(new, old) for new, old in zip(bodies, statement.bodies()))
    if isinstance(statement, If):
        test = statement.test if test is None else test
        return statement if same and test is statement.test else If(test, *bodies)
    return statement if same else Loop(*bodies)


def _target_node(target) -> ast.expr:
    if isinstance(target, ast.Subscript):
        return target
    if isinstance(target, tuple):
        return ast.Tuple([ast.Name(n, ast.Store(), **LOCATION) for n in target], ast.Store(), **LOCATION)
    return ast.Name(target, ast.Store(), **LOCATION)


def _target(node: ast.expr):
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Tuple) and all(isinstance(e, ast.Name) for e in node.elts):
        return tuple(e.id for e in node.elts)
    if isinstance(node, ast.Subscript):
        return node                 # memory[ea] = v: a store into an array
    raise ValueError(f"a target the block IR does not hold: {ast.unparse(node)}")


def from_ast(nodes: list[ast.stmt]) -> list[Stmt]:
    out: list[Stmt] = []
    for node in nodes:
        if isinstance(node, ast.Assign):
            out.append(Assign([_target(t) for t in node.targets], node.value))
        elif isinstance(node, ast.AugAssign) and isinstance(node.target, ast.Name):
            out.append(AugAssign(node.target.id, node.op, node.value))
        elif isinstance(node, ast.Expr):
            value = node.value
            if (isinstance(value, ast.Call) and isinstance(value.func, ast.Name)
                    and value.func.id == "__mark__"):
                out.append(Mark(*(arg.value for arg in value.args)))
            else:
                out.append(Do(value))
        elif isinstance(node, ast.Return):
            out.append(Exit("return", node.value))
        elif isinstance(node, ast.Continue):
            out.append(Exit("continue"))
        elif isinstance(node, ast.If):
            out.append(If(node.test, from_ast(node.body), from_ast(node.orelse)))
        elif isinstance(node, ast.While) and isinstance(node.test, ast.Constant) and node.test.value is True \
                and not node.orelse:
            out.append(Loop(from_ast(node.body)))
        else:
            raise ValueError(f"a statement the block IR does not hold: {ast.unparse(node)}")
    return out


def to_ast(statements: list[Stmt]) -> list[ast.stmt]:
    out: list[ast.stmt] = []
    for s in statements:
        if isinstance(s, Mark):
            continue
        try:
            out.append(s._node)
            continue
        except AttributeError:
            pass
        if isinstance(s, Assign):
            out.append(ast.Assign([_target_node(t) for t in s.targets], s.value, **LOCATION))
        elif isinstance(s, AugAssign):
            out.append(ast.AugAssign(ast.Name(s.target, ast.Store(), **LOCATION), s.op, s.value, **LOCATION))
        elif isinstance(s, Do):
            out.append(ast.Expr(s.expr, **LOCATION))
        elif isinstance(s, Exit):
            out.append(ast.Return(s.value, **LOCATION) if s.kind == "return" else ast.Continue(**LOCATION))
        elif isinstance(s, If):
            out.append(ast.If(s.test, to_ast(s.body) or [ast.Pass(**LOCATION)], to_ast(s.orelse), **LOCATION))
        elif isinstance(s, Loop):
            out.append(ast.While(ast.Constant(True, **LOCATION), to_ast(s.body) or [ast.Pass(**LOCATION)], [],
                                 **LOCATION))
        else:
            raise TypeError(s)
    return out


def parse(source: str) -> list[Stmt]:
    """Block source (statements at the top level) as IR: the same statements
    as ``from_ast(ast.parse(source).body)``, made faster.

    A block's source is mostly lines that recur (the same instruction on
    several paths of its tree, in block after block: over ZEXDOC's first
    blocks one line in nine is new), and ``ast.parse`` spends its time
    making node objects.  So the source is split into statements by its
    indentation: a simple statement's line is parsed once per process
    (_line_statements) and an ``if``/``elif``/``while True`` header's test
    once (_test); each place a line is used gets statement objects of its
    own (the passes tell statements apart by identity), which share the
    line's expression nodes and what it loads and stores.  Anything else
    (a comment, a one-line ``if x: y``, a statement the IR does not hold)
    goes to ``ast.parse`` whole, with the lines under it."""
    lines = [line for line in source.split("\n") if line.strip() and not line.lstrip().startswith("#")]
    if len(_LINES) > MAX_CACHED_LINES:
        _LINES.clear()
        _TESTS.clear()
    return _parse_body(lines, 0, 0)[0]       # (every line is at 0 or under it: the whole source)


#: Lines (and tests) parsed once per process, at most this many of each kept
#: (a line is about 1.5 KB with its nodes and summary: 16,384 are about 25 MB;
#: ZEXDOC's first 33 blocks use 1,285).
MAX_CACHED_LINES = 1 << 14
_LINES: dict[str, tuple] = {}
_TESTS: dict[str, ast.expr] = {}
_COMPOUND = ("if ", "elif ", "else", "while ", "for ", "with ", "try", "except", "finally", "def ", "class ",
             "async ", "match ", "#", "@")


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip(" "))


def _parse_body(lines: list[str], i: int, indent: int) -> tuple[list[Stmt], int]:
    """The statements of lines[i:] indented ``indent``, and the line after them."""
    out: list[Stmt] = []
    n = len(lines)
    while i < n:
        line = lines[i]
        depth = _indent(line)
        if depth < indent:
            break
        text = line[depth:]
        if depth > indent:
            raise ValueError(f"block source indented unexpectedly: {text!r}")
        if not text.startswith(_COMPOUND):
            out += [_fresh(s) for s in _line_statements(text)]
            i += 1
            continue
        head = None
        if text.endswith(":"):
            if text.startswith("if "):
                head = "if"
            elif text == "while True:":
                head = "while"
        if head is None or i + 1 == n or _indent(lines[i + 1]) <= depth:
            statements, i = _whole(lines, i, depth)
            out += statements
            continue
        if head == "while":
            body, i = _parse_body(lines, i + 1, _indent(lines[i + 1]))
            out.append(Loop(body))
            continue
        statement, i = _parse_if(lines, i, depth, text[3:-1])
        out.append(statement)
    return out, i


def _parse_if(lines: list[str], i: int, depth: int, test: str) -> tuple[Stmt, int]:
    """The If whose header (test ``test``) is lines[i], with its elif/else arms."""
    body, i = _parse_body(lines, i + 1, _indent(lines[i + 1]))
    orelse: list[Stmt] = []
    if i < len(lines) and _indent(lines[i]) == depth:
        text = lines[i][depth:]
        nested = i + 1 < len(lines) and _indent(lines[i + 1]) > depth
        if text.startswith("elif ") and text.endswith(":") and nested:
            statement, i = _parse_if(lines, i, depth, text[5:-1])
            orelse = [statement]
        elif text == "else:" and nested:
            orelse, i = _parse_body(lines, i + 1, _indent(lines[i + 1]))
        elif text.startswith(("elif", "else")):
            raise ValueError(f"block source: an arm the IR parser does not hold: {text!r}")
    return If(_test(test), body, orelse), i


def _whole(lines: list[str], i: int, depth: int) -> tuple[list[Stmt], int]:
    """A statement the line cache does not take (lines[i] and the lines under
    it, with its elif/else arms), parsed whole by ast.parse."""
    j = i + 1
    while j < len(lines) and (_indent(lines[j]) > depth
                              or lines[j][depth:].startswith(("elif", "else", "except", "finally"))):
        j += 1
    text = "\n".join(line[depth:] for line in lines[i:j])
    return from_ast(ast.parse(text).body), j


def _line_statements(text: str) -> tuple:
    """The statements of one simple line, parsed once (their summaries made)."""
    statements = _LINES.get(text)
    if statements is None:
        nodes = ast.parse(text).body
        statements = tuple(from_ast(nodes))
        for statement, node in zip(statements, nodes):
            statement.loads                     # (summarised once, for every place it is used)
            if not isinstance(statement, Mark):
                statement._node = node          # (to_ast gives it back: passes never change a statement)
        _LINES[text] = statements
    return statements


def _test(text: str) -> ast.expr:
    node = _TESTS.get(text)
    if node is None:
        node = _TESTS[text] = ast.parse(text, mode="eval").body
    return node


def _fresh(statement: Stmt) -> Stmt:
    """A statement object of its own for one place ``statement``'s line is
    used: its fields and summary shared, its identity new."""
    new = object.__new__(type(statement))
    for cls in type(statement).__mro__:
        for slot in getattr(cls, "__slots__", ()):
            try:
                setattr(new, slot, getattr(statement, slot))
            except AttributeError:
                pass
    if type(new) is Assign:
        new.targets = list(new.targets)
    return new


def compile_function(statements: list[Stmt], name_: str, cells: list[str], filename: str,
                     lookups: frozenset = frozenset()):
    """The code object of ``def name_():`` running ``statements``, a closure
    over ``cells`` (made inside a factory that declares them), compiled from
    the ast (no source text); with the wraps and words ``lookups`` names
    as table lookups (lookup_forms)."""
    loc = LOCATION
    no_args = ast.arguments(posonlyargs=[], args=[], vararg=None, kwonlyargs=[], kw_defaults=[],
                            kwarg=None, defaults=[])
    body = to_ast(statements)
    if lookups:
        body = lookup_forms(body, lookups)
    inner = ([ast.Nonlocal(list(cells), **loc)] if cells else []) + (body or [ast.Pass(**loc)])
    outer = []
    if cells:
        outer.append(ast.Assign([ast.Name(c, ast.Store(), **loc) for c in cells], ast.Constant(None, **loc), **loc))
    outer.append(ast.FunctionDef(name_, no_args, inner, [], None, None, **loc))
    outer.append(ast.Return(ast.Name(name_, ast.Load(), **loc), **loc))
    factory = ast.FunctionDef("factory", no_args, outer, [], None, None, **loc)
    module = compile(ast.Module([factory], []), filename, "exec")
    factory_code = next(c for c in module.co_consts if isinstance(c, type(module)))
    return next(c for c in factory_code.co_consts if isinstance(c, type(module)))


# Wraps and words as lookups ------------------------------------------------
#
# The last step before compile (after every pass, which all read the
# arithmetic): ``(x + n) & 0xFFFF`` as ``PLUSn[x]`` (``MINUSn`` for x - n)
# and ``h << 8 | l`` as ``WORDS[h][l]``, the tables of the per-instruction
# handlers (emu/z80/lookups.py): an item of a tuple is an int made once,
# the arithmetic makes new ones.  Only where the
# names hold what the tables are indexed by, at every statement of every
# block: x one of WORD_NAMES (a 16-bit value: each is stored masked or from
# two bytes), h and l of BYTE_NAMES (the byte registers, stored masked).  A
# temporary such as ``v`` (``v = x + y`` may be 1FFFEh) is left alone.

#: Names whose value is 0..FFFFh wherever a block reads them.
WORD_NAMES = frozenset(("pc", "sp", "wz", "ea", "ix", "iy", "port"))
#: Names whose value is 0..FFh wherever a block reads them.
BYTE_NAMES = frozenset(("a", "f", "b", "c", "d", "e", "h", "l"))
#: Each statement or test node's lookup form and the tables it was made
#: for, made once per node: the nodes of a cached line are shared by every
#: block that uses it.  Weak: a node one block's passes built goes, and its
#: entry with it.  (_SAME stands for "the node itself", which a value may
#: not hold: it would keep its own key alive.)
_LOOKUP_FORMS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_SAME = object()


def lookup_forms(nodes: list[ast.stmt], tables: frozenset) -> list[ast.stmt]:
    """``nodes`` with the wraps and words whose tables are in ``tables``
    (names such as PLUS1, MINUS2, WORDS) as lookups.  A node with nothing
    to change is returned itself."""
    return [_lookup_statement(node, tables) for node in nodes]


def _lookup_statement(node: ast.stmt, tables: frozenset) -> ast.stmt:
    kind = type(node)
    if kind is ast.If or kind is ast.While:
        test = _lookup_memo(node.test, tables)
        body = lookup_forms(node.body, tables)
        orelse = lookup_forms(node.orelse, tables)
        if test is node.test and _same_items(body, node.body) and _same_items(orelse, node.orelse):
            return node
        return kind(test, body, orelse, **LOCATION)
    return _lookup_memo(node, tables)


def _same_items(a: list, b: list) -> bool:
    """Whether two lists hold the same objects (statements, nodes), in order."""
    return len(a) == len(b) and all(x is y for x, y in zip(a, b))


def _lookup_memo(node: ast.AST, tables: frozenset) -> ast.AST:
    held = _LOOKUP_FORMS.get(node)
    if held is None or held[0] != tables:
        new = rewrite(node, lambda n: _lookup(n, tables))
        held = _LOOKUP_FORMS[node] = (tables, _SAME if new is node else new)
    return node if held[1] is _SAME else held[1]


def _lookup(node: ast.AST, tables: frozenset):
    """rewrite()'s replace: the lookup form of a wrap or a word, else None."""
    if type(node) is not ast.BinOp:
        return None
    op, left, right = type(node.op), node.left, node.right
    if op is ast.BitAnd and type(right) is ast.Constant and right.value == 0xFFFF \
            and type(left) is ast.BinOp and type(left.left) is ast.Name and left.left.id in WORD_NAMES \
            and type(left.right) is ast.Constant and type(left.right.value) is int \
            and type(left.op) in (ast.Add, ast.Sub):
        table = _lookups.wrap_name("+" if type(left.op) is ast.Add else "-", left.right.value)
        if table in tables:
            return ast.Subscript(name(table), name(left.left.id), ast.Load(), **LOCATION)
    if op is ast.BitOr and _lookups.WORDS_NAME in tables and type(left) is ast.BinOp and type(left.op) is ast.LShift \
            and type(left.left) is ast.Name and left.left.id in BYTE_NAMES \
            and type(left.right) is ast.Constant and left.right.value == 8 \
            and type(right) is ast.Name and right.id in BYTE_NAMES:
        row = ast.Subscript(name(_lookups.WORDS_NAME), name(left.left.id), ast.Load(), **LOCATION)
        return ast.Subscript(row, name(right.id), ast.Load(), **LOCATION)
    return None


def unparse(statements: list[Stmt]) -> str:
    """The IR as Python source."""
    return ast.unparse(ast.Module(to_ast(statements), []))


# Expressions the passes build ----------------------------------------------

def name(identifier: str) -> ast.Name:
    return ast.Name(identifier, ast.Load(), **LOCATION)


def const(value: int) -> ast.Constant:
    return ast.Constant(value, **LOCATION)


def plus(identifier: str, j: int) -> ast.expr:
    """``identifier + j`` (``identifier - |j|`` for j < 0, the name alone for 0)."""
    if j == 0:
        return name(identifier)
    return ast.BinOp(name(identifier), ast.Add() if j > 0 else ast.Sub(), const(abs(j)), **LOCATION)


def masked(expr: ast.expr) -> ast.expr:
    """``expr & 0xFFFF``."""
    return ast.BinOp(expr, ast.BitAnd(), const(0xFFFF), **LOCATION)


def rewrite(node: ast.AST, replace) -> ast.AST:
    """``node`` with ``replace`` applied top-down: ``replace(n)`` returns a
    node to put in n's place (not looked into further), or None to go on
    into n's children.  Nodes nothing changed under are shared, not copied."""
    new = replace(node)
    if new is not None:
        return new
    changed = {}
    for field in node._fields:
        value = getattr(node, field, None)
        if type(value) is list:
            items = [rewrite(v, replace) if isinstance(v, ast.AST) else v for v in value]
            if any(a is not b for a, b in zip(items, value)):
                changed[field] = items
        elif isinstance(value, ast.AST) and not isinstance(value, (ast.expr_context, ast.operator)):
            item = rewrite(value, replace)
            if item is not value:
                changed[field] = item
    if not changed:
        return node
    node = copy.copy(node)
    for field, value in changed.items():
        setattr(node, field, value)
    return node


def same(a: ast.AST | None, b: ast.AST | None) -> bool:
    """Whether two expressions are the same code."""
    if a is None or b is None:
        return a is b
    return ast.dump(a) == ast.dump(b)
