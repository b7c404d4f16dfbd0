"""Bus pins as VCD (--vcd on run/trace/step) and trace --cycles."""

from __future__ import annotations

import pytest

from emu.cli import main
from emu.trs80.clock import CLOCK_HZ
from emu.common.vcd import read_vcd, tstate_to_ns
from peripherals.minimover import MOTOR_IDENTIFIERS as MOTOR_NAMES

# 8000  3E 42      LD A,42H       7 T
# 8002  D3 98      OUT (98H),A   11 T   /IORQ /WR at T 7 + 9 = 16
# 8004  21 00 90   LD HL,9000H   10 T
# 8007  36 07      LD (HL),07H   10 T   /MREQ /WR at T 28 + 8 = 36
# 8009  76         HALT           4 T
PROGRAM = bytes.fromhex("3E42D398210090360776")


def ns(t):
    return tstate_to_ns(t, CLOCK_HZ)


@pytest.fixture
def program(tmp_path):
    path = tmp_path / "p.bin"
    path.write_bytes(PROGRAM)
    return path


def _level_at(changes, time):
    value = None
    for when, v in changes:
        if when > time:
            break
        value = v
    return value


def test_run_vcd_has_every_pin_and_the_strobes_at_their_tstates(program, tmp_path, capsys):
    out = tmp_path / "bus.vcd"
    assert main(["run", str(program), "--org", "8000H", "--vcd", str(out)]) == 0
    vcd = read_vcd(out)
    names = set(vcd["signals"])
    assert {f"z80.A{k}" for k in range(16)} | {f"z80.D{k}" for k in range(8)} <= names
    assert {"z80.A", "z80.D", "z80.nM1", "z80.nMREQ", "z80.nIORQ", "z80.nRD", "z80.nWR",
            "z80.nRFSH"} <= names
    assert vcd["widths"]["z80.A"] == 16 and vcd["widths"]["z80.D"] == 8
    s = vcd["signals"]
    # OUT (98H),A: /IORQ and /WR low exactly in T-state 16, port A:n = 4298H
    assert s["z80.nIORQ"] == [(0, 1), (ns(16), 0), (ns(17), 1)]
    assert _level_at(s["z80.A"], ns(16)) == 0x4298 and _level_at(s["z80.D"], ns(16)) == 0x42
    assert _level_at(s["z80.nWR"], ns(16)) == 0 and _level_at(s["z80.nWR"], ns(17)) == 1
    # LD (HL),07H: the memory write in T-state 36
    assert _level_at(s["z80.nMREQ"], ns(36)) == 0 and _level_at(s["z80.nWR"], ns(36)) == 0
    assert _level_at(s["z80.A"], ns(36)) == 0x9000 and _level_at(s["z80.D"], ns(36)) == 0x07
    # every M1: /M1 low in T1-T2, /RFSH low in T3-T4 with I:R on the bus
    assert _level_at(s["z80.nM1"], ns(0)) == 0 and _level_at(s["z80.nM1"], ns(2)) == 1
    assert _level_at(s["z80.nRFSH"], ns(2)) == 0 and _level_at(s["z80.A"], ns(2)) == 0x0000
    assert _level_at(s["z80.A"], ns(9)) == 0x0001               # the second M1's refresh, R = 1
    assert vcd["times"][-1] == ns(42)                           # the run's end
    assert "bus pins" in capsys.readouterr().err


def test_trace_cycles_prints_the_bus_of_each_instruction(program, capsys):
    assert main(["trace", str(program), "--org", "8000H", "--cycles"]) == 0
    lines = capsys.readouterr().out.splitlines()
    cycle_lines = [ln.split() for ln in lines if ln.startswith("    T")]
    assert len(cycle_lines) == 42                                 # one per T-state of the run
    assert [c[0] for c in cycle_lines] == [f"T{k}" for k in range(42)]
    assert cycle_lines[16] == ["T16", "4298", "42", "-w-i--"]
    out_line = next(ln for ln in lines if "OUT (98H),A" in ln)
    assert out_line.endswith("OUT 4298H<-42H@+9")
    # the instruction lines stay as without --cycles: 5 instructions, then the HALT note
    assert len([ln for ln in lines if not ln.startswith("    T")]) == 1 + 5 + 1


def test_trace_vcd_on_the_model1(program, tmp_path):
    out = tmp_path / "t.vcd"
    assert main(["trace", str(program), "--org", "4200H", "--machine", "model1",
                 "--vcd", str(out)]) == 0
    s = read_vcd(out)["signals"]
    assert s["z80.nIORQ"][1:3] == [(ns(16), 0), (ns(17), 1)]


def test_vcd_name_is_checked_before_the_run(program, tmp_path, capsys):
    assert main(["run", str(program), "--org", "8000H", "--vcd", str(tmp_path / "b.txt")]) == 2
    assert "--vcd" in capsys.readouterr().err


def test_step_vcd_bus_shows_the_latch_strobe_at_the_cards_tstate(tmp_path, capsys):
    """Table 17: every OUT (C),D's /IORQ /WR T-state is the T-state the card
    stamps its latch write with, and the latch vector changes right there."""
    from emu.minimover import armbasic
    from emu.z80.cycles import CycleEngine
    from emu.z80.vcd import BusRecorder

    out = tmp_path / "step.vcd"
    assert main(["step", "50", "3", "-2", "--vcd", str(out), "--bus"]) == 0
    vcd = read_vcd(out)
    s = vcd["signals"]
    # the same run, for the card's own stamps
    runner = armbasic.StepRunner(1)
    recorder = BusRecorder()
    runner.machine.cycle_engine = CycleEngine(runner.machine.cpu, sink=recorder)
    runner.step(50, 3, -2)
    stamps = [(t, motor, pattern) for t, motor, pattern, _ in runner.card.latch_events]
    assert len(stamps) == 5
    io_low = [t for t, v in s["z80.nIORQ"] if v == 0]
    assert [ns(t) for t, _m, _p in stamps] == io_low       # every /IORQ of the run is a latch write
    for t, motor, pattern in stamps:
        assert _level_at(s["z80.nWR"], ns(t)) == 0
        assert _level_at(s["z80.nWR"], ns(t + 1)) == 1
        assert _level_at(s["z80.A"], ns(t)) & 0xFF == 0x98 + motor
        assert _level_at(s["z80.D"], ns(t)) == pattern
        assert _level_at(s[f"{MOTOR_NAMES[motor]}_latch"], ns(t)) == pattern & 0x0F
        assert _level_at(s[f"{MOTOR_NAMES[motor]}_latch"], ns(t) - 1) != pattern & 0x0F
    # a marker per step event, at the latch strobe that caused it
    markers = sorted(t for m in MOTOR_NAMES for t, _v in s[f"{m}_step"])
    assert markers == [ns(t) for t, _m, _p in stamps]


def test_step_bus_needs_vcd(capsys):
    assert main(["step", "50", "1", "--bus"]) == 2
    assert "--bus" in capsys.readouterr().err


def test_run_vcd_is_refused_beside_break(program, tmp_path, capsys):
    out = tmp_path / "b.vcd"
    assert main(["run", str(program), "--org", "8000H", "--vcd", str(out), "--break", "8004H"]) == 2
    assert "--vcd" in capsys.readouterr().err and not out.exists()
