"""16-bit wraps and words as lookups (emu/z80/lookups.py; the WRAP and
WORD macros).

WRAP(x + n) in a template is x + n mod 10000h, WORD(hi, lo) is hi << 8 |
lo.  The per-instruction handlers run them as PLUSn[x] / MINUSn[x]
(WRAP_TABLES: the 65,536 words rotated) and WORDS[hi][lo], and an operand
word (ARG16) and a popped one as WORDS too; a block's instructions keep the
arithmetic, which folds once PC is a literal.  Here: the tables against the
arithmetic at every word, both expansions, the refusals, which code gets
which form, and the instructions whose wrap or word is a lookup, on every
engine, at the words where a rotated table or a row could be off by one
(FFFFh, 0000h, a row's ends).
"""

from __future__ import annotations

import re

import pytest

from emu.z80 import blocks, handlers, lookups
from emu.z80.bus import FlatBus
from emu.z80.cpu import ENGINES, Z80


@pytest.mark.parametrize("name", sorted(lookups.WRAP_TABLES))
def test_each_table_is_the_arithmetic_at_every_word(name):
    n = int(name[-1])
    sign = 1 if name.startswith("PLUS") else -1
    table = lookups.WRAP_TABLES[name]
    assert len(table) == 0x10000
    assert all(table[x] == (x + sign * n) & 0xFFFF for x in range(0x10000))


def test_words_is_every_word_by_its_bytes():
    assert len(lookups.WORDS) == 256
    assert all(len(row) == 256 for row in lookups.WORDS)
    assert all(lookups.WORDS[x >> 8][x & 0xFF] == x for x in range(0x10000))


def test_the_tables_are_in_the_cores_namespaces():
    for name, table in (*lookups.WRAP_TABLES.items(), ("WORDS", lookups.WORDS)):
        assert handlers._namespace[name] is table
        assert blocks._block_globals[name] is table


@pytest.mark.parametrize("template, lookup, arithmetic", [
    ("NEXT(2)", "pc = PLUS2[pc]", "pc = (pc + 2) & 0xFFFF"),
    ("v = ARG(1)", "v = memory[PLUS1[pc]]", "v = memory[(pc + 1) & 0xFFFF]"),
    ("wz = ARG16(3)", "wz = WORDS[memory[PLUS4[pc]]][memory[PLUS3[pc]]]",
     "wz = (memory[(pc + 3) & 0xFFFF] | memory[(pc + 4) & 0xFFFF] << 8)"),
    ("ea = WORD(d, e)", "ea = WORDS[d][e]", "ea = (d << 8 | e)"),
    ("POP(v)", "if sp < 0xFFFF and (sp >= hook_hi or sp + 1 < hook_lo):\n"
               "    v = WORDS[memory[PLUS1[sp]]][memory[sp]]",
     "if sp < 0xFFFF and (sp >= hook_hi or sp + 1 < hook_lo):\n"
     "    v = memory[sp] | memory[sp + 1] << 8"),
    ("wz = WRAP(port - 1)", "wz = MINUS1[port]", "wz = (port - 1) & 0xFFFF"),
    ("sp = WRAP(sp - 2)", "sp = MINUS2[sp]", "sp = (sp - 2) & 0xFFFF"),
])
def test_both_expansions(template, lookup, arithmetic):
    # (POP: its fast path, the first two lines)
    lines = lookup.count("\n") + 1
    assert "\n".join(handlers._expand(template).split("\n")[:lines]) == lookup
    assert "\n".join(handlers._expand(template, lookups=False).split("\n")[:lines]) == arithmetic


@pytest.mark.parametrize("template, message", [
    ("v = WRAP(pc + 5)", "no wrap table for WRAP(pc + 5)"),
    ("v = WRAP(x * 2)", "not WRAP(name + n)"),
    ("v = WRAP((b << 8 | c) - 1)", "not WRAP(name + n)"),
    ("v = WORD(h + 1, l)", "not WORD(high, low) of two names"),
    ("v = WORD(h)", "not WORD(high, low) of two names"),
])
def test_a_wrap_without_a_table_is_refused_at_generation(template, message):
    with pytest.raises(AssertionError, match=re.escape(message)):
        handlers._expand(template)


_ARITHMETIC = re.compile(r"\((pc|sp) [+-] \d\) & 0xFFFF")
_WORD_ARITHMETIC = re.compile(r"(?<![\w(])(h << 8 \| l|memory\[\w+\[pc\]\] \| memory\[\w+\[pc\]\] << 8)")
_LOOKUP = re.compile(r"\b((PLUS|MINUS)\d|WORDS)\[")


def test_the_handlers_use_lookups_and_the_blocks_arithmetic():
    # the per-instruction handlers (closure core; block core: its checked
    # handlers and the cold tier) wrap PC and SP by lookup only ...
    for source in (handlers.GENERATED_SOURCE, blocks.GENERATED_SOURCE):
        assert _ARITHMETIC.search(source) is None
        assert len(_LOOKUP.findall(source)) > 1000
    assert handlers.HANDLERS[("base", 0x00)].body == "pc = PLUS1[pc]\nreturn 4"
    assert handlers.HANDLERS[("base", 0xE9)].body == "pc = WORDS[h][l]\nreturn 4"           # JP (HL)
    assert _WORD_ARITHMETIC.search(handlers.GENERATED_SOURCE) is None
    # ... and a block's instructions by arithmetic, which _fold makes a constant
    for (_table, _opcode), (_mnemonic, body, _params) in blocks._TEMPLATES.items():
        for read_hooks in (True, False):
            text = blocks.expand_checked(body, read_hooks, lookups=False)
            assert _LOOKUP.search(text) is None and "WRAP(" not in text
    memory = bytearray(0x10000)
    memory[0xFFFD:] = bytes([0xCD, 0x34, 0x12])                           # CALL 1234H at FFFDH
    call = blocks.decode(memory, 0xFFFD)
    # PC + 3 folded to the constant pushed: 0000H
    assert _LOOKUP.search(call.text) is None and "memory[sp + 1] = 0\n    memory[sp] = 0\n" in call.text


# -- the lookups' edges, on every engine ----------------------------------------------------

def _run(engine, code: bytes, org: int, steps: int = 1, **state):
    bus = FlatBus()
    for k, byte in enumerate(code):
        bus.memory[(org + k) & 0xFFFF] = byte
    cpu = Z80(bus, engine=engine)
    cpu.set_state({"pc": org, "sp": 0x8000, **state})
    tstates = sum(cpu.step() for _ in range(steps))
    return cpu.get_state(), bus.memory, tstates


@pytest.mark.parametrize("engine", ENGINES)
def test_call_at_fffdh_pushes_0000h(engine):
    state, memory, tstates = _run(engine, bytes([0xCD, 0x00, 0x50]), 0xFFFD)   # CALL 5000H
    assert (state["pc"], state["sp"], tstates) == (0x5000, 0x7FFE, 17)
    assert memory[0x7FFE] | memory[0x7FFF] << 8 == 0x0000                    # PLUS3[FFFDH]


@pytest.mark.parametrize("engine", ENGINES)
def test_rst_at_ffffh_pushes_0000h(engine):
    state, memory, _ = _run(engine, bytes([0xFF]), 0xFFFF)                     # RST 38H
    assert (state["pc"], state["sp"]) == (0x0038, 0x7FFE)
    assert memory[0x7FFE] | memory[0x7FFF] << 8 == 0x0000                    # PLUS1[FFFFH]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("opcode, ix, after", [
    (0x23, 0xFFFF, 0x0000),       # INC IX: PLUS1 at its last word
    (0x2B, 0x0000, 0xFFFF),       # DEC IX: MINUS1 at its first
    (0x23, 0x7FFF, 0x8000),
    (0x2B, 0x8000, 0x7FFF),
])
def test_inc_and_dec_ix_wrap(engine, opcode, ix, after):
    state, _memory, tstates = _run(engine, bytes([0xDD, opcode]), 0x4000, ix=ix)
    assert (state["ix"], state["pc"], tstates) == (after, 0x4002, 10)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("sp, pushed_at", [(0x0000, (0xFFFE, 0xFFFF)), (0x0001, (0xFFFF, 0x0000)),
                                           (0x0002, (0x0000, 0x0001))])
def test_push_at_the_bottom_of_memory_wraps(engine, sp, pushed_at):
    # PUSH BC: MINUS2[SP], then SP+1 for the high byte (PLUS1 on the slow path)
    state, memory, _ = _run(engine, bytes([0xC5]), 0x4000, sp=sp, b=0x12, c=0x34)
    assert state["sp"] == (sp - 2) & 0xFFFF
    low_at, high_at = pushed_at
    assert (memory[low_at], memory[high_at]) == (0x34, 0x12)


@pytest.mark.parametrize("engine", ENGINES)
def test_ex_sp_hl_at_ffffh_reads_across_the_wrap(engine):
    state, memory, tstates = _run(engine, bytes([0xE3]), 0x4000, sp=0xFFFF, h=0xAB, l=0xCD)  # EX (SP),HL
    # the low byte at FFFFH, the high byte at 0000H (PLUS1[FFFFH])
    assert (state["h"], state["l"], state["wz"], tstates) == (0x00, 0x00, 0x0000, 19)
    assert (memory[0xFFFF], memory[0x0000]) == (0xCD, 0xAB)


@pytest.mark.parametrize("engine", ENGINES)
def test_ld_nn_a_at_ffffh_writes_there_and_its_wz(engine):
    # LD (FFFFH),A: WZ = A:(nn + 1 & FFh); LD HL,(FFFFH): WZ = PLUS1[FFFFH]
    state, memory, _ = _run(engine, bytes([0x32, 0xFF, 0xFF, 0x2A, 0xFF, 0xFF]), 0x4000, steps=2, a=0x5A)
    assert memory[0xFFFF] == 0x5A
    assert (state["l"], state["h"], state["wz"]) == (0x5A, 0x00, 0x0000)


@pytest.mark.parametrize("engine", ENGINES)
def test_jp_at_fffeh_takes_its_word_across_the_wrap(engine):
    # JP nn at FFFEH: the low byte at FFFFH, the high byte at 0000H
    code = bytes([0xC3, 0xFF])
    bus = FlatBus()
    bus.memory[0xFFFE:0x10000] = code
    bus.memory[0x0000] = 0x80
    cpu = Z80(bus, engine=engine)
    cpu.set_state({"pc": 0xFFFE})
    assert cpu.step() == 10
    assert cpu.get_state()["pc"] == 0x80FF


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("h, l", [(0xFF, 0xFF), (0x00, 0x00), (0x12, 0xFF), (0x13, 0x00)])
def test_ld_a_hl_and_jp_hl_at_a_rows_ends(engine, h, l):
    # WORDS[h][l] at the first and last byte of a row (and of memory)
    bus = FlatBus()
    bus.memory[0x4000:0x4002] = bytes([0x7E, 0xE9])                        # LD A,(HL); JP (HL)
    address = h << 8 | l
    if address not in (0x4000, 0x4001):
        bus.memory[address] = 0xA5
    cpu = Z80(bus, engine=engine)
    cpu.set_state({"pc": 0x4000, "h": h, "l": l})
    assert cpu.step() == 7 and cpu.get_state()["a"] == 0xA5
    assert cpu.step() == 4 and cpu.get_state()["pc"] == address


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("sp", [0xFFFE, 0x80FF, 0x0000])
def test_pop_on_the_fast_path_reads_the_byte_above(engine, sp):
    # POP DE: WORDS[memory[PLUS1[SP]]][memory[SP]] (SP < FFFFH)
    bus = FlatBus()
    bus.memory[0x4000] = 0xD1
    bus.memory[sp], bus.memory[sp + 1] = 0x34, 0x12
    cpu = Z80(bus, engine=engine)
    cpu.set_state({"pc": 0x4000, "sp": sp})
    assert cpu.step() == 10
    state = cpu.get_state()
    assert (state["d"], state["e"], state["sp"]) == (0x12, 0x34, (sp + 2) & 0xFFFF)


# -- the same in a compiled block: ir.lookup_forms, after every pass ----------------------

import ast  # noqa: E402
import types  # noqa: E402

from emu.z80 import ir  # noqa: E402

TABLES = frozenset(lookups.WRAP_TABLES) | {"WORDS"}


def _forms(source: str, tables=TABLES) -> str:
    return ast.unparse(ast.Module(ir.lookup_forms(ast.parse(source).body, tables), []))


@pytest.mark.parametrize("before, after", [
    ("sp = (sp - 2) & 0xFFFF", "sp = MINUS2[sp]"),
    ("wz = (ea + 1) & 0xFFFF", "wz = PLUS1[ea]"),
    ("a = memory[(sp + 1) & 0xFFFF]", "a = memory[PLUS1[sp]]"),
    ("ea = h << 8 | l", "ea = WORDS[h][l]"),
    ("write_slow((sp + 1) & 0xFFFF, d << 8 | e)", "write_slow(PLUS1[sp], WORDS[d][e])"),
    # an If's test and both arms, a loop's body
    ("if direct2[(sp - 2) & 0xFFFF]:\n    x = b << 8 | c\nelse:\n    pc = (pc + 3) & 0xFFFF",
     "if direct2[MINUS2[sp]]:\n    x = WORDS[b][c]\nelse:\n    pc = PLUS3[pc]"),
    ("while True:\n    ix = (ix - 1) & 0xFFFF", "while True:\n    ix = MINUS1[ix]"),
    # only one arm changed: the If is rebuilt all the same
    ("if a:\n    b = 1\nelse:\n    sp = (sp - 2) & 0xFFFF", "if a:\n    b = 1\nelse:\n    sp = MINUS2[sp]"),
    ("if a:\n    sp = (sp - 2) & 0xFFFF\nelse:\n    b = 1", "if a:\n    sp = MINUS2[sp]\nelse:\n    b = 1"),
])
def test_lookup_forms(before, after):
    assert _forms(before) == after


@pytest.mark.parametrize("source", [
    "v = (v + 1) & 0xFFFF",          # a temporary: v = x + y may be 1FFFEh
    "x = (x - 1) & 0xFFFF",
    "sp = (sp + 5) & 0xFFFF",        # no PLUS5
    "sp = (sp * 2) & 0xFFFF",
    "sp = (sp + 1) & 0xFF",
    "ea = v << 8 | l",               # v is no byte register
    "ea = h << 4 | l",
    "ea = h << 8 | 3",
    "ea = h << 8 & l",
    "if a:\n    b = 1",
])
def test_what_lookup_forms_leaves_alone_is_returned_itself(source):
    nodes = ast.parse(source).body
    assert ir.lookup_forms(nodes, TABLES) == nodes
    assert all(a is b for a, b in zip(ir.lookup_forms(nodes, TABLES), nodes))


def test_lookup_forms_only_for_the_tables_it_is_given():
    for source, tables in (("sp = (sp - 2) & 0xFFFF", {"WORDS"}), ("ea = h << 8 | l", {"MINUS2"})):
        assert _forms(source, frozenset(tables)) == ast.unparse(ast.parse(source))


def test_a_nodes_lookup_form_is_made_once():
    node = ast.parse("sp = (sp - 2) & 0xFFFF").body[0]
    first, = ir.lookup_forms([node], TABLES)
    again, = ir.lookup_forms([node], TABLES)
    assert first is again and first is not node


def test_the_block_compiler_asks_for_every_handler_table():
    from emu.z80 import blocks
    assert blocks._LOOKUP_TABLES == frozenset(lookups.WRAP_TABLES) | {"WORDS"}


@pytest.mark.parametrize("sp, h, l", [(0x0000, 0xFF, 0xFF), (0x0001, 0x00, 0x00), (0xFFFF, 0x12, 0xFF),
                                      (0x8000, 0x13, 0x00)])
def test_a_compiled_function_with_lookups_computes_what_the_arithmetic_does(sp, h, l):
    source = ("sp = (sp - 2) & 0xFFFF\nwz = (sp + 1) & 0xFFFF\nea = h << 8 | l\n"
              "if (ea + 1) & 0xFFFF == 0:\n    pc = (pc + 4) & 0xFFFF\n")
    cells = ["sp", "wz", "ea", "h", "l", "pc"]
    results = []
    for tables in (frozenset(), TABLES):
        code = ir.compile_function(ir.parse(source), "blk", cells, "<test>", tables)
        names = set(code.co_names) | set(code.co_freevars)
        assert ("WORDS" in names) == bool(tables)
        values = {"sp": sp, "wz": 0, "ea": 0, "h": h, "l": l, "pc": 0xFFFE}
        closure = tuple(types.CellType(values[name]) for name in code.co_freevars)
        types.FunctionType(code, dict(handlers._namespace), "blk", None, closure)()
        results.append({name: cell.cell_contents for name, cell in zip(code.co_freevars, closure)})
    assert results[0] == results[1]
    assert results[1]["sp"] == (sp - 2) & 0xFFFF and results[1]["ea"] == h << 8 | l


def test_a_nodes_lookup_form_is_kept_per_table_set():
    node = ast.parse("sp = (sp - 2) & 0xFFFF").body[0]
    with_tables, = ir.lookup_forms([node], TABLES)
    without, = ir.lookup_forms([node], frozenset({"WORDS"}))
    assert ast.unparse(with_tables) == "sp = MINUS2[sp]" and without is node


def test_a_lookup_form_lives_as_long_as_its_node():
    import gc
    node = ast.parse("sp = (sp - 2) & 0xFFFF").body[0]
    same = ast.parse("b = 1").body[0]
    ir.lookup_forms([node, same], TABLES)
    assert ir._LOOKUP_FORMS[node][0] == TABLES and ir._LOOKUP_FORMS[same] == (TABLES, ir._SAME)
    held = len(ir._LOOKUP_FORMS)
    del node, same                    # (the unchanged one must not keep itself alive)
    gc.collect()
    assert len(ir._LOOKUP_FORMS) == held - 2
