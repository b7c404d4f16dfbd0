"""Emulated Z-80 speed: T-states per wall second on (a) a delay loop and (b)
the first 2e8 T-states of ZEXDOC (issue 3, item 5)."""

from __future__ import annotations

import io

from emu.z80.bus import FlatBus

DELAY_LOOP_ORG = 0x8000
# LD BC,0 makes DEC BC wrap, so the loop runs 65536 times.
DELAY_LOOP = bytes([
    0x01, 0x00, 0x00,   # 8000 LD BC,0000h     10 T
    0x0B,               # 8003 DEC BC           6 T
    0x78,               # 8004 LD A,B           4 T
    0xB1,               # 8005 OR C             4 T
    0x20, 0xFB,         # 8006 JR NZ,8003h     12 T taken, 7 T not
    0x76,               # 8008 HALT             4 T
])
DELAY_LOOP_PASSES = 0x10000
# Zilog Z80 CPU User Manual counts: a check that the loop really ran.
DELAY_LOOP_TSTATES = 10 + DELAY_LOOP_PASSES * (6 + 4 + 4 + 12) - (12 - 7) + 4

ZEXDOC_PREFIX_TSTATES = 200_000_000


def test_delay_loop(benchmark, record_speed):
    from emu.z80.cpu import Z80

    def setup():
        bus = FlatBus()
        bus.memory[DELAY_LOOP_ORG:DELAY_LOOP_ORG + len(DELAY_LOOP)] = DELAY_LOOP
        cpu = Z80(bus)
        cpu.set_state({"pc": DELAY_LOOP_ORG, "sp": 0xFFFF, "tstates": 0})
        return (cpu,), {}

    ran = []

    def run(cpu):
        reason = cpu.run(DELAY_LOOP_TSTATES * 2)
        ran.append((reason, cpu.tstates))

    benchmark.pedantic(run, setup=setup, rounds=5, iterations=1, warmup_rounds=1)
    assert set(ran) == {("halt", DELAY_LOOP_TSTATES)}, set(ran)
    record_speed(benchmark, DELAY_LOOP_TSTATES)


def test_zexdoc_first_2e8_tstates(benchmark, conformance, record_speed):
    from emu.cpm import CpmHarness

    program = (conformance / "zex" / "zexdoc.com").read_bytes()

    def setup():
        return (CpmHarness(program, io.StringIO()),), {}

    ran = []

    def run(harness):
        result = harness.run(ZEXDOC_PREFIX_TSTATES, budget_is_error=False)
        ran.append((result.stop, result.tstates))

    benchmark.pedantic(run, setup=setup, rounds=2, iterations=1, warmup_rounds=0)
    assert len(set(ran)) == 1 and ran[0][0] == "budget", ran  # same work every round
    record_speed(benchmark, ran[0][1])


# (c) the Table 17 driver (Section XI-C, asm/driver.asm): one call of STEP
# moving all six joints at once, as ARMBASIC's @STEP does (Section VII-B).
DRIVER_ORG = 0x7000
DRIVER_PORT = 0x98            # -D PORT=098H: arm 1's card (VI-B)
DRIVER_DEL = (1000, -800, 600, 400, -200, 100)   # steps per joint; sign = direction
DRIVER_CONT = 20              # delay count: the no-load "Time Delay" of Table 3
DRIVER_RETURN = 0x0000        # STEP's RET lands on a HALT here


def test_table17_driver_step(benchmark, record_speed):
    import asm
    from emu.z80.cpu import Z80
    from tools.assemble import assemble_file

    program = assemble_file(asm.source_path(), {"PORT": DRIVER_PORT}, org=DRIVER_ORG)
    image = program.flat_image()
    symbols = program.symbols
    stack = 0xFF00

    def setup():
        bus = FlatBus()
        memory = bus.memory
        memory[DRIVER_ORG:DRIVER_ORG + len(image)] = image
        memory[symbols["CONT"]:symbols["CONT"] + 2] = DRIVER_CONT.to_bytes(2, "little")
        for joint, steps in enumerate(DRIVER_DEL):
            at = symbols["ARRAY"] + symbols["DEL"] + 2 * joint
            memory[at:at + 2] = steps.to_bytes(2, "little", signed=True)
        memory[DRIVER_RETURN] = 0x76  # HALT
        memory[stack:stack + 2] = DRIVER_RETURN.to_bytes(2, "little")
        cpu = Z80(bus)
        cpu.set_state({"pc": symbols["STEP"], "sp": stack, "tstates": 0})
        return (cpu, bus), {}

    ran = []

    def run(cpu, bus):
        reason = cpu.run(10**9)
        ran.append((reason, cpu.get_state()["pc"], cpu.tstates, len(bus.io_writes),
                    {port & 0xFF for port, _value, _t in bus.io_writes}))

    benchmark.pedantic(run, setup=setup, rounds=5, iterations=1, warmup_rounds=1)
    # every round did the same, complete move: one OUT per step, to PORT..PORT+5
    assert len({r[:4] for r in ran}) == 1, ran
    reason, pc, tstates, writes, ports = ran[0]
    assert (reason, pc - 1) == ("halt", DRIVER_RETURN)
    assert writes == sum(abs(steps) for steps in DRIVER_DEL)
    assert ports == set(range(DRIVER_PORT, DRIVER_PORT + 6))
    record_speed(benchmark, tstates)
