"""The session behind mm5 monitor and mm5 lab, checked against StepRunner's
own @STEP (an independent path: it runs the stub to HALT at full speed) and
the assembler's listing."""

from __future__ import annotations

import json

import pytest

from emu.common.errors import UserError
from emu.minimover.armbasic import CALL_TSTATES, StepRunner
from emu.trs80.model1 import HALT_TSTATES
from emu.ui.session import Session


def out_line(session):
    [line] = [ln for ln in session.lines if ln.code and "OUT" in ln.source.split(";")[0]]
    return line


def test_step_session_stops_on_the_out_line_at_the_latch_time_of_a_real_step():
    reference = StepRunner().step(50, 21, 3)
    first_latch_t = reference.start_tstate + reference.latch_writes[0][0]
    session = Session.for_step(50, [21, 3])
    line = out_line(session)
    assert line.line_no == 140 and line.data == bytes.fromhex("ED51")   # OUT (C),D
    session.toggle_line(line.index)
    stop = session.run()
    assert stop.reason == "breakpoint" and stop.pc == line.address
    assert session.snapshot()["line"] == line.index
    # OUT (C),r strobes the port at T-state 10 of its 12 (SingleStepTests ed_51).
    assert stop.tstates + 10 == first_latch_t
    assert session.latches()[0]["pattern"] == 0
    session.step()
    assert session.latches()[0]["pattern"] == reference.latch_writes[0][2]
    view = session.instruction_view()
    assert view["text"] == "OUT (C),D" and view["io"][0]["tstate"] == first_latch_t
    # the cycle engine's view of the step: 12 T-states, the I/O write strobe
    # (pins -w-i) at the very T-state the card stamped, port 98H with B=06H on A8-A15
    cycles = view["cycles"]
    assert [c["t"] for c in cycles] == list(range(stop.tstates, stop.tstates + 12))
    [strobe] = [c for c in cycles if c["pins"].startswith("-w-i")]
    assert strobe["t"] == first_latch_t and strobe["address"] == 0x0698 and strobe["data"] == 5
    assert session.clock()["stopwatch"]["tstates"] == 12


def test_step_session_run_to_halt_matches_the_runner():
    reference = StepRunner()
    call = reference.step(50, 21, 3)
    session = Session.for_step(50, [21, 3])
    stop = session.run()
    assert stop.reason == "halt"
    assert stop.tstates == call.end_tstate + HALT_TSTATES
    assert session.arm.positions == reference.arm.positions == (21, 3, 0, 0, 0, 0)
    events = session.timeline()["events"]
    assert [e[0] for e in events] == [int(t) for t in reference.arm.step_events["tstate"]]
    assert session.timeline()["origin"] == CALL_TSTATES
    # the base's period: its latch intervals in the runner
    base_periods = [e[2] for e in events if e[1] == 0 and e[2] is not None]
    assert base_periods == call.intervals(0)


def test_step_over_a_call_and_step_out():
    session = Session.for_step(50, [21, 3])
    stub = session.entry
    stop = session.over()           # CALL STEP run to its return
    assert stop.reason == "step" and stop.pc == stub + 3
    session.reset()
    session.step()                  # into STEP
    assert session.label_at(session.cpu.get_state()["pc"]) == "STEP"
    stop = session.out()
    assert stop.reason == "return" and stop.pc == stub + 3
    assert session.arm.positions[:2] == (21, 3)


def test_reset_reloads_and_keeps_breakpoints():
    session = Session.for_step(50, [21, 3])
    session.add_breakpoint("exec", "ST7")
    session.add_breakpoint("out", 0x99)
    session.run()
    session.reset()
    assert session.cpu.tstates == 0 and session.arm.positions == (0,) * 6
    assert session.breakpoints == {session.resolve("ST7")}
    assert [bp.kind for bp in session.breakpoint_list()] == ["exec", "out"]
    session.remove_breakpoint_at(session.resolve("ST7"))
    [out] = session.breakpoint_list()
    stop = session.run()            # the shoulder's first latch write (port 99H)
    assert stop.reason == "port" and stop.accesses[0].address & 0xFF == 0x99
    reference = StepRunner().step(50, 21, 3)
    first = [t for t, motor, _ in reference.latch_writes if motor == 1][0]
    assert stop.accesses[0].tstate == reference.start_tstate + first
    session.reset()
    assert [bp.kind for bp in session.breakpoint_list()] == ["out"]


def test_resolve_labels_numbers_lines_and_errors():
    session = Session.for_step(50, [21, 3])
    assert session.resolve("STEP") == session.symbols["STEP"]
    assert session.resolve("ST6+3") == session.symbols["ST6"] + 3
    assert session.resolve("7F00H") == 0x7F00
    assert session.resolve("line 140") == out_line(session).address
    with pytest.raises(UserError, match="NOPE"):
        session.resolve("NOPE")
    with pytest.raises(UserError, match="line 3"):
        session.resolve("line 3")


def test_source_session_assembles_with_listing_and_screen():
    text = ("        ORG 4200H\nSTART   LD HL,MSG\n        LD DE,3C00H\n        LD BC,2\n"
            "        LDIR\n        LD A,5\n        OUT (98H),A\n        HALT\nMSG     DEFM 'HI'\n"
            "        END START\n")
    session = Session.for_source(text=text)
    assert session.entry == 0x4200
    assert session.line_of(0x4200).line_no == 2
    assert session.run().reason == "halt"
    assert session.screen()[0].startswith("HI")
    assert session.latches()[0]["pattern"] == 5
    assert session.arm.positions[0] == 1          # pattern 1 -> 5: one half-step
    json.dumps(session.snapshot())                # the snapshot is JSON-ready


def test_basic_is_a_clear_hook():
    with pytest.raises(UserError, match="issue 12"):
        Session.for_basic("prog.bas")


def test_budget_and_interrupt_stops():
    session = Session.for_step(50, [21, 3])
    stop = session.run(budget=1000)
    assert stop.reason == "budget" and 1000 <= stop.elapsed < 1100
    session.interrupt()        # the core keeps a stop asked between runs for the next one
    stop = session.run(budget=100)
    assert stop.reason == "stopped" and stop.instructions == 0
    assert session.run(budget=100).reason == "budget"


def test_world_boxes_are_drawn_from_the_arms_world_and_reset_puts_them_back():
    session = Session.for_step(50, [0, 0, 0, 0, 0, -200], boxes=["A=5,0,0.8,0.8,0.4"])
    [box] = session.world_boxes()
    assert box["name"] == "A" and box["r"] == [4.6, 5.4] and box["top"] == 0.4
    assert sorted(map(tuple, box["corners"])) == [(4.6, -0.4), (4.6, 0.4), (5.4, -0.4), (5.4, 0.4)]
    assert session.arm.world is not None
    session.reset()
    assert session.world_boxes() == [box]
    with pytest.raises(UserError, match="--box"):
        Session.for_step(50, [1], boxes=["A=1,2"])


def test_binary_and_cmd_sessions(tmp_path):
    from tools.assemble import assemble_source, output_bytes
    program = assemble_source(" LD A,5\n OUT (98H),A\n HALT\n END 4200H\n", org=0x4200)
    raw = tmp_path / "prog.bin"
    raw.write_bytes(program.flat_image())
    cmd = tmp_path / "prog.cmd"
    cmd.write_bytes(output_bytes(program, "cmd", "PROG"))
    for session in (Session.for_file(raw, org=0x4200), Session.for_file(cmd)):
        assert session.entry == 0x4200 and session.line_of(0x4202).source.strip() == "OUT (98H),A"
        assert session.run().reason == "halt" and session.latches()[0]["pattern"] == 5
    with pytest.raises(UserError, match="--org is required"):
        Session.for_file(raw)
