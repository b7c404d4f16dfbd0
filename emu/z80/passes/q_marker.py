"""Q's marker stored only where it is seen.

Q is F only directly after an instruction that wrote the flags (``q_at ==
r - 1``: SCF and CCF read it, a lone DD/FD prefix passes it on), so an
instruction's store ``q_at = r + k`` is seen only by the next instruction on
its path, or by whoever runs after an exit that comes before the next
instruction.  Once the next instruction has run, r has passed it and an
older q_at can never equal r - 1 again (r only grows), so the stale value
left in the cell reads as Q = 0, as it should.  So the store is dropped
where, after it, its own instruction neither exits nor mentions Q and the
next instruction (for the path's last plain instruction: everything after
it on the path) does not read Q.  A fork's instruction (its taken path
nested under it) is left alone.
"""

from __future__ import annotations

import ast

from emu.z80 import ir


def _is_store(statement: ir.Stmt) -> bool:
    """``q_at = r`` or ``q_at = r + k``."""
    if not (isinstance(statement, ir.Assign) and statement.targets == ["q_at"]):
        return False
    value = statement.value
    return (isinstance(value, ast.Name) and value.id == "r") or (
        isinstance(value, ast.BinOp) and isinstance(value.op, ast.Add) and isinstance(value.left, ast.Name)
        and value.left.id == "r" and isinstance(value.right, ast.Constant))


def _reads_q(statement: ir.Stmt) -> bool:
    """Whether it mentions Q's marker other than in a store of it (at any depth)."""
    if not statement.mentions("q_at") or _is_store(statement):
        return False
    bodies = statement.bodies()
    if not bodies:
        return True
    own = statement.expressions()
    if any(isinstance(n, ast.Name) and n.id == "q_at" for e in own for n in ast.walk(e)):
        return True
    return any(_reads_q(s) for body in bodies for s in body)


def run(body: list[ir.Stmt]) -> list[ir.Stmt]:
    dropped: set[int] = set()
    _walk(body, dropped)
    return _without(body, dropped)


def _walk(body: list[ir.Stmt], dropped: set) -> None:
    for statement in body:
        for inner in statement.bodies():
            _walk(inner, dropped)
    parts = ir.segments(body)
    plain = [k for k, (mark, _) in enumerate(parts) if mark.kind != ir.Mark.LAST]
    for n, k in enumerate(plain):
        mark, statements = parts[k]
        if mark.kind == ir.Mark.FORK:
            continue
        stores = [i for i, s in enumerate(statements) if _is_store(s)]
        if not stores:
            continue
        i = stores[-1]
        if any(s.exits or s.mentions("q_at") for s in statements[i + 1:]):
            continue
        if n + 1 < len(plain) and plain[n + 1] == k + 1:
            following = parts[k + 1][1]
        else:                               # the path's last plain instruction: all that follows it
            following = [s for _, rest in parts[k + 1:] for s in rest]
        if any(_reads_q(s) for s in following):
            continue
        dropped.add(id(statements[i]))


def _without(body: list[ir.Stmt], dropped: set) -> list[ir.Stmt]:
    out = []
    for statement in body:
        if id(statement) in dropped:
            continue
        if isinstance(statement, (ir.If, ir.Loop)):
            statement = ir.rebuilt(statement, [_without(body, dropped) for body in statement.bodies()])
        out.append(statement)
    return out
