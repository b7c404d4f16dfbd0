"""Register pairs known along a path.

Where the path set both registers of a pair to literals (LD HL,nn; LD H,n;
EX DE,HL carries them), ``h << 8 | l`` (BC and DE too) is replaced by its
value, and a statement ``ea = v`` is dropped where EA already holds v on the
path.  A fact is forgotten at every assignment to its names (at any depth
of a nested statement), nothing is known at the top of a loop, and every
fact is forgotten at a call out of the CPU (nothing there writes a
register, but nothing needs to be trusted).  The two ways of an ``if`` each
start from what was known before it.
"""

from __future__ import annotations

import ast

from emu.z80 import ir

PAIR_OF = {"b": "c", "d": "e", "h": "l"}
REGISTERS = frozenset("abcdehl")


class Facts:
    """What a path knows at a statement: registers holding literals, and
    the value EA holds (while neither EA nor a name in it is assigned)."""

    __slots__ = ("known", "ea", "ea_names")

    def __init__(self, known=None, ea=None) -> None:
        self.known = dict(known or {})
        self.set_ea(ea)

    def set_ea(self, ea) -> None:
        self.ea = ea
        self.ea_names = frozenset() if ea is None else ir.expression_summary(ea)[0]

    def copy(self) -> "Facts":
        return Facts(self.known, self.ea)

    def forget(self, names) -> None:
        for name in names:
            self.known.pop(name, None)
            if self.ea is not None and (name == "ea" or name in self.ea_names):
                self.set_ea(None)


def _pair(node: ast.AST):
    """(hi, lo) for ``hi << 8 | lo`` of a pair, else None."""
    if (isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitOr)
            and isinstance(node.left, ast.BinOp) and isinstance(node.left.op, ast.LShift)
            and isinstance(node.left.left, ast.Name) and isinstance(node.left.right, ast.Constant)
            and node.left.right.value == 8 and isinstance(node.right, ast.Name)
            and PAIR_OF.get(node.left.left.id) == node.right.id):
        return node.left.left.id, node.right.id
    return None


def fold(expr: ast.expr, facts: Facts) -> ast.expr:
    """``expr`` with every pair the path knows as its value."""
    known = facts.known
    if not known:
        return expr

    def replace(node):
        kind = type(node)
        if kind is ast.BinOp:
            pair = _pair(node)
            if pair is not None and pair[0] in known and pair[1] in known:
                return ir.const(known[pair[0]] << 8 | known[pair[1]])
            return None
        if kind is ast.Name or kind is ast.Constant:
            return node
        return None
    return ir.rewrite(expr, replace)


def _may_fold(statement: ir.Stmt, facts: Facts) -> bool:
    """Whether the statement reads both registers of a pair the path knows."""
    known = facts.known
    if len(known) < 2:
        return False                    # (most statements: no pair known at all)
    loads = statement.loads
    for hi, lo in PAIR_OF.items():
        if hi in known and lo in known and hi in loads and lo in loads:
            return True
    return False


def _callout(expr: ast.expr) -> bool:
    """Whether an ``if``'s test calls out of the CPU."""
    return ir.expression_summary(expr)[1]


def run(body: list[ir.Stmt]) -> list[ir.Stmt]:
    return _walk(body, Facts())[0]


def _walk(body: list[ir.Stmt], facts: Facts):
    """(new statements, the facts at the end)."""
    out: list[ir.Stmt] = []
    facts = facts.copy()
    for statement in body:
        if isinstance(statement, ir.Loop):
            inner, _ = _walk(statement.body, Facts())
            out.append(ir.rebuilt(statement, [inner]))
            facts = Facts() if statement.calls_out else facts
            facts.forget(statement.stores)
            continue
        if isinstance(statement, ir.If):
            if _callout(statement.test):
                facts = Facts()
            test = fold(statement.test, facts) if _may_fold(statement, facts) else statement.test
            arms = [_walk(arm, facts)[0] for arm in (statement.body, statement.orelse)]
            out.append(ir.rebuilt(statement, arms, test))
            if statement.calls_out:
                facts = Facts()
            facts.forget(statement.stores)
            continue
        if statement.calls_out:
            out.append(statement)
            facts = Facts()
            continue
        if not isinstance(statement, ir.Assign) or any(isinstance(t, ast.Subscript) for t in statement.targets):
            out.append(_folded(statement, facts))
            facts.forget(statement.stores)
            continue
        value = fold(statement.value, facts) if _may_fold(statement, facts) else statement.value
        targets = statement.targets
        if targets == ["ea"] and ir.same(facts.ea, value):
            continue                            # EA holds it already
        out.append(statement if value is statement.value else ir.Assign(targets, value))
        before = dict(facts.known)
        facts.forget(statement.stores)
        if len(targets) == 1 and isinstance(targets[0], tuple) and isinstance(value, ast.Tuple):
            # d, e, h, l = h, l, d, e (EX DE,HL): what is known goes along
            for name, v in zip(targets[0], value.elts):
                literal = before.get(v.id) if isinstance(v, ast.Name) and v.id in REGISTERS else \
                    v.value if isinstance(v, ast.Constant) and type(v.value) is int else None
                if name in REGISTERS and literal is not None:
                    facts.known[name] = literal
        elif isinstance(value, ast.Constant) and type(value.value) is int:
            for target in targets:
                if isinstance(target, str) and target in REGISTERS:
                    facts.known[target] = value.value
        if targets == ["ea"] and (isinstance(value, ast.Constant) or _pair(value)):
            facts.set_ea(value)
    return out, facts


def _folded(statement: ir.Stmt, facts: Facts) -> ir.Stmt:
    if not _may_fold(statement, facts):
        return statement
    if isinstance(statement, ir.Assign):
        targets = [fold(t, facts) if isinstance(t, ast.Subscript) else t for t in statement.targets]
        return ir.Assign(targets, fold(statement.value, facts))
    if isinstance(statement, ir.AugAssign):
        return ir.AugAssign(statement.target, statement.op, fold(statement.value, facts))
    if isinstance(statement, ir.Do):
        return ir.Do(fold(statement.expr, facts))
    if isinstance(statement, ir.Exit) and statement.value is not None:
        return ir.Exit(statement.kind, fold(statement.value, facts))
    return statement
