"""What breakpoints cost: the plain run loop against the debugger's checked loop.

The same programs as bench_cpu.py (the 65,536-pass delay loop, one six-joint
CALL STEP of the Table 17 driver), run

* ``plain``: ``Z80.run`` -- the loop every command uses without --break;
* ``checked``: ``Z80.run_checked`` with an empty breakpoint set;
* ``exec-break``: the checked loop with an execution breakpoint that is never
  reached (the set lookup per instruction);
* ``debugger-write-watch``: ``Debugger.run`` with a write breakpoint on an
  address nobody writes (every memory write goes through the bus hook);
* ``debugger-out-port``: ``Debugger.run`` with an OUT breakpoint on a port
  the program never writes (every port write goes through the hook).

Each asserts that the run did the same work as the plain one (T-states,
reason), and records T-states per second (benchmarks/conftest.py).
"""

from __future__ import annotations

import pytest
from bench_cpu import (DELAY_LOOP, DELAY_LOOP_ORG, DELAY_LOOP_TSTATES, DRIVER_CONT, DRIVER_DEL,
                       DRIVER_ORG, DRIVER_PORT, DRIVER_RETURN)

MODES = ("plain", "checked", "exec-break", "debugger-write-watch", "debugger-out-port")
NEVER = 0x0100          # no program here reaches or writes this address
NEVER_PORT = 0xFE       # nor writes this port


def _delay_loop_machine():
    from emu.machine import BareMachine

    return BareMachine([(DELAY_LOOP_ORG, DELAY_LOOP)], entry=DELAY_LOOP_ORG, sp=0xFFFF)


def _driver_machine():
    import asm
    from emu.machine import BareMachine
    from tools.assemble import assemble_file

    program = assemble_file(asm.source_path(), {"PORT": DRIVER_PORT}, org=DRIVER_ORG)
    symbols = program.symbols
    machine = BareMachine([(DRIVER_ORG, program.flat_image())])
    memory = machine.bus.memory
    memory[symbols["CONT"]:symbols["CONT"] + 2] = DRIVER_CONT.to_bytes(2, "little")
    for joint, steps in enumerate(DRIVER_DEL):
        at = symbols["ARRAY"] + symbols["DEL"] + 2 * joint
        memory[at:at + 2] = steps.to_bytes(2, "little", signed=True)
    memory[DRIVER_RETURN] = 0x76
    memory[0xFF00:0xFF02] = DRIVER_RETURN.to_bytes(2, "little")
    machine.set_entry(symbols["STEP"], sp=0xFF00)
    return machine


def _run(machine, mode):
    from emu.debugger import Debugger

    cpu = machine.cpu
    if mode == "plain":
        return cpu.run(10**10)
    if mode == "checked":
        return cpu.run_checked(10**10)[0]
    if mode == "exec-break":
        return cpu.run_checked(10**10, {NEVER})[0]
    dbg = Debugger(machine)
    if mode == "debugger-write-watch":
        dbg.add_breakpoint("write", NEVER)
    else:
        dbg.add_breakpoint("out", NEVER_PORT)
    return dbg.run(max_tstates=10**10).reason


@pytest.mark.parametrize("mode", MODES)
def test_delay_loop(benchmark, record_speed, mode):
    ran = []

    def setup():
        return (_delay_loop_machine(),), {}

    def one(machine):
        ran.append((_run(machine, mode), machine.cpu.tstates))

    benchmark.pedantic(one, setup=setup, rounds=5, iterations=1, warmup_rounds=1)
    assert set(ran) == {("halt", DELAY_LOOP_TSTATES)}, set(ran)
    record_speed(benchmark, DELAY_LOOP_TSTATES)


@pytest.mark.parametrize("mode", MODES)
def test_table17_driver_step(benchmark, record_speed, mode):
    ran = []

    def setup():
        return (_driver_machine(),), {}

    def one(machine):
        ran.append((_run(machine, mode), machine.cpu.tstates, len(machine.bus.io_writes)))

    benchmark.pedantic(one, setup=setup, rounds=5, iterations=1, warmup_rounds=1)
    assert len(set(ran)) == 1 and ran[0][0] == "halt", ran
    assert ran[0][2] == sum(abs(n) for n in DRIVER_DEL)
    record_speed(benchmark, ran[0][1])
