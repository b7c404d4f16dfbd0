"""Tiered execution in the block engine (blocks.BlockOptions.hot_after).

A block start is compiled on its hot_after-th entry; before that its code
runs on the per-instruction handlers.  Each test pins one edge of that: the
entry on which a start is promoted (not one before, not one after), what
counts as an entry, the counters after a write into code and after a flush,
single steps, and runs that end, take an interrupt, stop on request or meet
a breakpoint exactly at the moment of promotion, each against the closure
engine.  The differential tests with a low threshold are in test_blocks.py.
"""

from __future__ import annotations

import dataclasses

import pytest

from emu.z80 import blocks
from emu.z80.bus import FlatBus
from emu.z80.cpu import Z80

ORG = 0x8000
STACK = 0xF000
LOOP = ORG + 2


def _options(hot_after: int) -> blocks.BlockOptions:
    # known_after off: a start another test compiled would be tried early
    # (tests/z80/test_block_engine_arrays.py pins that)
    return dataclasses.replace(blocks.DEFAULT_OPTIONS, hot_after=hot_after, known_after=blocks.MAX_HOT_AFTER)


def _count_loop(passes: int) -> bytes:
    # 8000 LD B,passes / 8002 loop: INC A / 8003 DJNZ loop / 8005 HALT:
    # the loop's start is entered passes - 1 times (each taken DJNZ)
    return bytes([0x06, passes, 0x3C, 0x10, 0xFD, 0x76])


class _Bus(FlatBus):
    """Port 42H writes are logged; the n-th one (``stop_on``) calls request_stop()."""

    cpu = None
    stop_on = None

    def io_write(self, port, value, tstate):
        super().io_write(port, value, tstate)
        if self.stop_on is not None and len(self.io_writes) == self.stop_on:
            self.cpu.request_stop()


def _cpu(program: bytes, engine: str = "blocks", hot_after: int | None = None, bus=None, options=None):
    bus = bus if bus is not None else _Bus()
    bus.memory[ORG:ORG + len(program)] = program
    bus.memory[0x38:0x3A] = bytes([0xFB, 0xC9])     # IM 1: EI / RET
    bus.memory[0x66:0x68] = bytes([0xED, 0x45])     # NMI: RETN
    if hot_after is not None:
        options = _options(hot_after)
    cpu = bus.cpu = Z80(bus, engine=engine, block_options=options)
    cpu.set_state({"pc": ORG, "sp": STACK, "a": 0, "im": 1, "tstates": 0})
    return cpu, bus


def _cache(cpu):
    return cpu._core["block_cache"]


def _live_starts(cpu) -> set:
    return {start for kind, start in _cache(cpu).live if kind == 0}


# ---------------------------------------------------------------- options

def test_hot_after_is_an_entry_count():
    assert blocks.BlockOptions(hot_after=1).hot_after == 1
    assert blocks.BlockOptions(hot_after=blocks.MAX_HOT_AFTER).hot_after == 0xFFFF
    for bad in (0, -1, blocks.MAX_HOT_AFTER + 1, True, 2.0, "8"):
        with pytest.raises(ValueError, match="hot_after"):
            blocks.BlockOptions(hot_after=bad)


def test_the_cpu_takes_its_threshold_from_its_options():
    cpu, _ = _cpu(_count_loop(3), hot_after=7)
    assert _cache(cpu).options.hot_after == 7
    cpu.run(10_000)
    assert _cache(cpu).heat[LOOP] == 2          # two entries of 7: still cold


# ------------------------------------------------------- promotion's edge

@pytest.mark.parametrize("hot_after", [2, 3, 17])
def test_a_start_is_compiled_on_its_hot_after_th_entry(hot_after):
    # hot_after - 1 entries leave the loop cold; one more compiles it
    for entries, compiled in ((hot_after - 1, False), (hot_after, True)):
        cpu, _ = _cpu(_count_loop(entries + 1), hot_after=hot_after)
        assert cpu.run(100_000) == "halt"
        assert (LOOP in _live_starts(cpu)) is compiled, entries
        assert cpu.get_state()["a"] == entries + 1
        # a compiled start's count holds HOT: the cold loop's jump there returns to run()
        assert _cache(cpu).heat[LOOP] == (blocks.HOT if compiled else entries)


def test_hot_after_1_compiles_every_start_on_its_first_entry():
    cpu, _ = _cpu(_count_loop(2), hot_after=1)
    cpu.run(100_000)
    assert ORG in _live_starts(cpu)            # the program's first block, at once
    cpu, _ = _cpu(_count_loop(2), hot_after=2)
    cpu.run(100_000)
    assert _live_starts(cpu) == set() and _cache(cpu).heat[ORG] == 1


def test_neither_a_fall_through_nor_a_jump_to_the_next_instruction_is_an_entry():
    # 8000 LD B,1 / 8002 JR 8004 (to the next instruction) / 8004 INC A /
    # 8005 JP 8008 (the next instruction too) / 8008 LD IX,0 / 800C HALT:
    # the only entry is the run's start
    program = bytes([0x06, 0x01, 0x18, 0x00, 0x3C, 0xC3, 0x08, 0x80, 0xDD, 0x21, 0x00, 0x00, 0x76])
    cpu, _ = _cpu(program, hot_after=100)
    assert cpu.run(10_000) == "halt"
    heat = _cache(cpu).heat
    # ... nor is the fall-through of a 4-byte instruction (8008 LD IX,0)
    assert [heat[ORG + i] for i in range(len(program))] == [1] + [0] * 12
    # JP 8009 is five bytes past itself: a transfer, counted at its target
    program = bytes([0x06, 0x01, 0x18, 0x00, 0x3C, 0xC3, 0x0A, 0x80, 0x00, 0x00, 0x76])
    cpu, _ = _cpu(program, hot_after=100)
    cpu.run(10_000)
    heat = _cache(cpu).heat
    assert heat[ORG] == 1 and heat[ORG + 10] == 1 and heat[ORG + 8] == 0


def test_a_jump_to_itself_counts_every_pass():
    # 8000 LD B,5 / 8002 DJNZ 8002 / 8004 HALT: DJNZ to itself, 4 taken
    program = bytes([0x06, 0x05, 0x10, 0xFE, 0x76])
    cpu, _ = _cpu(program, hot_after=100)
    cpu.run(10_000)
    assert _cache(cpu).heat[ORG + 2] == 4


def test_a_compiled_start_reached_by_a_jump_leaves_the_cold_loop():
    # the loop compiled in the first run; the second run (PC back at 8000)
    # enters it from cold code and must run the block, not the handlers
    cpu, _ = _cpu(_count_loop(10), hot_after=3)
    cpu.run(100_000)
    assert LOOP in _live_starts(cpu)
    block = _cache(cpu).blocks[LOOP]
    calls = []

    def counting():
        calls.append(1)
        return block()

    _cache(cpu).blocks[LOOP] = counting
    cpu.set_state({"pc": ORG, "halted": False, "a": 0})
    cpu.run(cpu.tstates + 100_000)
    assert calls == [1] and cpu.get_state()["a"] == 10


def test_the_first_block_does_the_same_at_every_threshold():
    results = set()
    for engine, hot_after in (("closures", None), ("blocks", 1), ("blocks", 2), ("blocks", 9),
                              ("blocks", 10), ("blocks", 11), ("blocks", 0xFFFF)):
        cpu, _bus = _cpu(_count_loop(11), engine, hot_after)
        results.add((cpu.run(100_000), tuple(sorted(cpu.get_state().items()))))
    assert len(results) == 1


# ------------------------------------------------- code written at promotion

# 8000 LD C,2 / 8002 LD B,n / 8004 loop: INC A / 8005 DJNZ loop /
# 8007 LD HL,8004 / 800A LD (HL),3DH (INC A -> DEC A) / 800C DEC C /
# 800D JR NZ,8002 / 800F HALT: pass 2 must count A back down to 0
def _rewriting_loop(passes: int) -> bytes:
    return bytes([0x0E, 0x02, 0x06, passes, 0x3C, 0x10, 0xFD, 0x21, 0x04, 0x80, 0x36, 0x3D,
                  0x0D, 0x20, 0xF3, 0x76])


@pytest.mark.parametrize("hot_after", [1, 2, 4, 5, 6])
def test_code_written_into_a_start_before_or_after_promotion(hot_after):
    # 5 passes: the loop's start is entered 4 times in pass 1, so with
    # hot_after 4 it was compiled on the last entry, with 5 it is written while
    # one entry short, with 6 it is promoted in pass 2 only
    cpu, bus = _cpu(_rewriting_loop(5), hot_after=hot_after)
    after_write = 7 + 7 + 4 * 17 + 12 + 10 + 10
    cpu.run(after_write)
    assert cpu.tstates == after_write and cpu.get_state()["pc"] == 0x800C
    cache = _cache(cpu)
    assert bus.memory[0x8004] == 0x3D
    assert (0, 0x8004) not in cache.live                 # nothing stale left live
    assert cache.blocks[0x8004] is cache.cold and cache.heat[0x8004] == (4 if hot_after > 4 else 0)
    assert cpu.run(100_000) == "halt"
    assert cpu.get_state()["a"] == 0
    closures, _ = _cpu(_rewriting_loop(5), "closures")
    closures.run(100_000)
    assert cpu.get_state() == closures.get_state()


def test_a_write_around_the_cpu_is_run_as_written():
    # the loop compiled, then poked between runs (a loader): the next run
    # finds it (sync) and forgets the loop's block; the program's start, on
    # its second entry, is promoted from the new bytes
    cpu, bus = _cpu(_count_loop(6), hot_after=2)
    cpu.run(100_000)
    cache = _cache(cpu)
    assert _live_starts(cpu) == {LOOP} and cache.heat[ORG] == 1
    bus.memory[LOOP] = 0x3D                              # INC A -> DEC A
    cpu.set_state({"pc": ORG, "halted": False, "a": 0})
    cpu.run(cpu.tstates + 100_000)
    assert cpu.get_state()["a"] == 0x100 - 6
    assert cache.invalidations == 1 and ORG in _live_starts(cpu)
    assert all(cache.shadow[x] == bus.memory[x] for span in cache.live.values() for x in span)


def test_a_flush_sends_every_start_back_to_cold():
    cpu, _ = _cpu(_count_loop(6), hot_after=2)
    cpu.run(100_000)
    cache = _cache(cpu)
    cpu.set_state({"pc": ORG, "halted": False})
    cpu.step()
    assert cache.live and cache.heat[ORG] == 1 and cache.single_heat[ORG] == 1
    cache.flush()
    assert not cache.live and set(cache.blocks) == {cache.cold}
    assert not any(cache.heat) and not any(cache.single_heat.values())


# ------------------------------------------------------------ single steps

def test_near_a_stop_cold_instructions_run_on_the_handlers():
    # a compiled loop run to a budget inside it: the instructions before the
    # stop run one by one (run_singles), as singles only once they are hot
    for hot_after, compiled in ((3, False), (1, True)):
        cpu, _ = _cpu(_count_loop(200), hot_after=hot_after)
        cpu.run(7 + 20 * 17 + 2)                   # stops after an INC A: its DJNZ would not fit
        cache = _cache(cpu)
        assert LOOP in _live_starts(cpu)
        singles = {start for kind, start in cache.live if kind == 1}
        assert bool(singles) is compiled, hot_after
        assert any(cache.single_heat.values()) is not compiled

def test_step_compiles_a_single_on_its_hot_after_th_step():
    # 8000 JR 8000: every step runs the same instruction
    for hot_after in (1, 3):
        cpu, _ = _cpu(bytes([0x18, 0xFE]), hot_after=hot_after)
        for n in range(1, 5):
            assert cpu.step() == 12
            compiled = (1, ORG) in _cache(cpu).live
            assert compiled is (n >= hot_after), (hot_after, n)
        assert _cache(cpu).single_heat[ORG] == 0


def test_a_single_invalidated_goes_back_to_cold():
    cpu, bus = _cpu(bytes([0x3C, 0x18, 0xFD]), hot_after=2)       # INC A / JR 8000
    for _ in range(4):
        cpu.step()
    cache = _cache(cpu)
    assert (1, ORG) in cache.live
    bus.memory[ORG] = 0x3D                                        # DEC A, around the CPU
    cpu.step()                                                    # the JR
    cpu.step()                                                    # 8000 again: the new byte
    assert (1, ORG) not in cache.live and cache.single_heat[ORG] == 1
    assert cpu.get_state()["a"] == 1


# ------------------------------- runs that end or are interrupted at promotion

# 8000 LD B,12 / 8002 loop: OUT (42H),A / 8004 INC A / 8005 DJNZ loop / 8007 HALT
_OUT_LOOP = bytes([0x06, 12, 0xD3, 0x42, 0x3C, 0x10, 0xFB, 0x76])
_PASS = 11 + 4 + 13
_PROMOTION = 7 + 3 * _PASS          # the loop's third entry: promoted with hot_after 3


def _play(engine, budget, action):
    cpu, bus = _cpu(_OUT_LOOP, engine, 3 if engine == "blocks" else None)
    runs = [cpu.run(budget)]
    if action == "int":
        cpu.set_state({"iff1": 1, "iff2": 1})
        cpu.int_line = True
    elif action == "nmi":
        cpu.nmi()
    runs.append(cpu.run(budget + 40))
    cpu.int_line = False
    runs.append(cpu.run(100_000))
    return runs, cpu.get_state(), bus.io_writes, bytes(bus.memory)


@pytest.mark.parametrize("action", ["budget", "int", "nmi"])
def test_budgets_and_interrupts_around_the_moment_of_promotion(action):
    for budget in range(_PROMOTION - 14, _PROMOTION + 15):
        assert _play("blocks", budget, action) == _play("closures", budget, action), budget


@pytest.mark.parametrize("stop_on", [1, 2, 3, 4, 5])
def test_a_stop_requested_by_a_device_at_promotion(stop_on):
    # the OUT of pass stop_on asks the CPU to stop: pass 3's is the first
    # instruction of the block just compiled
    results = []
    for engine in ("blocks", "closures"):
        bus = _Bus()
        bus.stop_on = stop_on
        cpu, _ = _cpu(_OUT_LOOP, engine, 3 if engine == "blocks" else None, bus=bus)
        reason = cpu.run(100_000)
        results.append((reason, cpu.get_state(), list(bus.io_writes)))
    assert results[0] == results[1]
    assert results[0][0] == "stopped" and len(results[0][2]) == stop_on


@pytest.mark.parametrize("hot_after", [2, 3, 4])
def test_breakpoints_at_the_moment_of_promotion(hot_after):
    # the debugger's checked loop stops at the loop's start on every pass;
    # plain runs between the stops promote it on the hot_after-th entry
    from functools import partial

    from emu.debugger import Debugger
    from emu.machine import BareMachine

    runs = []
    for engine, options in (("blocks", _options(hot_after)), ("closures", None)):
        machine = BareMachine([(ORG, _OUT_LOOP)], entry=ORG, sp=STACK,
                              cpu_class=partial(Z80, engine=engine, block_options=options))
        machine.cpu.run(7 + (hot_after - 1) * _PASS)      # cold, one entry short of promotion
        debugger = Debugger(machine)
        debugger.add_breakpoint("exec", LOOP + 2)          # INC A
        stops = []
        for n in range(30):
            if n % 3 == 2:
                machine.cpu.run(machine.cpu.tstates + _PASS)   # a plain run: blocks
            stop = debugger.run(100_000)
            stops.append((stop.reason, stop.pc, stop.tstates, stop.state))
            if stop.reason in ("halt", "budget", "stopped"):
                break
        runs.append(stops)
    assert runs[0] == runs[1]
    assert runs[0][-1][0] == "halt" and runs[0][0][0] == "breakpoint"


# ------------------------------------------------------- port T-states, Table 17

@pytest.mark.parametrize("hot_after", [2, 7, None])
def test_table17_latch_writes_at_the_same_t_states_across_promotion(hot_after, monkeypatch):
    # Table 17's passes promote its loops mid-@STEP (None: the default
    # threshold, 8192 entries: a move of 240 base steps at D = 50 enters the
    # delay loop's start more often than that, and the assert below checks a
    # block was compiled); every latch write and arm step event as on the closures
    from emu.minimover.armbasic import StepRunner

    move = (20, 60, -40, 30, 20, -10, 5)
    if hot_after is not None:
        monkeypatch.setattr(blocks, "DEFAULT_OPTIONS", _options(hot_after))
    else:
        move = (50, 240, -40, 30, 20, -10, 5)
    calls = []
    for engine in ("blocks", "closures"):
        runner = StepRunner(1, engine=engine)
        calls.append(runner.step(*move))
        if engine == "blocks":
            assert runner.machine.cpu.block_stats()["compiled"] > 0
    a, b = (dataclasses.asdict(call) for call in calls)
    events_a, events_b = a.pop("events"), b.pop("events")
    assert a == b                                   # T-states, latch writes with their T-states
    assert events_a.tobytes() == events_b.tobytes()
    assert len(a["latch_writes"]) > 100


def test_a_stepped_cpu_goes_without_the_cycle_collector():
    # Z80.__del__ releases the block cache; nothing of tiering may keep a
    # cycle (cold() naming itself did: every CPU then waited for the cycle
    # collector, 2 ms each, most of a SingleStepTests case).  (A CPU that
    # has run() is still left to the collector, as before tiering.)
    import gc
    import weakref

    gc.collect()
    gc.disable()
    try:
        for hot_after in (1, 3):
            bus = FlatBus()
            bus.memory[ORG:ORG + 6] = _count_loop(9)
            cpu = Z80(bus, engine="blocks", block_options=_options(hot_after))
            cpu.set_state({"pc": ORG})
            for _ in range(3):
                cpu.step()
            gone = weakref.ref(cpu._core["block_cache"])
            del cpu
            assert gone() is None, hot_after
    finally:
        gc.enable()


# ------------------------------------- long cold stretches (hot_tstates, weigh_after)

# 8000 NOP x6 / 8006 JP 8000: 34 T a pass, its start entered by each JP
_NOP_LOOP = bytes([0x00] * 6 + [0xC3, 0x00, 0x80])
_NOP_PASS = 6 * 4 + 10


def _weighing(hot_after: int, hot_tstates: int, weigh_after: int) -> blocks.BlockOptions:
    return dataclasses.replace(_options(hot_after), hot_tstates=hot_tstates, weigh_after=weigh_after)


def _nop_loop(options: blocks.BlockOptions):
    return _cpu(_NOP_LOOP, options=options)[0]


def test_the_t_states_per_entry_come_from_hot_tstates_and_hot_after():
    assert blocks.BlockOptions(hot_after=100, hot_tstates=4000).tstates_per_entry == 40
    assert blocks.BlockOptions(hot_after=100, hot_tstates=4099).tstates_per_entry == 40
    assert blocks.BlockOptions(hot_after=100, hot_tstates=99).tstates_per_entry == 1     # never 0
    assert blocks.BlockOptions(hot_tstates=1, weigh_after=0).weigh_after == 0
    for name, bad in (("hot_tstates", 0), ("hot_tstates", -5), ("hot_tstates", True), ("weigh_after", -1),
                      ("weigh_after", 1.5), ("weigh_after", "0")):
        with pytest.raises(ValueError, match=name):
            blocks.BlockOptions(**{name: bad})


def test_a_cold_stretch_counts_its_t_states_as_entries_past_weigh_after():
    # one run of 3400 T from 8000: its entry, 100 JPs back to it, and then
    # the stretch's 3400 T at 40 T an entry: 1 + 100 + 85
    for weigh_after, weighed in ((0, True), (3399, True), (3400, False), (10 ** 9, False)):
        cpu = _nop_loop(_weighing(1000, 40_000, weigh_after))
        cpu.run(100 * _NOP_PASS)
        assert cpu.tstates == 3400
        heat = _cache(cpu).heat[ORG]
        assert heat == 1 + 100 + (85 if weighed else 0), (weigh_after, heat)
        assert not _live_starts(cpu)


def test_a_stretch_never_weighs_a_start_past_its_next_entry():
    # the weight stops one short of hot_after: the start compiles on the
    # entry that follows, not inside the stretch that was cold
    cpu = _nop_loop(_weighing(1000, 2000, 0))         # 2 T an entry: 1 + 100 + 1700 is past 999
    cpu.run(100 * _NOP_PASS)
    assert _cache(cpu).heat[ORG] == 999 and not _live_starts(cpu)
    cpu.run(cpu.tstates + 3 * _NOP_PASS)              # its next entry (run() enters it)
    assert _live_starts(cpu) == {ORG} and _cache(cpu).heat[ORG] == blocks.HOT
    # promoted early or not, the machine is the same
    reference = _nop_loop(_weighing(1000, 2000, 10 ** 9))
    reference.run(100 * _NOP_PASS)
    reference.run(reference.tstates + 3 * _NOP_PASS)
    assert not _live_starts(reference) and reference.get_state() == cpu.get_state()


def test_a_start_compiled_inside_its_own_stretch_stays_hot():
    # the JP back to 8000 makes it due inside the stretch begun there: the
    # stretch's weight must not be added to HOT (the mark of a start not cold)
    cpu = _nop_loop(_weighing(3, 30, 0))
    cpu.run(10 * _NOP_PASS)
    assert _live_starts(cpu) == {ORG} and _cache(cpu).heat[ORG] == blocks.HOT
    assert cpu.tstates == 10 * _NOP_PASS


def test_a_stretch_weighs_only_its_own_t_states_and_the_cpu_s_count():
    # 8000 LD HL,9000h / JP (HL), compiled; 9000 NOP x6 / JP 9000 cold.
    # The stretch from 9000 begins 14 T into the run: 1 T an entry, its
    # 100 passes weigh 3400, not the run's 3414
    program = bytes([0x21, 0x00, 0x90, 0xE9])
    loop = bytes([0x00] * 6 + [0xC3, 0x00, 0x90])
    for weigh_after, weighed in ((0, 3400), (10 ** 9, 0)):
        bus = _Bus()
        bus.memory[0x9000:0x9000 + len(loop)] = loop
        cpu, _ = _cpu(program, bus=bus, options=_weighing(60_000, 60_000, weigh_after))
        cpu.run(0)                                   # (the cache's tables are made at the first run)
        _cache(cpu).compile_block(ORG)
        cpu.run(14 + 100 * _NOP_PASS)
        assert cpu.tstates == 14 + 100 * _NOP_PASS and _live_starts(cpu) == {ORG}
        assert _cache(cpu).heat[0x9000] == 1 + 100 + weighed, weigh_after
    # weigh_after is the CPU's T-state count, not the run's: a second run
    # of 3400 T from T-state 3400 is past 3500
    cpu = _nop_loop(_weighing(60_000, 60_000, 3500))
    cpu.run(100 * _NOP_PASS)
    assert _cache(cpu).heat[ORG] == 1 + 100
    cpu.run(2 * 100 * _NOP_PASS)
    assert _cache(cpu).heat[ORG] == 1 + 100 + 1 + 100 + 3400


@pytest.mark.parametrize("program, target, counted", [
    (bytes([0xC3, 0x04, 0x80, 0x00, 0x76]), 0x8004, False),        # JP nn 4 bytes on: not an entry
    (bytes([0xC3, 0x05, 0x80, 0x00, 0x00, 0x76]), 0x8005, True),   # 5 bytes on: an entry
    (bytes([0x18, 0x02, 0x00, 0x00, 0x76]), 0x8004, False),        # JR e, 4 bytes on
    (bytes([0x18, 0x03, 0x00, 0x00, 0x00, 0x76]), 0x8005, True),
])
def test_an_unprefixed_jump_counts_only_past_four_bytes_on(program, target, counted):
    # the inline count (blocks._ENTRY_COUNT) keeps the wrapper's rule
    cpu, _ = _cpu(program, hot_after=1000)
    assert cpu.run(1000) == "halt"
    assert _cache(cpu).heat[target] == int(counted)


@pytest.mark.parametrize("start", [0x0000, 0xFFFF])
def test_the_first_and_last_address_are_starts_with_counts(start):
    # JP start / start: JP 8000H ... the counts cover all 65,536 addresses
    # (heat is a list of that many: an address past its end would raise)
    bus = _Bus()
    bus.memory[start] = 0xC3                              # JP 8000H, across the wrap at FFFFH
    bus.memory[(start + 1) & 0xFFFF] = 0x00
    bus.memory[(start + 2) & 0xFFFF] = 0x80
    program = bytes([0x05, 0xCA, 0x0A, 0x80, 0xC3, start & 0xFF, start >> 8])   # DEC B / JP Z,800AH / JP start
    cpu, _ = _cpu(program + bytes(3) + bytes([0x76]), hot_after=100, bus=bus)
    cpu.set_state({"b": 4})
    assert cpu.run(10_000) == "halt"
    # B 3, 2, 1 after the DEC: JP start three times, and from there JP 8000H
    # (the run's own first entry of 8000H counts too); B 0: JP Z,800AH
    heat = _cache(cpu).heat
    assert (heat[start], heat[ORG], heat[ORG + 10]) == (3, 4, 1)
    assert len(heat) == 0x10000 and not _live_starts(cpu)
