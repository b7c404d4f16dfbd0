"""The cycle-level bus engine (emu/z80/cycles.py) and the spec's machine cycles.

* SingleStepTests ``cycles`` arrays, entry by entry (address, data where the
  test gives one, pins), on a sample of files in the default run and on
  every file under ``-m slow``;
* the fast and the cycle engine agree on final state, T-states and port
  T-states: on the SingleStepTests (inside the --cycles comparison), on
  @STEP runs of the Table 17 driver and on interrupts;
* the spec itself: T-states are the sum of the cycles; the I/O offsets.
"""

from __future__ import annotations

import gzip
import json

import pytest

from emu.minimover import armbasic
from emu.conformance_data import conformance_dir
from emu.z80 import isa
from emu.z80.bus import FlatBus
from emu.z80.cpu import HANDLERS, Z80
from emu.z80.cycles import CycleEngine, format_states, io_tstates, sst_cycles
from emu.z80.singlestep import format_difference, run_file, run_test

# The default run checks these files (every kind of machine cycle, every
# table, both outcomes of the conditionals and block repeats, I/O, the
# DD CB forms, EX (SP),HL's write order) plus every 40th file.
SAMPLE = ("00", "03", "08", "10", "18", "20", "22", "2a", "34", "36", "76", "c0", "c1", "c4",
          "c5", "c7", "cb_06", "cb_46", "cb_c6", "d3", "db", "e3", "f9", "dd_e3", "dd_36",
          "dd_34", "dd_cb____06", "dd_cb____46", "fd_cb____c6", "dd_00", "ed_40", "ed_41",
          "ed_47", "ed_57", "ed_67", "ed_43", "ed_4b", "ed_45", "ed_a0", "ed_a1", "ed_a2",
          "ed_a3", "ed_b0", "ed_b1", "ed_b2", "ed_b3", "ed_bb", "ed_00")


def _all_files():
    root = conformance_dir()
    if root is None:
        return []
    return sorted(p.name for p in (root / "singlestep").glob("*.json.gz"))


def _sample_files():
    files = _all_files()
    if not files:
        return ["(conformance folder missing)"]
    chosen = {name + ".json.gz" for name in SAMPLE} | set(files[::40])
    return sorted(chosen & set(files))


def _check_file(conformance, name):
    results = run_file(conformance / "singlestep" / name, cycles=True)
    failed = [r for r in results if not r.passed]
    detail = " | ".join(f"{r.name}: " + "; ".join(format_difference(d) for d in r.differences[:4])
                        for r in failed[:3])
    assert len(results) == 100 and not failed, f"{name}: {len(failed)} failed; {detail}"


@pytest.mark.parametrize("name", _sample_files())
def test_cycles_match_singlestep_sample(conformance, name):
    _check_file(conformance, name)


@pytest.mark.slow
@pytest.mark.parametrize("name", _all_files() or ["(conformance folder missing)"])
def test_cycles_match_singlestep_every_file(conformance, name):
    _check_file(conformance, name)


def _first_test(conformance, name):
    return json.loads(gzip.decompress((conformance / "singlestep" / name).read_bytes()))[0]


def test_the_cycle_comparison_notices_a_wrong_entry(conformance):
    test = _first_test(conformance, "e3.json.gz")
    assert run_test(test, cycles=True).passed
    for k, field in ((3, 0), (6, 1), (12, 2)):
        broken = json.loads(json.dumps(test))
        entry = broken["cycles"][k]
        entry[field] = "r---" if field == 2 else (entry[field] ^ 1)
        result = run_test(broken, cycles=True)
        assert [d[0] for d in result.differences] == [f"cycle[{k}]"], result.differences
    shorter = json.loads(json.dumps(test))
    shorter["cycles"].pop()
    names = [d[0] for d in run_test(shorter, cycles=True).differences]
    assert "tstates" in names and f"cycle[{len(shorter['cycles'])}]" in names


def test_null_data_in_the_test_is_a_floating_bus_and_not_compared(conformance):
    # ed_b0 (LDIR): T-state 2 of the M1 carries the opcode; the test data
    # lists it.  Where the test gives null, any value of ours is accepted.
    test = _first_test(conformance, "ed_b0.json.gz")
    assert test["cycles"][3][1] is None
    loose = json.loads(json.dumps(test))
    loose["cycles"][2][1] = None          # the opcode not given: not compared
    assert run_test(loose, cycles=True).passed


def test_io_offsets_are_the_singlestep_i_pins():
    # (An encoding's T-states are its cycles' sum by construction, so that is
    # no test; tests/z80/test_isa_timing.py checks every count against
    # SingleStepTests' cycle lists, and the cycle engine's conformance run
    # checks every T-state's pins.)  T3 of the I/O cycle: SingleStepTests' 'i' pins
    assert isa.BASE[0xD3].io_at == 9 and isa.BASE[0xDB].io_at == 9
    assert isa.ED[0x51].io_at == 10 and isa.ED[0x78].io_at == 10
    assert isa.ED[0xA2].io_at == 11 and isa.ED[0xA3].io_at == 14
    assert isa.cycles_text(isa.INDEXED[0xDD][0x34].cycles) == "4,4,3,5,4,3"


def test_every_handler_returns_the_spec_tstates():
    # the generated code holds the spec's numbers, not its own
    for (table, opcode), handler in HANDLERS.items():
        if handler.entry.cycles is None:
            continue
        returns = {int(n) for n in __import__("re").findall(r"\breturn (\d+)", handler.body)}
        expected = {handler.tstates} | ({handler.tstates_taken} - {None})
        assert returns <= expected, (table, opcode, handler.mnemonic, returns, expected)


def _machine(code: bytes, org: int = 0x1000):
    bus = FlatBus()
    bus.load(org, code)
    cpu = Z80(bus)
    cpu.set_state({"pc": org, "sp": 0x8000})
    return bus, cpu


def test_interrupts_and_halt_are_laid_out_to_their_tstates():
    # EI; HALT; then IM 1 / IM 2 / NMI responses, on the cycle engine
    for im, data in ((1, 0xFF), (2, 0x40), (0, 0xFF)):
        code = bytes([0xED, (0x46, 0x56, 0x5E)[im], 0xFB, 0x76])
        bus, cpu = _machine(code)
        bus.memory[0x2040:0x2042] = b"\x00\x30"
        cpu.set_state({"i": 0x20})
        fast_bus, fast = _machine(code)
        fast_bus.memory[0x2040:0x2042] = b"\x00\x30"
        fast.set_state({"i": 0x20})
        engine = CycleEngine(cpu)
        for _ in range(3):
            engine.step()
            fast.step()
        start, states = engine.step()        # a HALT M1
        assert len(states) == 4 == fast.step()
        cpu.int_data = fast.int_data = data
        cpu.int_line = fast.int_line = True
        start, states = engine.step()
        taken = fast.step()
        assert len(states) == taken == {0: 13, 1: 13, 2: 19}[im]
        assert any(p[3] == "i" and p[4] == "1" for _a, _d, p in states)   # INTA
        assert cpu.get_state() == fast.get_state()
        writes = [(a, d) for a, d, p in states if p[1] == "w"]
        assert writes == [(0x7FFF, 0x10), (0x7FFE, 0x04)]     # PC 1004H pushed
    bus, cpu = _machine(bytes([0x00, 0x00]))
    cpu.nmi()
    start, states = CycleEngine(cpu).step()
    assert len(states) == 11 and cpu.get_state()["pc"] == 0x66


def test_the_cycle_engine_passes_every_access_to_the_machines_bus():
    # ROM below write_floor stays unwritten, a hooked read goes to bus.read
    class Rom(FlatBus):
        def __init__(self):
            super().__init__()
            self.write_floor = 0x4000
            self.read_hook_lo, self.read_hook_hi = 0x3800, 0x3900
            self.reads, self.writes = [], []

        def read(self, addr):
            self.reads.append(addr)
            return 0x5A

        def write(self, addr, value):
            self.writes.append((addr, value))

    code = bytes([0x21, 0x00, 0x38, 0x7E, 0x32, 0x00, 0x20, 0x32, 0x00, 0x50, 0x76])
    bus = Rom()
    bus.load(0x4000, code)
    cpu = Z80(bus)
    cpu.set_state({"pc": 0x4000})
    assert CycleEngine(cpu).run(1000) == "halt"
    assert bus.reads == [0x3800] and bus.writes == [(0x2000, 0x5A)]
    assert bus.memory[0x2000] == 0 and bus.memory[0x5000] == 0x5A
    assert bus.write_floor == 0x4000 and bus.read_hook_hi == 0x3900   # restored


def _step_runs(cycle: bool):
    runner = armbasic.StepRunner(1)
    if cycle:
        runner.machine.cycle_engine = CycleEngine(runner.machine.cpu)
    calls = [runner.step(50, 3, 2, -1, 0, 1, 2), runner.step(10, -2, 0, 0, 1)]
    return runner, calls


def test_fast_and_cycle_engine_agree_on_step_runs():
    fast_runner, fast_calls = _step_runs(False)
    cycle_runner, cycle_calls = _step_runs(True)
    for a, b in zip(fast_calls, cycle_calls):
        assert (a.start_tstate, a.tstates, a.phase_after) == (b.start_tstate, b.tstates, b.phase_after)
        assert a.latch_writes == b.latch_writes
        assert a.events["tstate"].tolist() == b.events["tstate"].tolist()
    assert fast_runner.machine.cpu.get_state() == cycle_runner.machine.cpu.get_state()
    assert fast_runner.card.latch_events == cycle_runner.card.latch_events


def test_port_tstates_of_the_cycle_view_are_the_fast_engines():
    code = bytes.fromhex("3E0A019800ED79D3990E9FED78EDA3EDA276")
    bus, cpu = _machine(code)
    cpu.set_state({"h": 0x20, "l": 0x00})
    engine = CycleEngine(cpu)
    seen = []
    while not cpu.halted:
        start, states = engine.step()
        assert io_tstates(start, states) == [t for _p, _v, t in engine.io]
        seen += engine.io
    stamped = sorted([t for _p, _v, t in bus.io_writes] + [t for _p, _v, t in bus.io_reads])
    assert [t for _p, _v, t in seen] == stamped and len(stamped) == 5


def test_format_states_prints_one_line_per_tstate():
    bus, cpu = _machine(bytes([0xD3, 0x98]))
    start, states = CycleEngine(cpu).step()
    lines = list(format_states(start, states))
    assert len(lines) == 11
    assert lines[9].split() == ["T9", "FF98", "FF", "-w-i--"]
    assert sst_cycles(states)[9] == [0xFF98, 0xFF, "-w-i"]
