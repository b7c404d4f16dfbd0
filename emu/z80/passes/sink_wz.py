"""WZ stored only where it can be seen.

Each ``wz = v`` (v not reading WZ) moves down its path to just before the
first statement that can see WZ or change v: an exit (return, continue), a
read of WZ, an assignment to a name in v, a loop, or an ``if`` one of whose
ways does one of these where it is not sure to leave the block.  The ways
of an ``if`` that may be left are entered (the store goes before each of
their exits), and a path that sets WZ again first drops it.  So the common
path of a block stores WZ once, at the last writer, and the rare exits (a
write to code, a call out) each store what WZ was there.
"""

from __future__ import annotations

import ast

from emu.z80 import ir


def run(body: list[ir.Stmt]) -> list[ir.Stmt]:
    body = list(body)
    _walk(body, {})
    return body


def _store(statement: ir.Stmt):
    """The names v reads, for a store ``wz = v`` that reads no WZ; else None."""
    if isinstance(statement, ir.Assign) and statement.targets == ["wz"] and "wz" not in statement.loads:
        return statement.loads          # (its target a name: what it loads is what v reads)
    return None


def _names(expr: ast.expr) -> frozenset:
    return ir.expression_summary(expr)[0]


def _copy(body: list[ir.Stmt], owned: dict, start: int = 0) -> None:
    """Nested bodies are changed in place: give each If and Loop from
    body[start] on its own lists, once (``owned``: those this pass made,
    held so their ids stay theirs)."""
    for k in range(start, len(body)):
        statement = body[k]
        if id(statement) in owned:
            continue
        if isinstance(statement, ir.If):
            statement = body[k] = ir.If(statement.test, statement.body, statement.orelse)
        elif isinstance(statement, ir.Loop):
            statement = body[k] = ir.Loop(statement.body)
        else:
            continue
        owned[id(statement)] = statement


def _walk(body: list[ir.Stmt], owned: dict) -> None:
    _copy(body, owned)
    i = 0
    while i < len(body):
        statement = body[i]
        if isinstance(statement, ir.If):
            _walk(statement.body, owned)
            _walk(statement.orelse, owned)
        elif isinstance(statement, ir.Loop):
            _walk(statement.body, owned)
        else:
            names = _store(statement)
            if names is not None:
                del body[i]
                placed = _sink(body, i, statement, names, False, owned)
                if placed is not None and placed <= i:
                    i = placed + 1          # it went back where it was: go on after it
                continue
        i += 1


def _ends_in_exit(body: list[ir.Stmt]) -> bool:
    return bool(body) and isinstance(body[-1], ir.Exit)


def _sink(body: list[ir.Stmt], i: int, store: ir.Assign, names: set, nested: bool, owned: dict):
    """Place ``store`` on every continuation of body[i:]; the index it went
    in at in this body (None: placed deeper, dropped, or past the end of a
    nested body, whose parent goes on)."""
    def put(at: int) -> int:
        body.insert(at, store)
        return at

    def touches(statement: ir.Stmt) -> bool:
        return statement.mentions("wz") or bool(statement.stores & names)

    _copy(body, owned, i)                   # (nothing before i is changed)
    while i < len(body):
        statement = body[i]
        if isinstance(statement, ir.Exit):
            return put(i)
        if isinstance(statement, ir.Loop):
            return put(i)
        if isinstance(statement, ir.If):
            ways = [statement.body, statement.orelse]
            if "wz" in _names(statement.test) or any(
                    touches_body and not _ends_in_exit(way)
                    for way in ways for touches_body in [any(touches(s) for s in way)]):
                return put(i)
            for way in ways:
                if way:
                    _sink(way, 0, store, names, True, owned)
            i += 1
            continue
        if (isinstance(statement, ir.Assign) and "wz" in statement.targets
                and "wz" not in _value_names(statement) and not (set(statement.stores) - {"wz"}) & names):
            return None                     # WZ set again first: the store was dead here
        if touches(statement):
            return put(i)
        i += 1
    if nested:
        return None
    body.append(store)
    return len(body) - 1


def _value_names(statement: ir.Assign) -> frozenset:
    """The names an assignment's value reads (its loads, when every target is a name)."""
    if all(isinstance(t, (str, tuple)) for t in statement.targets):
        return statement.loads
    return _names(statement.value)
