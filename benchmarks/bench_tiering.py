"""Tiered execution (blocks.BlockOptions.hot_after): the threshold's curve.

(a) A fresh program: ZEXDOC's first 2,000,000 T-states, every round from
nothing (the process-wide code objects and decoded instructions cleared in
the round's setup, the disk cache off as in every benchmark), so each round
pays for what it compiles, as a new program does.
(b) A long run: ZEXDOC's first 2e8 T-states (the figure of bench_cpu.py),
also from a cleared code cache.

Rows: skoolkit's Simulator (the reference, in the same run), the closure
engine, and the block engine at each threshold: ``hot_after=1`` compiles
every start on its first entry (the engine before tiering), the default
(DEFAULT_OPTIONS.hot_after) is tiering as shipped.  Run one part alone, in
CPU time (the machine is shared):

    pytest benchmarks/bench_tiering.py -k fresh --benchmark-timer time.process_time
"""

from __future__ import annotations

import dataclasses
import io
from functools import partial

import pytest
from bench_cpu import _cold_blocks_cache, _paired, _record_blocks, _skoolkit, _skoolkit_cpm

from emu.z80 import blocks

FRESH_TSTATES = 2_000_000
LONG_TSTATES = 200_000_000
CURVE = (1, 8, 64, 128, 512, 1024, 2048, 4096, 8192, 16384)
LONG_CURVE = (1, 128, 1024, 8192, 16384)


def _rows(curve):
    return ["skoolkit", "closures", *(f"hot_after={n}" for n in curve)]


def _zexdoc(conformance, benchmark, record_speed, row, tstates, rounds):
    program = (conformance / "zex" / "zexdoc.com").read_bytes()
    ran, cpus = [], []
    if row == "skoolkit":
        Simulator = _skoolkit()

        def run_skoolkit():
            done, text = _skoolkit_cpm(Simulator, program, tstates)
            assert text.startswith("Z80 instruction exerciser"), text
            ran.append(("budget", done))

        benchmark.pedantic(run_skoolkit, rounds=rounds, iterations=1, warmup_rounds=0)
    else:
        from emu.cpm import CpmHarness
        from emu.z80.cpu import Z80

        if row == "closures":
            make = partial(Z80, engine="closures")
        else:
            options = dataclasses.replace(blocks.DEFAULT_OPTIONS, hot_after=int(row.split("=")[1]))
            make = partial(Z80, engine="blocks", block_options=options)

        def setup():
            _cold_blocks_cache()
            harness = CpmHarness(program, io.StringIO(), make)
            cpus.append(harness.cpu)
            return (harness,), {}

        def run(harness):
            result = harness.run(tstates, budget_is_error=False)
            ran.append((result.stop, result.tstates))

        benchmark.pedantic(run, setup=setup, rounds=rounds, iterations=1, warmup_rounds=0)
    assert len(set(ran)) == 1 and ran[0][0] == "budget", ran      # the same work every round
    benchmark.extra_info["default_hot_after"] = blocks.DEFAULT_OPTIONS.hot_after
    record_speed(benchmark, ran[0][1])
    if cpus:
        _record_blocks(benchmark, cpus[-1])


@pytest.mark.parametrize("row", _rows(CURVE))
def test_fresh_zexdoc_first_2e6_tstates(benchmark, conformance, record_speed, row):
    _zexdoc(conformance, benchmark, record_speed, row, FRESH_TSTATES, rounds=5)


def test_fresh_zexdoc_first_2e6_tstates_paired(benchmark, conformance):
    # the default engine and skoolkit round by round (bench_cpu._paired);
    # the warm-up pair is left out (skoolkit's first round builds its tables)
    _paired(benchmark, conformance, FRESH_TSTATES, rounds=8, warmup_rounds=1)


@pytest.mark.parametrize("row", _rows(LONG_CURVE))
def test_zexdoc_first_2e8_tstates_by_threshold(benchmark, conformance, record_speed, row):
    _zexdoc(conformance, benchmark, record_speed, row, LONG_TSTATES, rounds=2)
