"""``mm5 step ... --trace FILE``: a real @STEP traced instruction by
instruction, with the listing's source line beside each instruction.

:func:`traced` runs a block of :class:`emu.minimover.armbasic.StepRunner` calls with
the runner's machine stepped one instruction at a time (``Model1.step``, the
same core and the same T-states as the full-speed ``Model1.run`` the runner
uses otherwise), writing one line per instruction:

    T-state  PC  bytes  instruction  T  registers  flags  I/O  | line source

in ``mm5 trace``'s columns (its trace_records and trace_lines), followed by the number
and text of the Table 17 line the instruction was assembled from (the
assembler's listing, tools/assemble.py).  The runner's own stub (``CALL STEP
/ HALT``) is named as such.  The run and its report are the same as without
``--trace``: only the machine's ``run_until`` is replaced for the duration of the
block, by a loop with the same contract (the machine protocol's
``run_until``: run to a T-state, or to a HALT, which the runner's return
trap then undoes as it does after a full-speed run).
"""

from __future__ import annotations

from contextlib import contextmanager

from emu.tracing import trace_lines, trace_records
from tools.expressions import CODE

#: The width the trace columns are padded to before the source line.
SOURCE_COLUMN = 118


def source_lines(runner) -> dict[int, str]:
    """Address -> ``'  140 OUT (C),D ;SEND IT OUT'`` for every instruction of
    the runner's program, and the stub's two instructions."""

    program = runner.program
    out = {}
    for line in program.listing:
        if line.data and line.addr is not None and line.segment == CODE:
            out[(program.org + line.addr) & 0xFFFF] = (
                f"{line.line_no:5d} {' '.join(line.source.split())}")
    stub = runner.stub_address
    out[stub] = "      CALL STEP (ARMBASIC's call: the runner's stub)"
    out[stub + 3] = "      HALT (back in ARMBASIC)"
    return out


class _Tracer:
    def __init__(self, machine, lines: dict[int, str], write) -> None:
        self.machine = machine
        self.lines = lines
        self.write = write
        self.count = 0

    def run_until(self, until: int, stop_on_halt: bool = True) -> str:
        """The machine protocol's run_until (emu/machine.py), one instruction
        at a time through ``mm5 trace``'s own stepping (trace_records): 'halt'
        after a HALT, 'until' at T-state ``until``."""
        cpu = self.machine.cpu
        if cpu.tstates >= until:
            return "until"
        for record in trace_records(self.machine, 1 << 62, until - cpu.tstates):
            if "end" in record:
                halted = record["end"] == "halt" or record.get("late_halt")
                return "halt" if halted else "until"
            if "tstate" not in record:
                continue
            text = list(trace_lines([record]))[-1]      # mm5 trace's columns
            self.write(f"{text:<{SOURCE_COLUMN}} |{self.lines.get(record['pc'], '')}\n")
            self.count += 1
        return "until"


@contextmanager
def traced(runner, handle):
    """Within the block, every call of ``runner`` is traced into ``handle``."""

    machine = runner.machine
    tracer = _Tracer(machine, source_lines(runner), handle.write)
    header = next(trace_lines([]))
    handle.write(f"{header:<{SOURCE_COLUMN}} | line  source (asm/driver.asm, Table 17)\n")
    machine.run_until = tracer.run_until   # an instance attribute: the class is untouched
    try:
        yield tracer
    finally:
        del machine.run_until
        machine.record_io(False)
