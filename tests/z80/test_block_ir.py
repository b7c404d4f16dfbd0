"""The block IR (emu/z80/ir.py) and the passes on it (emu/z80/passes/), each
on small blocks written by hand: the block before, the block after."""

from __future__ import annotations

import ast
import textwrap

import pytest

from emu.z80 import ir
from emu.z80.passes import dead_stores, known_pairs, q_marker, sink_wz, virtual_sp


def _ir(source: str) -> list[ir.Stmt]:
    return ir.parse(textwrap.dedent(source).strip("\n"))


def _same(statements: list[ir.Stmt], expected: str) -> None:
    got = ast.dump(ast.parse(ir.unparse(statements)))
    want = ast.dump(ast.parse(textwrap.dedent(expected).strip("\n")))
    assert got == want, "\n" + ir.unparse(statements)


# -- the IR itself ------------------------------------------------------------

def test_parse_and_unparse_round_trip():
    source = """
    if t + 10 >= stop:
        return run_singles()
    while True:
        d, e = e, d
        memory[ea] = a
        t += 4
        if direct[ea]:
            memory[ea] = v
        else:
            write_slow(ea, v)
            if stop < 0:
                return
        continue
    """
    statements = _ir(source)
    assert [type(s).__name__ for s in statements] == ["If", "Loop"]
    _same(statements, source)


def test_summaries():
    [store, call, loop] = _ir("""
    ea = wz = h << 8 | l
    if direct[ea]: memory[ea] = a
    else: write_slow(ea, a)
    while True:
        t += 4
        continue
    """)[:2] + [_ir("while True:\n    t += 4\n    continue")[0]]
    assert store.stores == {"ea", "wz"} and store.loads == {"h", "l"} and not store.calls_out
    assert {"direct", "ea", "memory", "a"} <= call.loads and call.calls_out and not call.stores
    assert loop.exits and loop.stores == {"t"} and "t" in loop.loads


def test_the_ir_refuses_what_it_does_not_hold():
    with pytest.raises(ValueError):
        ir.parse("for x in y:\n    pass")


_FORMS = """
# a comment, then the forms a block's source holds
if t + 10 >= stop:
    return run_singles()
skip = (b - 1) & 0xFF
if fit < skip: skip = fit
while True:
    a ^= c
    if f & 64:
        a = RRC_A[a]
    elif f & 1:
        d, e = e, d
    else:
        memory[ea] = a
        if direct2[sp]:
            memory[sp + 1] = a
        else:
            write_slow(sp, f)
    a ^= c
    __mark__(32768, 0)
    t += 4; r += 1
    continue
"""


def _dump(statements) -> list[str]:
    return [ast.dump(node) for node in ir.to_ast(statements)]


def test_parse_gives_what_ast_parse_gives():
    # the line cache's parser against the whole-source one, on every form
    # (and on blocks of real code: tests/z80/test_blocks.py compiles them)
    source = _FORMS.strip("\n")
    assert _dump(ir.parse(source)) == _dump(ir.from_ast(ast.parse(source).body))
    assert _dump(ir.parse(source)) == _dump(ir.parse(source))          # again, from the cache
    # a comment is no statement, wherever it is indented
    assert _dump(ir.parse("a = 1\n        # note\nb = 2")) == _dump(ir.parse("a = 1\nb = 2"))
    # a test is parsed once: two parses share its node
    assert ir.parse("if t > 4:\n    a = 1")[0].test is ir.parse("if t > 4:\n    b = 1")[0].test
    marks = [s for s in ir.parse(source)[-1].body if isinstance(s, ir.Mark)]
    assert [(m.addr, m.kind) for m in marks] == [(32768, 0)]


def test_each_use_of_a_line_is_a_statement_of_its_own():
    # the passes tell statements apart by identity: a line used twice is two
    # statements (sharing the line's expression nodes and summary)
    first, second = ir.parse("a ^= c\na ^= c")
    assert first is not second and first.value is second.value
    assert first.loads == second.loads == {"a", "c"} and first.stores == {"a"}
    again = ir.parse("x = y = a ^ c\nx = y = a ^ c")
    assert again[0].targets is not again[1].targets


def test_parse_refuses_source_it_cannot_place():
    with pytest.raises(ValueError, match="indented unexpectedly: 'b = 2'"):
        ir.parse("a = 1\n    b = 2")
    with pytest.raises(ValueError, match="indented unexpectedly: 'a = 1'"):
        ir.parse("    a = 1\nb = 2")
    with pytest.raises(ValueError, match="does not hold: while x:"):
        ir.parse("while x:\n    a = 1")
    with pytest.raises(ValueError, match="an arm the IR parser does not hold: 'elif c: d = 2'"):
        ir.parse("if a:\n    b = 1\nelif c: d = 2")
    with pytest.raises(SyntaxError):
        ir.parse("if a:\nb = 1")                  # a header with nothing under it
    with pytest.raises(ValueError, match="an arm the IR parser does not hold: 'else: x = 1'"):
        ir.parse("if a:\n    b = 1\nelse: x = 1")
    with pytest.raises(SyntaxError):
        ir.parse("a = = 1")


def test_the_line_cache_is_bounded(monkeypatch):
    monkeypatch.setattr(ir, "MAX_CACHED_LINES", 2)
    ir._LINES.clear()
    ir.parse("a = 1\nb = 2\nc = 3")          # 3 lines: past the bound at the next parse
    assert len(ir._LINES) == 3
    ir.parse("d = 4")
    assert set(ir._LINES) == {"d = 4"}
    ir.parse("e = 5")
    assert set(ir._LINES) == {"d = 4", "e = 5"}
    ir.parse("f = 6")                        # 2 lines: at the bound, kept
    assert set(ir._LINES) == {"d = 4", "e = 5", "f = 6"}


def test_expression_summary_names_and_call_outs(monkeypatch):
    test = ir.parse("if io_read(port, t) & mask:\n    a = 1")[0].test
    assert ir.expression_summary(test) == ({"io_read", "port", "t", "mask"}, True)
    assert ir.expression_summary(ir.parse("if f & 64:\n    a = 1")[0].test) == ({"f"}, False)
    # a call that is not out of the CPU (a table) is not a call-out
    assert ir.expression_summary(ast.parse("RRC_A[a](b)", mode="eval").body)[1] is False
    assert ir.expression_summary(test) is ir.expression_summary(test)      # remembered per node
    monkeypatch.setattr(ir, "MAX_CACHED_LINES", 1)
    ir._EXPRESSIONS.clear()
    nodes = [ir.name(n) for n in "abc"]
    for node in nodes[:2]:
        ir.expression_summary(node)
    assert len(ir._EXPRESSIONS) == 2
    ir.expression_summary(nodes[2])                 # past the bound: cleared first
    assert list(ir._EXPRESSIONS) == [nodes[2]]


def test_rebuilt_keeps_a_statement_whose_bodies_are_unchanged():
    [branch, loop] = _ir("""
    if a:
        b = 1
    else:
        c = 2
    while True:
        continue
    """)
    assert ir.rebuilt(branch, [list(branch.body), list(branch.orelse)]) is branch
    assert ir.rebuilt(loop, [list(loop.body)]) is loop
    changed = ir.rebuilt(branch, [branch.body, []])
    assert changed is not branch and changed.test is branch.test and changed.orelse == []
    assert changed.body == branch.body
    longer = ir.rebuilt(loop, [loop.body + loop.body])
    assert isinstance(longer, ir.Loop) and len(longer.body) == 2
    shorter = ir.rebuilt(branch, [[], branch.orelse])
    assert shorter is not branch and shorter.body == []
    # an If's test: the same node keeps it, another one makes a new If
    assert ir.rebuilt(branch, [branch.body, branch.orelse], branch.test) is branch
    other = ir.name("b")
    tested = ir.rebuilt(branch, [branch.body, branch.orelse], other)
    assert tested is not branch and tested.test is other and tested.body == branch.body


def test_compile_function_makes_a_closure_over_the_cells():
    code = ir.compile_function(_ir("a = (a + b) & 0xFF\nreturn"), "blk", ["a", "b"], "<test>")
    assert code.co_freevars == ("a", "b")


# -- virtual_sp -----------------------------------------------------------------

def test_virtual_sp_keeps_pushes_and_pops_as_an_offset():
    before = _ir("""
    sp = (sp - 2) & 0xFFFF
    memory[sp + 1] = b
    memory[sp] = c
    e = memory[sp]
    d = memory[(sp + 1) & 0xFFFF]
    sp = (sp + 2) & 0xFFFF
    sp = (sp - 2) & 0xFFFF
    memory[sp] = l
    pc = 1234
    return
    """)
    _same(virtual_sp.run(before), """
    memory[sp - 1] = b
    memory[sp - 2] = c
    e = memory[sp - 2]
    d = memory[sp - 1]
    memory[sp - 2] = l
    pc = 1234
    sp = (sp - 2) & 0xFFFF
    return
    """)


def test_virtual_sp_writes_back_before_a_call_out_and_at_the_end_of_an_arm():
    before = _ir("""
    sp = (sp + 2) & 0xFFFF
    if f & 0x40:
        sp = (sp - 2) & 0xFFFF
        x = 1
    io_write(port, a, t_base + t + 10)
    v = sp
    """)
    _same(virtual_sp.run(before), """
    if f & 0x40:
        x = 1
        sp = (sp - 2) & 0xFFFF
    sp = (sp + 2) & 0xFFFF
    io_write(port, a, t_base + t + 10)
    v = sp
    """)


def test_virtual_sp_masks_only_positive_offsets():
    _same(virtual_sp.run(_ir("sp = (sp + 2) & 0xFFFF\nv = memory[sp] | memory[sp + 1] << 8\nreturn")), """
    v = memory[(sp + 2) & 0xFFFF] | memory[(sp + 3) & 0xFFFF] << 8
    sp = (sp + 2) & 0xFFFF
    return
    """)


# -- known_pairs ----------------------------------------------------------------

def test_known_pairs_folds_a_pair_set_to_literals_and_drops_a_known_ea():
    before = _ir("""
    h = 144
    l = 16
    ea = h << 8 | l
    a = memory[ea]
    ea = (h << 8 | l)
    v = (d << 8 | e) + 1
    """)
    _same(known_pairs.run(before), """
    h = 144
    l = 16
    ea = 36880
    a = memory[ea]
    v = (d << 8 | e) + 1
    """)


def test_known_pairs_carries_facts_through_ex_de_hl_and_forgets_them():
    before = _ir("""
    d = 1
    e = 2
    d, e, h, l = h, l, d, e
    x = h << 8 | l
    if f & 1:
        l = 9
    y = h << 8 | l
    """)
    _same(known_pairs.run(before), """
    d = 1
    e = 2
    d, e, h, l = h, l, d, e
    x = 258
    if f & 1:
        l = 9
    y = h << 8 | l
    """)


def test_known_pairs_forgets_everything_at_a_call_out_and_a_loop():
    before = _ir("""
    b = 0
    c = 5
    io_write(b << 8 | c, a, t)
    x = b << 8 | c
    """)
    _same(known_pairs.run(before), """
    b = 0
    c = 5
    io_write(b << 8 | c, a, t)
    x = b << 8 | c
    """)
    loop = _ir("b = 0\nc = 5\nwhile True:\n    x = b << 8 | c\n    continue")
    _same(known_pairs.run(loop), "b = 0\nc = 5\nwhile True:\n    x = b << 8 | c\n    continue")


# -- sink_wz --------------------------------------------------------------------

def test_sink_wz_stores_once_at_the_last_writer():
    before = _ir("""
    wz = 100
    a = 1
    wz = 200
    b = 2
    return
    """)
    _same(sink_wz.run(before), """
    a = 1
    b = 2
    wz = 200
    return
    """)


def test_sink_wz_goes_before_each_exit_of_an_arm_that_may_leave():
    before = _ir("""
    wz = ea + 1
    if direct[ea]:
        memory[ea] = a
    else:
        write_slow(ea, a)
        if stop < 0:
            pc = 5
            return
    wz = 7
    x = 1
    return
    """)
    _same(sink_wz.run(before), """
    if direct[ea]:
        memory[ea] = a
    else:
        write_slow(ea, a)
        if stop < 0:
            pc = 5
            wz = ea + 1
            return
    x = 1
    wz = 7
    return
    """)


def test_sink_wz_stops_before_a_read_or_a_change_to_its_value():
    before = _ir("""
    wz = h << 8 | l
    a = 1
    l = 0
    return
    """)
    _same(sink_wz.run(before), """
    a = 1
    wz = h << 8 | l
    l = 0
    return
    """)
    _same(sink_wz.run(_ir("wz = 3\nx = wz\nreturn")), "wz = 3\nx = wz\nreturn")


# -- q_marker and dead_stores: along a path, by its instructions' Marks --------------
# __mark__(addr, kind): an instruction begins (kind 0 plain, 1 fork, 2 the path's last)

def test_q_marker_drops_a_store_the_next_instruction_does_not_read():
    before = _ir("""
    __mark__(1, 0)
    f = 0
    q_at = r
    __mark__(2, 0)
    a = 5
    __mark__(3, 2)
    q = f if q_at == r + 1 else 0
    return
    """)
    _same(q_marker.run(before), """
    f = 0
    a = 5
    q = f if q_at == r + 1 else 0
    return
    """)


def test_q_marker_keeps_what_the_next_instruction_reads_or_an_exit_sees():
    reads = """
    __mark__(1, 0)
    f = 0
    q_at = r
    __mark__(2, 0)
    q = f if q_at == r else 0
    __mark__(3, 2)
    return
    """
    _same(q_marker.run(_ir(reads)), reads.replace("    __mark__(1, 0)\n", "")
          .replace("    __mark__(2, 0)\n", "").replace("    __mark__(3, 2)\n", ""))
    exits = _ir("""
    __mark__(1, 0)
    q_at = r
    if stop < 0:
        return
    __mark__(2, 2)
    return
    """)
    _same(q_marker.run(exits), "q_at = r\nif stop < 0:\n    return\nreturn")


def test_dead_stores_drop_what_the_next_writer_overwrites():
    before = _ir("""
    __mark__(1, 0)
    f = 1
    wz = ea = 7
    __mark__(2, 0)
    a = 0
    __mark__(3, 0)
    f = 2
    wz = 9
    __mark__(4, 2)
    return
    """)
    _same(dead_stores.run(before), """
    ea = 7
    a = 0
    f = 2
    wz = 9
    return
    """)


def test_dead_stores_keep_a_store_read_or_seen_by_an_exit_first():
    before = _ir("""
    __mark__(1, 0)
    f = 1
    __mark__(2, 0)
    a = f & 1
    if stop < 0:
        return
    __mark__(3, 0)
    f = 2
    __mark__(4, 2)
    return
    """)
    _same(dead_stores.run(before), """
    f = 1
    a = f & 1
    if stop < 0:
        return
    f = 2
    return
    """)


def test_dead_stores_run_to_a_fixed_point():
    # XOR A sets F; RRCA's F store reads F; POP AF overwrites both
    before = _ir("""
    __mark__(1, 0)
    f = 68
    __mark__(2, 0)
    f = f & 196 | 1
    __mark__(3, 0)
    f = memory[sp]
    __mark__(4, 2)
    return
    """)
    _same(dead_stores.run(before), "f = memory[sp]\nreturn")


def test_dead_stores_do_not_look_into_a_forks_arm():
    before = _ir("""
    __mark__(1, 0)
    wz = 5
    __mark__(2, 1)
    if f & 64:
        __mark__(10, 2)
        wz = 6
        return
    __mark__(3, 2)
    return
    """)
    _same(dead_stores.run(before), """
    wz = 5
    if f & 64:
        wz = 6
        return
    return
    """)


def test_dead_stores_look_into_an_arm_after_one_that_changed():
    # the first arm drops a store in the round the second arm is first
    # seen: the second arm's own dead stores go too (not left as looked at)
    before = _ir("""
    if a:
        __mark__(1, 0)
        q_at = r
        __mark__(2, 0)
        q_at = r + 1
        __mark__(3, 2)
        return
    if b:
        __mark__(4, 0)
        f = 1
        __mark__(5, 0)
        f = 2
        __mark__(6, 2)
        return
    return
    """)
    _same(dead_stores.run(before), """
    if a:
        q_at = r + 1
        return
    if b:
        f = 2
        return
    return
    """)
