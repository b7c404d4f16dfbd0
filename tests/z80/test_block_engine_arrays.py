"""The block engine's per-CPU arrays and the cold tier's counting wrappers.

A CPU that only steps (SingleStepTests make one per instruction) shares the
code map and the write window's direct arrays with every other CPU and makes
none of its own; the first compile gives it its own (BlockCache._own), in
the core's cells too, so the handlers and the blocks see them.  The cold
loop is the closure engine's loop over ``cold_ops``: base_ops with the
opcodes that may move control (blocks.MOVES_CONTROL, from the isa flows)
wrapped to count the entry of the start control moves to.
"""

from __future__ import annotations

import dataclasses

import pytest

from emu.z80 import blocks, isa
from emu.z80.bus import FlatBus
from emu.z80.cpu import Z80

ORG = 0x8000

# The Zilog manual's jump, call and return groups (UM0080, "Jump Group",
# "Call and Return Group"), by first byte: what may leave PC anywhere but
# at the next instruction.  Written out here, independent of isa's flows.
_JR = {0x18, 0x20, 0x28, 0x30, 0x38, 0x10}                    # JR e, JR cc,e, DJNZ e
_JP = {0xC3, 0xE9} | {0xC2 + 8 * cc for cc in range(8)}       # JP nn, JP (HL), JP cc,nn
_CALL = {0xCD} | {0xC4 + 8 * cc for cc in range(8)}           # CALL nn, CALL cc,nn
_RET = {0xC9} | {0xC0 + 8 * cc for cc in range(8)}            # RET, RET cc
_RST = {0xC7 + 8 * p for p in range(8)}                       # RST p
# ED: RETN, RETI and the repeating block instructions; DD/FD: JP (IX), JP (IY)
# and the unprefixed jumps behind an ignored prefix.  CB: nothing.
_PREFIXES = {0xED, 0xDD, 0xFD}


def test_moves_control_is_the_manual_s_jump_call_and_return_groups():
    expected = _JR | _JP | _CALL | _RET | _RST | _PREFIXES
    assert {op for op in range(256) if blocks.MOVES_CONTROL[op]} == expected
    assert len(expected) == 45
    assert not blocks.MOVES_CONTROL[0x76]       # HALT: PC goes on; the halt ends the loop itself
    assert not blocks.MOVES_CONTROL[0xCB]       # no CB instruction moves control


@pytest.mark.parametrize("table, opcode, moves", [
    ("ed", 0x45, True),     # RETN
    ("ed", 0x4D, True),     # RETI
    ("ed", 0xB0, True),     # LDIR: itself again
    ("ed", 0xA0, False),    # LDI: once
    ("ed", 0x44, False),    # NEG
    ("ed", 0x00, False),    # an ED no-op
    ("ix", 0xE9, True),     # JP (IX)
    ("ix", 0xC3, True),     # DD C3: JP nn behind an ignored prefix
    ("ix", 0x7E, False),    # LD A,(IX+d)
    ("ix", 0xDD, False),    # DD DD: a 4-T no-operation
    ("ix", 0xCB, False),    # DD CB page: shifts and bits only
    ("ix", 0xED, True),     # DD ED: the ED page behind the prefix (its RETN)
    ("cb", 0x46, False),    # BIT 0,(HL)
    ("base", 0x00, False),  # NOP
])
def test_moves_control_by_table_entry(table, opcode, moves):
    assert blocks._moves_control(table, opcode) is moves


def test_every_wrapped_opcode_has_a_moving_flow_somewhere():
    # each base opcode wrapped either moves control itself or is a prefix of
    # a page with an entry that does (no wrapper for nothing)
    for op in range(256):
        flow = isa.TABLE_ENTRIES["base"][op].flow
        if flow is not None:
            assert blocks.MOVES_CONTROL[op] is (flow not in (isa.FLOW_NEXT, isa.FLOW_HALT)), hex(op)


def test_the_cold_loop_counts_inline_but_behind_a_prefix():
    # cold_ops: each unprefixed opcode that may move control is its cold_XX
    # (the count written into the handler), each prefix among them the
    # counted wrapper, every other opcode its handler as it is
    assert set(blocks.COUNTING_OPCODES) == {op for op in range(256) if blocks.MOVES_CONTROL[op]} - {0xDD, 0xED, 0xFD}
    cpu, bus, cache = _stepped_cpu(bytes([0x76]))
    cpu.run(100)
    def cell(function, name):
        return function.__closure__[function.__code__.co_freevars.index(name)].cell_contents
    cold_ops, base_ops = cell(cache.cold, "cold_ops"), cell(cache.interp_one, "base_ops")
    for op in range(256):
        name = cold_ops[op].__name__
        if op in blocks.COUNTING_OPCODES:
            assert name == f"cold_{op:02X}", hex(op)
        elif blocks.MOVES_CONTROL[op]:
            assert name == "run_counted", hex(op)
        else:
            assert cold_ops[op] is base_ops[op], hex(op)


def test_a_cold_handler_counts_before_every_return_it_has():
    code = "if f & 1:\n    pc = wz\n    return 12\npc = (pc + 2) & 0xFFFF\nreturn 7"
    lines = blocks._counting(code).split("\n")
    assert lines[0] == "from_pc = pc"
    count = blocks._ENTRY_COUNT.split("\n")
    at = [i for i, line in enumerate(lines) if line.strip().startswith("return")]
    assert [lines[i - len(count):i] for i in at] == [["    " + c for c in count], count]
    with pytest.raises(AssertionError, match="cannot count before: '    return cb_ops"):
        blocks._counting("if a:\n    return cb_ops[0]()\nreturn 4")


@pytest.mark.parametrize("lo, hi", [(0, 0x10000), (0x4000, 0x10000), (0x3C00, 0x4000), (0, 1),
                                    (0xFFFF, 0x10000), (0x5000, 0x5000)])
def test_window_arrays_edges(lo, hi):
    direct, direct2 = blocks._window_arrays(lo, hi)
    assert isinstance(direct, bytes) and isinstance(direct2, bytes)   # shared: read-only
    assert len(direct) == 0x10001 and len(direct2) == 0x10000
    assert direct == bytes(int(lo <= x < hi) for x in range(0x10001))
    assert direct2 == bytes(direct[x] & direct[x + 1] for x in range(0x10000))
    assert direct[0x10000] == 0 and direct2[0xFFFF] == 0
    assert blocks._window_arrays(lo, hi)[0] is direct         # kept: one object per window


def _stepped_cpu(program: bytes = bytes([0x3C, 0x3C, 0x76]), bus=None):
    bus = bus or FlatBus()
    bus.memory[ORG:ORG + len(program)] = program
    cpu = Z80(bus, engine="blocks")
    cpu.set_state({"pc": ORG, "sp": 0xF000, "a": 0})
    return cpu, bus, cpu._core["block_cache"]


def test_a_cpu_that_only_steps_makes_no_arrays_of_its_own():
    cpu, bus, cache = _stepped_cpu()
    other, _, other_cache = _stepped_cpu()
    cpu.step()
    other.step()
    assert not cache.owned and cache.shadow is None and cache.smc_hits is None
    # the same shared objects in both CPUs, and in the cells the handlers read
    assert cache.direct is other_cache.direct and cache.code_map is other_cache.code_map
    assert cache.code_map is blocks.NO_CODE
    assert cache.cells["direct"].cell_contents is cache.direct
    assert cache.cells["direct2"].cell_contents is cache.direct2
    assert (cache.direct, cache.direct2) == blocks._window_arrays(0, 0x10000)
    assert cache.heat == [] and cache.single_heat == {ORG: 1}
    assert cpu.block_stats()["volatile_bytes"] == 0


def test_the_first_compile_gives_the_cpu_its_own_arrays_in_the_cells_too():
    # a loop storing A at 9000H: compiled on its first entry (hot_after 1)
    program = bytes([
        0x21, 0x00, 0x90,        # 8000 LD HL,9000H
        0x3C,                    # 8003 INC A
        0x77,                    # 8004 LD (HL),A
        0x10, 0xFC,              # 8005 DJNZ 8003H
        0x76,                    # 8007 HALT
    ])
    bus = FlatBus()
    bus.memory[ORG:ORG + len(program)] = program
    options = dataclasses.replace(blocks.DEFAULT_OPTIONS, hot_after=1)
    cpu = Z80(bus, engine="blocks", block_options=options)
    cpu.set_state({"pc": ORG, "sp": 0xF000, "b": 5, "a": 0})
    cache = cpu._core["block_cache"]
    shared = cache.direct
    assert cpu.run(10_000) == "halt"
    assert cache.owned and cache.direct is not shared and isinstance(cache.direct, bytearray)
    for name in ("code_map", "direct", "direct2"):
        assert cache.cells[name].cell_contents is getattr(cache, name), name
    # the shared arrays are untouched: code bytes are marked in this CPU's copy only
    assert blocks._window_arrays(0, 0x10000)[0] is shared and all(shared[:0x10000])
    assert cache.code_map[ORG + 3] == 1 and cache.direct[ORG + 3] == 0
    assert cache.shadow[ORG + 3] == 0x3C
    assert bus.memory[0x9000] == 5 and cpu.get_state()["a"] == 5
    # a second CPU still starts on the shared ones
    _, _, fresh = _stepped_cpu()
    assert fresh.direct is blocks._window_arrays(0, 0x10000)[0]


def test_a_write_into_code_after_the_first_compile_is_seen_through_the_new_cells():
    # the loop rewrites its own INC A (3C) into DEC A (3D) on its first pass
    program = bytes([
        0x21, 0x03, 0x80,        # 8000 LD HL,8003H
        0x3C,                    # 8003 INC A        (rewritten: DEC A)
        0x36, 0x3D,              # 8004 LD (HL),3DH
        0x10, 0xFB,              # 8006 DJNZ 8003H
        0x76,                    # 8008 HALT
    ])
    results = []
    for engine in ("closures", "blocks"):
        bus = FlatBus()
        bus.memory[ORG:ORG + len(program)] = program
        options = dataclasses.replace(blocks.DEFAULT_OPTIONS, hot_after=1) if engine == "blocks" else None
        cpu = Z80(bus, engine=engine, block_options=options)
        cpu.set_state({"pc": ORG, "sp": 0xF000, "b": 3, "a": 0x10})
        assert cpu.run(10_000) == "halt"
        results.append((cpu.get_state(), bytes(bus.memory)))
    assert results[0] == results[1]
    assert results[1][0]["a"] == 0x10 + 1 - 1 - 1         # INC once, then DEC twice


def test_invalidate_on_a_cpu_with_no_arrays_of_its_own_takes_them_first():
    cpu, _, cache = _stepped_cpu()
    cpu.step()
    cache.invalidate(ORG)
    assert cache.owned and cache.smc_hits[ORG] == 1 and cache.direct[ORG] == 1
    assert cache.cells["direct"].cell_contents is cache.direct


def test_a_flush_before_any_compile_leaves_the_shared_arrays_shared():
    cpu, _, cache = _stepped_cpu()
    cpu.step()
    cache.flush()
    assert not cache.owned and cache.direct is blocks._window_arrays(0, 0x10000)[0]
    assert cache.single_heat == {}
    cpu.step()
    assert cpu.get_state()["a"] == 2 and cpu.get_state()["pc"] == ORG + 2


class _WindowBus(FlatBus):
    """Writes below ``floor`` go to bus_write (a ROM), logged."""

    def __init__(self, floor):
        super().__init__()
        self.write_floor = floor
        self.slow = []

    def write(self, addr, value):
        self.slow.append((addr, value))


def test_a_window_changed_between_runs_is_seen_by_a_cpu_without_arrays():
    # LD (HL),A at 8000H, twice, with the window moved between the runs
    program = bytes([0x77, 0x77, 0x76])
    bus = _WindowBus(0)
    bus.memory[ORG:ORG + 3] = program
    cpu = Z80(bus, engine="blocks")
    cpu.set_state({"pc": ORG, "sp": 0xF000, "h": 0x50, "l": 0x00, "a": 7})
    cpu.step()
    assert bus.memory[0x5000] == 7 and bus.slow == []
    bus.write_floor = 0x6000                 # 5000H is now outside the window
    cpu.set_state({"a": 9})
    cpu.step()
    assert bus.slow == [(0x5000, 9)] and bus.memory[0x5000] == 7
    cache = cpu._core["block_cache"]
    assert cache.direct is blocks._window_arrays(0x6000, 0x10000)[0]


def test_a_compiled_start_reached_from_cold_code_is_not_compiled_again():
    # 8000 LD B,n / loop: CALL sub / DJNZ loop / HALT; sub: INC A / RET.
    # With hot_after 3 the sub compiles on its 3rd call; later calls from the
    # cold loop find it HOT and leave it to run().
    program = bytes([
        0x06, 0x08,              # 8000 LD B,8
        0xCD, 0x08, 0x80,        # 8002 CALL 8008H
        0x10, 0xFB,              # 8005 DJNZ 8002H
        0x76,                    # 8007 HALT
        0x3C,                    # 8008 INC A
        0xC9,                    # 8009 RET
    ])
    bus = FlatBus()
    bus.memory[ORG:ORG + len(program)] = program
    options = dataclasses.replace(blocks.DEFAULT_OPTIONS, hot_after=3)
    cpu = Z80(bus, engine="blocks", block_options=options)
    cpu.set_state({"pc": ORG, "sp": 0xF000, "a": 0})
    cache = cpu._core["block_cache"]
    assert cpu.run(100_000) == "halt"
    assert cpu.get_state()["a"] == 8
    assert cache.heat[ORG + 8] == blocks.HOT
    assert sum(1 for kind, start in cache.live if start == ORG + 8 and kind == 0) == 1
    # compiled once each: no start is compiled twice
    starts = [start for kind, start in cache.live if kind == 0]
    assert cache.compiled == len(starts) == len(set(starts))


def test_a_start_left_on_its_handler_counts_as_hot():
    cpu, _, cache = _stepped_cpu()
    cpu.run(0)                               # makes blocks[] and heat
    cache._own()
    cache.smc_hits[ORG] = blocks.VOLATILE_AFTER  # written into twice: volatile
    assert cache.compile_block(ORG) is cache.interp_one
    assert cache.blocks[ORG] is cache.interp_one and cache.heat[ORG] == blocks.HOT


@pytest.mark.parametrize("passes, compiled", [(0xFFFF, False), (0x10000, True)])
def test_the_largest_threshold_compiles_on_its_65535th_entry(passes, compiled):
    # 8000 LD BC,n / 8003 loop: DEC BC / LD A,B / OR C / JP NZ,loop / HALT:
    # the loop's start is entered passes - 1 times (each taken JP NZ)
    program = bytes([0x01, passes & 0xFF, passes >> 8 & 0xFF, 0x0B, 0x78, 0xB1, 0xC2, 0x03, 0x80, 0x76])
    bus = FlatBus()
    bus.memory[ORG:ORG + len(program)] = program
    options = dataclasses.replace(blocks.DEFAULT_OPTIONS, hot_after=blocks.MAX_HOT_AFTER,
                                  known_after=blocks.MAX_HOT_AFTER)
    cpu = Z80(bus, engine="blocks", block_options=options)
    cpu.set_state({"pc": ORG, "sp": 0xF000})
    assert cpu.run(10_000_000) == "halt"
    cache = cpu._core["block_cache"]
    assert ((0, ORG + 3) in cache.live) is compiled
    assert cache.heat[ORG + 3] == (blocks.HOT if compiled else 0xFFFE)
    assert cpu.get_state()["b"] == cpu.get_state()["c"] == 0


def test_a_stepped_cpu_never_builds_its_cell_map():
    cpu, _, cache = _stepped_cpu()
    for _ in range(2):
        cpu.step()
    assert cache._cells is None                    # bind() kept the holder only
    assert cache.cells["pc"].cell_contents == ORG + 2   # made on demand, live
    assert cache._cells is not None


class _HookedBus(FlatBus):
    """Reads of 3800H-3BFFH (the Model I's keyboard) go through read()."""

    def __init__(self):
        super().__init__()
        self.read_hook_lo, self.read_hook_hi = 0x3800, 0x3C00


def test_the_cache_starts_with_the_bus_s_read_hooks():
    plain = Z80(FlatBus(), engine="blocks")._core["block_cache"]
    hooked = Z80(_HookedBus(), engine="blocks")._core["block_cache"]
    assert plain.read_hooks is False and hooked.read_hooks is True
    bus = FlatBus()
    bus.write_floor = 0x4000
    cache = Z80(bus, engine="blocks")._core["block_cache"]
    assert cache.window == (0x4000, 0x10000)
    assert cache.direct is blocks._window_arrays(0x4000, 0x10000)[0]


def test_a_window_moved_after_a_compile_keeps_code_bytes_out_of_direct():
    # a block compiled at 8000H (its bytes not direct); then the window moves
    # so that 5000H is outside it: direct follows the window and still leaves
    # the code bytes out, and direct2 is the pairs of the new direct
    program = bytes([0x77, 0x3C, 0x76])                 # LD (HL),A / INC A / HALT
    bus = _WindowBus(0)
    bus.memory[ORG:ORG + 3] = program
    options = dataclasses.replace(blocks.DEFAULT_OPTIONS, hot_after=1)
    cpu = Z80(bus, engine="blocks", block_options=options)
    cpu.set_state({"pc": ORG, "sp": 0xF000, "h": 0x50, "l": 0x00, "a": 7})
    assert cpu.run(1000) == "halt"
    cache = cpu._core["block_cache"]
    assert cache.owned and bus.memory[0x5000] == 7
    bus.write_floor = 0x6000
    cpu.set_state({"pc": ORG, "halted": False, "a": 9})
    assert cpu.run(cpu.tstates + 1000) == "halt"
    assert bus.slow == [(0x5000, 9)] and bus.memory[0x5000] == 7
    direct = cache.direct
    assert direct[0x5FFF] == 0 and direct[0x6000] == 1 and direct[0xFFFF] == 1
    assert direct[ORG] == direct[ORG + 1] == direct[ORG + 2] == 0 and direct[ORG + 3] == 1
    assert cache.direct2 == bytes(direct[x] & direct[x + 1] for x in range(0x10000))
    assert cache.cells["direct"].cell_contents is direct


def test_a_memory_replaced_between_steps_is_taken_and_its_singles_forgotten():
    options = dataclasses.replace(blocks.DEFAULT_OPTIONS, hot_after=1)
    bus = FlatBus()
    bus.memory[ORG:ORG + 2] = bytes([0x3C, 0x3C])      # INC A / INC A
    cpu = Z80(bus, engine="blocks", block_options=options)
    cpu.set_state({"pc": ORG, "sp": 0xF000, "a": 0})
    cache = cpu._core["block_cache"]
    cpu.step()
    assert (1, ORG) in cache.live and cache.memory is bus.memory
    fresh = bytearray(0x10000)
    fresh[ORG:ORG + 2] = bytes([0x3D, 0x3D])           # DEC A / DEC A
    bus.memory = fresh
    cpu.set_state({"pc": ORG})
    cpu.step()
    assert cache.memory is fresh and cache.flushes == 1
    assert cpu.get_state()["a"] == 0                   # 1, then DEC A


def test_the_windows_kept_are_capped():
    blocks._WINDOWS.clear()
    for lo in range(70):
        blocks._window_arrays(lo, 0x10000)
        assert len(blocks._WINDOWS) <= 64
    assert (69, 0x10000) in blocks._WINDOWS
    assert blocks._window_arrays(0, 0x10000)[0][0] == 1


def test_a_flush_after_a_compile_unmarks_every_code_byte():
    program = bytes([0x3C, 0x3C, 0x76])                 # INC A / INC A / HALT
    bus = FlatBus()
    bus.memory[ORG:ORG + 3] = program
    cpu = Z80(bus, engine="blocks", block_options=dataclasses.replace(blocks.DEFAULT_OPTIONS, hot_after=1))
    cpu.set_state({"pc": ORG, "sp": 0xF000, "a": 0})
    assert cpu.run(1000) == "halt"
    cache = cpu._core["block_cache"]
    assert cache.code_map[ORG] == 1 and cache.direct[ORG] == 0
    cache.flush()
    assert not any(cache.code_map) and cache.live == {} and cache.owners == {}
    assert cache.direct == blocks._window_arrays(0, 0x10000)[0]
    # a write where the code was is a plain store now: no invalidation
    before = cache.invalidations
    bus.memory[0x9000] = 0
    cpu.set_state({"pc": 0x9000, "h": 0x80, "l": 0x00, "a": 0x3D, "halted": False})
    bus.memory[0x9000:0x9002] = bytes([0x77, 0x76])    # LD (HL),A / HALT
    assert cpu.run(cpu.tstates + 1000) == "halt"
    assert bus.memory[ORG] == 0x3D and cache.invalidations == before


# ---------------------------------------- known_after: a start the process knows

# 8000 LD B,n / 8002 loop: INC A / 8003 DJNZ loop / 8005 HALT: the loop's
# start is entered n - 1 times
def _loop_cpu(passes: int, options: blocks.BlockOptions, loop_body: int = 0x3C):
    bus = FlatBus()
    program = bytes([0x06, passes, loop_body, 0x10, 0xFD, 0x76])
    bus.memory[ORG:ORG + len(program)] = program
    cpu = Z80(bus, engine="blocks", block_options=options)
    cpu.set_state({"pc": ORG, "sp": 0xF000, "a": 0})
    return cpu, cpu._core["block_cache"]


_KNOWN = dataclasses.replace(blocks.DEFAULT_OPTIONS, hot_after=40, known_after=5)


def test_a_start_the_process_has_compiled_is_installed_on_its_known_after_th_entry():
    blocks.forget_code()
    first, first_cache = _loop_cpu(41, _KNOWN)                  # 40 entries: compiled at 40
    assert first.run(100_000) == "halt"
    assert (0, ORG + 2) in first_cache.live and blocks._KNOWN_STARTS[ORG + 2]
    compiled = dict(blocks._code_objects)
    for entries, installed in ((4, False), (5, True)):
        cpu, cache = _loop_cpu(entries + 1, _KNOWN)
        assert cpu.run(100_000) == "halt"
        assert ((0, ORG + 2) in cache.live) is installed, entries
        assert cpu.get_state()["a"] == entries + 1
    assert blocks._code_objects == compiled                     # nothing compiled anew


def test_a_known_start_with_other_bytes_counts_on_to_hot_after():
    blocks.forget_code()
    first, _ = _loop_cpu(41, _KNOWN)                            # INC A at the loop: compiled
    assert first.run(100_000) == "halt"
    for entries, compiled in ((39, False), (40, True)):         # DEC A there: not held
        cpu, cache = _loop_cpu(entries + 1, _KNOWN, loop_body=0x3D)
        assert cpu.run(100_000) == "halt"
        assert ((0, ORG + 2) in cache.live) is compiled, entries
        assert cpu.get_state()["a"] == (-(entries + 1)) & 0xFF
        if not compiled:
            assert cache.heat[ORG + 2] == entries and ORG + 2 not in cache.early


def test_known_after_at_or_above_hot_after_changes_nothing():
    blocks.forget_code()
    options = dataclasses.replace(_KNOWN, known_after=40)
    first, _ = _loop_cpu(41, options)
    assert first.run(100_000) == "halt"
    cpu, cache = _loop_cpu(40, options)                         # 39 entries: still cold
    assert cpu.run(100_000) == "halt"
    assert (0, ORG + 2) not in cache.live and cache.early == set()
    assert cache.heat[ORG + 2] == 39


def test_a_flush_forgets_the_early_tries():
    blocks.forget_code()
    first, _ = _loop_cpu(41, _KNOWN)
    first.run(100_000)
    cpu, cache = _loop_cpu(3, _KNOWN)                           # 2 entries: tried at 5, not yet
    cpu.run(100_000)
    assert ORG + 2 in cache.early and cache.heat[ORG + 2] == 40 - 5 + 2
    cache.flush()
    assert cache.early == set() and not any(cache.heat)


@pytest.mark.parametrize("bad", [0, -1, blocks.MAX_HOT_AFTER + 1, True, 1.5, "5"])
def test_known_after_is_an_entry_count(bad):
    with pytest.raises(ValueError, match="known_after"):
        dataclasses.replace(blocks.DEFAULT_OPTIONS, known_after=bad)
    assert dataclasses.replace(blocks.DEFAULT_OPTIONS, known_after=blocks.MAX_HOT_AFTER).known_after == 0xFFFF


def test_forget_code_forgets_the_known_starts():
    first, _ = _loop_cpu(41, _KNOWN)
    first.run(100_000)
    assert any(blocks._KNOWN_STARTS) and blocks._code_objects
    blocks.forget_code()
    assert not any(blocks._KNOWN_STARTS) and not blocks._code_objects and not blocks._decoded


def test_window_arrays_clip_the_bus_s_window_to_memory():
    # a bus may give a floor below 0 or a ceiling past FFFFH: the window is
    # what of it lies in memory, and one pair serves both spellings
    assert blocks._window_arrays(-5, 0x20000) is blocks._window_arrays(0, 0x10000)
    assert blocks._window_arrays(0x4000, 0x10001) is blocks._window_arrays(0x4000, 0x10000)
    direct, _ = blocks._window_arrays(-1, 1)
    assert direct[0] == 1 and direct[1] == 0 and direct[0x10000] == 0
