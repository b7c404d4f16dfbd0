"""mm5 step ... --trace FILE: the real @STEP, instruction by instruction, with
the Table 17 source line beside each."""

from __future__ import annotations

import re

from emu.cli import main
from emu.minimover.armbasic import StepRunner


def test_trace_has_every_instruction_with_its_source_line(tmp_path, capsys):
    path = tmp_path / "step.trace"
    assert main(["step", "50", "21", "3"]) == 0
    plain = capsys.readouterr().out
    assert main(["step", "50", "21", "3", "--trace", str(path)]) == 0
    captured = capsys.readouterr()
    assert captured.out == plain                 # the report is the same run
    text = path.read_text()
    rows = [line for line in text.splitlines() if re.match(r"\s+\d+\s+[0-9A-F]{4}\s", line)]
    assert f"{len(rows)} instructions traced" in captured.err
    # every OUT strobe is a card latch write of the same @STEP run at full speed
    reference = StepRunner().step(50, 21, 3)
    strobes = [int(m.group(1)) + int(m.group(2)) for m in
               (re.match(r"\s+(\d+)\s.*OUT 9[0-9A-F]H<-[0-9A-F]{2}H@\+(\d+)", line) for line in rows
                if "OUT 9" in line)]
    assert strobes == [reference.start_tstate + t for t, _, _ in reference.latch_writes]
    outs = [line for line in rows if " OUT (C),D " in line]
    assert outs and all(line.endswith("|  140 OUT (C),D ; SEND IT OUT") for line in outs)
    assert rows[0].endswith("CALL STEP (ARMBASIC's call: the runner's stub)")
    assert "|   49 STEP LD B,6" in rows[1]
    # T-states chain: each instruction starts where the previous one ended
    fields = [re.match(r"\s*(\d+)\s+[0-9A-F]{4}\s+[0-9A-F]+\s+.+?\s+(\d+)\s+[0-9A-F]{4} ", line)
              for line in rows]
    starts = [int(m.group(1)) for m in fields]
    lengths = [int(m.group(2)) for m in fields]
    assert all(a + n == b for a, n, b in zip(starts, lengths, starts[1:]))
    assert f"returned at T={reference.end_tstate}" in text


def test_trace_of_two_calls_and_a_bad_path(tmp_path, capsys):
    path = tmp_path / "two.trace"
    assert main(["step", "50", "2", "--then", "50,-2", "--trace", str(path)]) == 0
    text = path.read_text()
    assert text.count("-- @STEP ") == 2 and "-- @STEP 50,-2" in text
    capsys.readouterr()
    assert main(["step", "50", "2", "--trace", str(tmp_path / "no" / "t.txt")]) == 2
    assert "--trace" in capsys.readouterr().err
