"""SP as the SP cell plus an offset known at compile time along each path.

``sp = (sp - 2) & 0xFFFF`` of a PUSH or CALL and ``+ 2`` of a POP or RET
change a compile-time offset k instead of the cell, and SP reads use it
(``memory[sp - 3]``).  The cell is brought up to date (written back) before
every exit, every pass's ``continue``, every loop, and every statement that
calls out of the CPU, so the bus, devices and the debugger always see the
true SP; a nested body that falls through with another offset writes the
difference back at its end.  Exact as the plain form: the cell stays in
0..FFFFH, so an index SP + j with j < 0 wraps as the address does (the 64K
arrays count from the end), and j > 0 keeps its mask.
"""

from __future__ import annotations

import ast
import copy

from emu.z80 import ir


def run(body: list[ir.Stmt]) -> list[ir.Stmt]:
    """The block with SP held as the cell plus a per-path offset."""
    return _walk(body, 0)[0]


def _offset(node: ast.AST) -> int | None:
    """j for ``sp``, ``sp + j``, ``sp - j``; else None."""
    if isinstance(node, ast.Name) and node.id == "sp":
        return 0
    if (isinstance(node, ast.BinOp) and isinstance(node.left, ast.Name) and node.left.id == "sp"
            and isinstance(node.op, (ast.Add, ast.Sub)) and isinstance(node.right, ast.Constant)
            and type(node.right.value) is int):
        return node.right.value if isinstance(node.op, ast.Add) else -node.right.value
    return None


def _masked_offset(node: ast.AST) -> int | None:
    """j for ``(sp + j) & 0xFFFF`` (j != 0); else None."""
    if (isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitAnd)
            and isinstance(node.right, ast.Constant) and node.right.value == 0xFFFF):
        j = _offset(node.left)
        if j:
            return j
    return None


def index(j: int) -> ast.expr:
    """The subscript for memory at SP + j: a negative index wraps as the
    address does, so only j > 0 needs the mask."""
    return ir.plus("sp", j) if j <= 0 else ir.masked(ir.plus("sp", j))


def _address(j: int) -> ast.expr:
    """SP + j as an address: the cell itself for 0, else masked."""
    return ir.name("sp") if j == 0 else ir.masked(ir.plus("sp", j))


def at(expr: ast.expr, k: int) -> ast.expr:
    """``expr`` reading SP where SP is the cell plus ``k``."""
    if k == 0:
        return expr

    def replace(node):
        kind = type(node)
        if kind is ast.Subscript:
            j = _masked_offset(node.slice)
            if j is None:
                j = _offset(node.slice)
            if j is not None:
                new = copy.copy(node)
                new.value = ir.rewrite(node.value, replace)
                new.slice = index(k + j)
                return new
            return None
        if kind is ast.BinOp:
            j = _masked_offset(node)
            return None if j is None else _address(k + j)
        if kind is ast.Name:
            return _address(k) if node.id == "sp" and type(node.ctx) is ast.Load else node
        if kind is ast.Constant:
            return node
        return None
    return ir.rewrite(expr, replace)


def write_back(k: int) -> ir.Assign:
    """``sp = (sp + k) & 0xFFFF``."""
    return ir.Assign(["sp"], ir.masked(ir.plus("sp", k)))


def _step(statement: ir.Stmt) -> int | None:
    """n for ``sp = (sp + n) & 0xFFFF`` (a push's or pop's step), else None."""
    if isinstance(statement, ir.Assign) and statement.targets == ["sp"]:
        return _masked_offset(statement.value)
    return None


def _rewrite(statement: ir.Stmt, k: int) -> ir.Stmt:
    if k == 0 or "sp" not in statement.loads:
        return statement
    if isinstance(statement, ir.Assign):
        targets = [at(t, k) if isinstance(t, ast.Subscript) else t for t in statement.targets]
        return ir.Assign(targets, at(statement.value, k))
    if isinstance(statement, ir.AugAssign):
        if statement.target == "sp":
            raise AssertionError("sp changed by an augmented assignment")
        return ir.AugAssign(statement.target, statement.op, at(statement.value, k))
    if isinstance(statement, ir.Do):
        return ir.Do(at(statement.expr, k))
    if isinstance(statement, ir.Exit):
        return statement if statement.value is None else ir.Exit(statement.kind, at(statement.value, k))
    raise TypeError(statement)


def _walk(body: list[ir.Stmt], k: int):
    """(new statements, the offset at the end, whether the body ends in an exit)."""
    out: list[ir.Stmt] = []
    ends = False
    for statement in body:
        ends = False
        if isinstance(statement, ir.Loop):
            if k:
                out.append(write_back(k))
                k = 0
            inner, k_inner, inner_ends = _walk(statement.body, 0)
            if not inner_ends and k_inner:
                inner.append(write_back(k_inner))
            out.append(ir.rebuilt(statement, [inner]))
            continue
        if isinstance(statement, ir.If):
            arms = []
            for arm in (statement.body, statement.orelse):
                inner, k_inner, inner_ends = _walk(arm, k)
                if arm and not inner_ends and k_inner != k:
                    inner.append(write_back(k_inner - k))
                arms.append(inner)
            test = at(statement.test, k)
            out.append(ir.rebuilt(statement, arms, test))
            continue
        if isinstance(statement, ir.Exit):
            if k:
                out.append(write_back(k))
            out.append(statement)
            ends = True
            continue
        step = _step(statement)
        if step is not None:
            k += step
            continue
        if k and statement.calls_out:
            out.append(write_back(k))
            k = 0
        if isinstance(statement, ir.Assign) and "sp" in statement.target_names():
            out.append(_rewrite(statement, k))
            k = 0
            continue
        out.append(_rewrite(statement, k))
    return out, k, ends
