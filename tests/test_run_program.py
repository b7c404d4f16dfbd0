"""emu/debugger.py run_program (mm5 run's run) and the end-of-run helpers in emu/tracing.py."""

from __future__ import annotations

import pytest

from emu.common.errors import UserError
from emu.debugger import SourceMap, run_program
from emu.machine import BareMachine
from emu.tracing import budget_message, bus_recorder, instruction_budget_message

# 4200H: LD A,5 (7 T) / INC A (4 T) / INC A (4 T) / HALT (4 T): HALT ends at T=19
PROGRAM = bytes([0x3E, 0x05, 0x3C, 0x3C, 0x76])


def _machine():
    machine = BareMachine()
    machine.load(0x4200, PROGRAM)
    machine.set_entry(0x4200)
    return machine


def test_halt_inside_the_budget():
    outcome = run_program(_machine(), 19)
    assert (outcome.stop, outcome.spent, outcome.late_halt) == ("halt", 19, False)
    assert outcome.state["a"] == 7


def test_a_halt_that_ends_past_the_budget_is_a_spent_budget():
    outcome = run_program(_machine(), 16)         # the HALT begins at 15, ends at 19
    assert (outcome.stop, outcome.spent, outcome.late_halt) == ("budget", 19, True)
    assert budget_message(16, outcome.state, outcome.spent, True, None) == (
        "T-state budget of 16 spent: the HALT at 4204H ended after 19 T-states; "
        "raise --max-tstates")


def test_a_budget_spent_before_the_halt():
    outcome = run_program(_machine(), 10)
    assert (outcome.stop, outcome.late_halt) == ("budget", False)
    assert outcome.spent == 11                    # whole instructions: LD, INC
    assert budget_message(10, outcome.state, outcome.spent, False, "4204H (END)") == (
        "T-state budget of 10 spent without reaching --until 4204H (END) "
        "(PC=4203H after 11 T-states); raise --max-tstates")


def test_breaks_and_until():
    seen = []
    source = SourceMap({"TWO": 0x4203, "END": 0x4204})
    outcome = run_program(_machine(), 100, source, [0x4202, 0x4203], 0x4204, seen.append)
    assert outcome.stop == "until" and outcome.state["pc"] == 0x4204
    assert [stop.pc for stop in seen] == [0x4202, 0x4203] == [s.pc for s in outcome.breaks]
    # the same run without breaks ends at HALT in the same state but PC
    plain = run_program(_machine(), 100)
    assert plain.stop == "halt" and plain.state["a"] == outcome.state["a"] == 7


def test_breaks_with_a_budget_spent_on_the_way():
    outcome = run_program(_machine(), 6, breaks=[0x4203])     # spent by LD A,5 (7 T)
    assert outcome.stop == "budget" and outcome.breaks == [] and outcome.spent == 7
    # the instruction that spends the budget still ends; a break where it ends is seen
    outcome = run_program(_machine(), 8, breaks=[0x4203])
    assert outcome.stop == "budget" and [s.tstates for s in outcome.breaks] == [11]


def test_progress_calls_do_not_change_the_run(monkeypatch):
    import emu.debugger as debugger

    monkeypatch.setattr(debugger, "PROGRESS_CHUNK_TSTATES", 5)
    done = []
    outcome = run_program(_machine(), 19, progress=done.append)
    assert outcome.stop == "halt" and outcome.spent == 19
    assert done and done[-1] == 19 and done == sorted(done)


def test_instruction_budget_message():
    state = {"pc": 0x4203}
    assert instruction_budget_message(3, state, 15, False) == (
        "instruction budget of 3 spent at PC=4203H (15 T-states) without reaching HALT; "
        "raise --max-instructions")
    assert "without reaching --until;" in instruction_budget_message(3, state, 15, True)


def test_bus_recorder_checks_the_name():
    assert bus_recorder(None) is None and bus_recorder("") is None
    assert bus_recorder("out.VCD") is not None and bus_recorder("-") is not None
    with pytest.raises(UserError, match=r"^--vcd out.txt: the file name must end in .vcd$"):
        bus_recorder("out.txt")
