"""Emulated Z-80 speed: T-states per wall second on (a) a delay loop, (b)
the first 2e8 T-states of ZEXDOC (issue 3, item 5) and (c) one Table 17 STEP
on a bare 64K bus, on each engine side by side with the peer: skoolkit's
pure-Python ``Simulator`` (an optional benchmark dependency,
``pip install -e '.[bench]'``; its rows skip with a reason without it).

The skoolkit rows run the same bytes through ``skoolkit.simulator.Simulator``
with a loop like its own ``run(stop=...)`` (one opcode call, one PC compare
per instruction) plus, where a budget or a BDOS call needs it, one T-state
compare: the cheapest loop that does the same work.  Each blocks row also
records the block cache: blocks compiled and the compile time in a fresh
process-wide cache (``block_*`` in extra_info).
"""

from __future__ import annotations

import io

import pytest

from emu.z80.bus import FlatBus
from emu.z80.cpu import ENGINES

PEERS = (*ENGINES, "skoolkit")
# The block engine with its counted-loop summary off (the pass
# "summarise_loops" of blocks.BlockOptions): the delay loop run pass by
# pass, beside the summarised figure.
UNSUMMARISED = "blocks-unsummarised"
LOOP_PEERS = (*ENGINES, UNSUMMARISED, "skoolkit")


def _engine(name: str):
    """The Z80 engine and block options for a benchmark row (the
    unsummarised row is 'blocks' with the counted-loop summary off)."""
    if name == UNSUMMARISED:
        from emu.z80 import blocks
        return "blocks", blocks.DEFAULT_OPTIONS.without("summarise_loops")
    return name, None


def _skoolkit():
    try:
        from skoolkit.simulator import Simulator
    except ImportError:
        pytest.skip("skoolkit is not installed (pip install skoolkit, or the 'bench' extra): "
                    "the peer's rows are skipped")
    return Simulator


def _record_blocks(benchmark, cpu) -> None:
    stats = cpu.block_stats()
    if stats is not None:
        benchmark.extra_info["block_compiled"] = stats["compiled"]
        benchmark.extra_info["block_live"] = stats["live_blocks"]
        benchmark.extra_info["block_compile_ms"] = round(stats["compile_seconds"] * 1000, 2)


def _cold_blocks_cache() -> None:
    from emu.z80 import blocks
    blocks.forget_code()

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


@pytest.mark.parametrize("engine", LOOP_PEERS)
def test_delay_loop(benchmark, record_speed, engine, monkeypatch):
    engine, options = _engine(engine)
    if engine == "skoolkit":
        Simulator = _skoolkit()

        def setup():
            memory = bytearray(0x10000)
            memory[DELAY_LOOP_ORG:DELAY_LOOP_ORG + len(DELAY_LOOP)] = DELAY_LOOP
            return (Simulator(memory, {"PC": DELAY_LOOP_ORG, "SP": 0xFFFF}),), {}

        halt = DELAY_LOOP_ORG + len(DELAY_LOOP) - 1

        def run(sim):
            sim.run(DELAY_LOOP_ORG, halt)     # skoolkit's own loop, to the HALT
            ran.append(("halt", sim.registers[25] + 4))   # + the HALT's 4 T
    else:
        from emu.z80.cpu import Z80

        def setup():
            bus = FlatBus()
            bus.memory[DELAY_LOOP_ORG:DELAY_LOOP_ORG + len(DELAY_LOOP)] = DELAY_LOOP
            cpu = Z80(bus, engine=engine, block_options=options)
            cpu.set_state({"pc": DELAY_LOOP_ORG, "sp": 0xFFFF, "tstates": 0})
            cpus.append(cpu)
            return (cpu,), {}

        def run(cpu):
            reason = cpu.run(DELAY_LOOP_TSTATES * 2)
            ran.append((reason, cpu.tstates))

    ran, cpus = [], []
    if engine == "blocks":
        _cold_blocks_cache()
    benchmark.pedantic(run, setup=setup, rounds=5, iterations=1, warmup_rounds=1)
    assert set(ran) == {("halt", DELAY_LOOP_TSTATES)}, set(ran)
    record_speed(benchmark, DELAY_LOOP_TSTATES)
    if cpus:
        _record_blocks(benchmark, cpus[0])


def _skoolkit_cpm(Simulator, program: bytes, limit: int):
    """ZEXDOC on skoolkit: the .COM at 0100h, BDOS at 0005h handled in the loop
    (C=2 / C=9 printed, then the RET there returns), run to ``limit`` T-states."""
    memory = bytearray(0x10000)
    memory[0x100:0x100 + len(program)] = program
    memory[5] = 0xC9                                   # RET
    memory[6:8] = (0xFE00).to_bytes(2, "little")       # top of the TPA (ld hl,(6))
    sim = Simulator(memory, {"PC": 0x100, "SP": 0xFE00})
    opcodes, registers = sim.opcodes, sim.registers
    out = []
    pc = 0x100
    while registers[25] < limit:
        opcodes[memory[pc]]()
        pc = registers[24]
        if pc == 5:
            if registers[3] == 2:
                out.append(chr(registers[5]))
            elif registers[3] == 9:
                at = registers[4] << 8 | registers[5]
                while memory[at] != 0x24:
                    out.append(chr(memory[at]))
                    at += 1
    return registers[25], "".join(out)


@pytest.mark.parametrize("engine", PEERS)
def test_zexdoc_first_2e8_tstates(benchmark, conformance, record_speed, engine):
    program = (conformance / "zex" / "zexdoc.com").read_bytes()
    ran, cpus = [], []
    if engine == "skoolkit":
        Simulator = _skoolkit()

        def run():
            tstates, text = _skoolkit_cpm(Simulator, program, ZEXDOC_PREFIX_TSTATES)
            assert text.startswith("Z80 instruction exerciser"), text
            ran.append(("budget", tstates))

        benchmark.pedantic(run, rounds=2, iterations=1, warmup_rounds=0)
    else:
        from functools import partial

        from emu.cpm import CpmHarness
        from emu.z80.cpu import Z80

        def setup():
            if engine == "blocks":
                _cold_blocks_cache()        # every round compiles its blocks, as a new program does
            harness = CpmHarness(program, io.StringIO(), partial(Z80, engine=engine))
            cpus.append(harness.cpu)
            return (harness,), {}

        def run(harness):
            result = harness.run(ZEXDOC_PREFIX_TSTATES, budget_is_error=False)
            ran.append((result.stop, result.tstates))

        benchmark.pedantic(run, setup=setup, rounds=2, iterations=1, warmup_rounds=0)
    assert len(set(ran)) == 1 and ran[0][0] == "budget", ran  # same work every round
    record_speed(benchmark, ran[0][1])
    if cpus:
        _record_blocks(benchmark, cpus[0])


def _paired(benchmark, conformance, tstates: int, rounds: int, warmup_rounds: int = 0) -> None:
    """ZEXDOC's first ``tstates`` T as a ratio to skoolkit: each round runs
    it on the default engine from a cleared code cache and then on
    skoolkit, back to back, so a shared machine's load falls on both alike.
    extra_info holds every round's CPU seconds of each and their ratio
    (skoolkit's over ours); the benchmark's own time is the pair's."""
    import time

    from emu.cpm import CpmHarness
    from emu.z80.cpu import Z80

    program = (conformance / "zex" / "zexdoc.com").read_bytes()
    Simulator = _skoolkit()
    ours, theirs, done = [], [], set()

    def pair():
        _cold_blocks_cache()
        harness = CpmHarness(program, io.StringIO(), Z80)
        began = time.process_time()
        result = harness.run(tstates, budget_is_error=False)
        ours.append(time.process_time() - began)
        began = time.process_time()
        skoolkit_tstates, text = _skoolkit_cpm(Simulator, program, tstates)
        theirs.append(time.process_time() - began)
        assert text.startswith("Z80 instruction exerciser"), text
        done.add((result.stop, result.tstates, skoolkit_tstates))

    benchmark.pedantic(pair, rounds=rounds, iterations=1, warmup_rounds=warmup_rounds)
    assert len(done) == 1, done                                   # the same work every round
    del ours[:warmup_rounds], theirs[:warmup_rounds]
    ratios = [b / a for a, b in zip(ours, theirs)]
    benchmark.extra_info["ours_s"] = [round(x, 4) for x in ours]
    benchmark.extra_info["skoolkit_s"] = [round(x, 4) for x in theirs]
    benchmark.extra_info["x_skoolkit_rounds"] = [round(x, 2) for x in ratios]
    benchmark.extra_info["x_skoolkit_median"] = round(sorted(ratios)[len(ratios) // 2], 2)
    print(f"\nZEXDOC's first {tstates:,} T, paired rounds: ours {benchmark.extra_info['ours_s']} s, "
          f"skoolkit {benchmark.extra_info['skoolkit_s']} s: {benchmark.extra_info['x_skoolkit_rounds']} x")


def test_zexdoc_first_2e8_tstates_paired(benchmark, conformance):
    _paired(benchmark, conformance, ZEXDOC_PREFIX_TSTATES, rounds=3)


# (c) the Table 17 driver (Section XI-C, asm/driver.asm): one call of STEP
# moving all six joints at once, as ARMBASIC's @STEP does (Section VII-B).
DRIVER_ORG = 0x7000
DRIVER_PORT = 0x98            # -D PORT=098H: arm 1's card (VI-B)
DRIVER_DEL = (1000, -800, 600, 400, -200, 100)   # steps per joint; sign = direction
DRIVER_CONT = 20              # delay count: the no-load "Time Delay" of Table 3
DRIVER_RETURN = 0x0000        # STEP's RET lands on a HALT here


class _SkoolkitPorts:
    """A skoolkit tracer that records OUTs as (port, value) and reads FFh."""

    def __init__(self):
        self.io_writes = []

    def read_port(self, registers, port, *timing):
        return 0xFF

    def write_port(self, registers, port, value, *timing):
        self.io_writes.append((port, value, registers[25]))


@pytest.mark.parametrize("engine", LOOP_PEERS)
def test_table17_driver_step(benchmark, record_speed, engine, monkeypatch):
    engine, options = _engine(engine)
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
        if engine == "skoolkit":
            sim = Simulator(memory, {"PC": symbols["STEP"], "SP": stack})
            ports = _SkoolkitPorts()
            sim.set_tracer(ports)
            return (sim, ports), {}
        cpu = Z80(bus, engine=engine, block_options=options)
        cpu.set_state({"pc": symbols["STEP"], "sp": stack, "tstates": 0})
        cpus.append(cpu)
        return (cpu, bus), {}

    ran, cpus = [], []

    def run(cpu, bus):
        reason = cpu.run(10**9)
        ran.append((reason, cpu.get_state()["pc"], cpu.tstates, len(bus.io_writes),
                    {port & 0xFF for port, _value, _t in bus.io_writes}))

    def run_skoolkit(sim, ports):
        sim.run(symbols["STEP"], DRIVER_RETURN)     # skoolkit's own loop, to the RET's target
        ran.append(("halt", DRIVER_RETURN + 1, sim.registers[25] + 4, len(ports.io_writes),
                    {port & 0xFF for port, _value, _t in ports.io_writes}))

    if engine == "skoolkit":
        Simulator = _skoolkit()
    elif engine == "blocks":
        _cold_blocks_cache()
    benchmark.pedantic(run_skoolkit if engine == "skoolkit" else run, setup=setup,
                       rounds=5, iterations=1, warmup_rounds=1)
    # every round did the same, complete move: one OUT per step, to PORT..PORT+5
    assert len({r[:4] for r in ran}) == 1, ran
    reason, pc, tstates, writes, ports = ran[0]
    assert (reason, pc - 1) == ("halt", DRIVER_RETURN)
    assert writes == sum(abs(steps) for steps in DRIVER_DEL)
    assert ports == set(range(DRIVER_PORT, DRIVER_PORT + 6))
    record_speed(benchmark, tstates)
    if cpus:
        _record_blocks(benchmark, cpus[0])
