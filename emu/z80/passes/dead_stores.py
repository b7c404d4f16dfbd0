"""Stores to Q's marker, WZ and F that the block overwrites unread, dropped.

Along a path (its instructions found by their Marks), a store of an
instruction to ``q_at``, ``wz`` or ``f`` (its last one at the top level) is
dead when, after it, its own instruction neither mentions the name nor
exits, and a following instruction assigns the name at its top level from a
value that does not mention it before any statement of the instructions in
between mentions it or exits.  A fork's instruction (its taken path nested
under it) is never the one whose store goes, and only its statements before
the first compound one can make an earlier store dead; the path's last
instruction neither.  A dead store's value that calls anything is kept
(only the name leaves a chained assignment).  Run again while it drops
more: a store is dead only once the next writer's own read of the name has
gone (XOR sets F, RRCA's F store reads it, POP AF overwrites both).
"""

from __future__ import annotations

import ast

from emu.z80 import ir

NAMES = ("q_at", "wz", "f")


def run(body: list[ir.Stmt]) -> list[ir.Stmt]:
    # quiet: the If and Loop statements (by id, held so the id stays theirs)
    # whose nested bodies a round found nothing in.  A body's stores are
    # judged by that body alone, and _apply keeps such a statement as it is,
    # so the next rounds need not look into it again.
    quiet: dict[int, ir.Stmt] = {}
    while True:
        changes: dict[int, ir.Stmt | None] = {}
        _walk(body, changes, quiet)
        if not changes:
            return body
        body = _apply(body, changes)


def _assigns(statement: ir.Stmt, name: str) -> bool:
    return isinstance(statement, ir.Assign) and name in statement.targets


def _walk(body: list[ir.Stmt], changes: dict, quiet: dict) -> None:
    for statement in body:
        bodies = statement.bodies()
        if bodies and id(statement) not in quiet:
            before = len(changes)
            for inner in bodies:
                _walk(inner, changes, quiet)
            if len(changes) == before:
                quiet[id(statement)] = statement
    parts = [(mark, statements) for mark, statements in ir.segments(body) if mark.kind != ir.Mark.LAST]
    before = len(changes)
    for name in NAMES:
        for k, (mark, statements) in enumerate(parts):
            if mark.kind == ir.Mark.FORK:
                continue
            writes = [i for i, s in enumerate(statements) if _assigns(s, name) and id(s) not in changes]
            if not writes:
                continue
            last = writes[-1]
            if any(s.mentions(name) or s.exits for s in statements[last + 1:]):
                continue
            if not _overwritten(parts[k + 1:], name):
                continue
            store = statements[last]
            targets = [t for t in store.targets if t != name]
            if targets:
                changes[id(store)] = ir.Assign(targets, store.value)
            elif not any(isinstance(n, ast.Call) for n in ast.walk(store.value)):
                changes[id(store)] = None
        if len(changes) > before:
            return          # one name at a time: the next round sees the new statements


def _overwritten(parts, name: str) -> bool:
    for mark, statements in parts:
        for statement in statements:
            if mark.kind == ir.Mark.FORK and statement.bodies():
                return False            # a fork's nested arms: stop here
            if _assigns(statement, name) and name not in statement.loads:
                return True
            if statement.mentions(name) or statement.exits:
                return False
    return False


def _apply(body: list[ir.Stmt], changes: dict) -> list[ir.Stmt]:
    out = []
    for statement in body:
        if id(statement) in changes:
            statement = changes[id(statement)]
            if statement is None:
                continue
        elif isinstance(statement, (ir.If, ir.Loop)):
            statement = ir.rebuilt(statement, [_apply(body, changes) for body in statement.bodies()])
        out.append(statement)
    return out
