"""``mm5 timing``'s parameters and report: the checks of a sweep before it runs
and the text the results are shown as (the experiment itself:
:mod:`emu.minimover.timing_experiment`; the numbers explained: docs/timing.md).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

from emu.common.errors import UserError
from emu.common.numbers import parse_int_list
from emu.minimover import driver_model as dm
from emu.minimover.timing_experiment import DEFAULT_CONTS, DEFAULT_DELAYS, TABLE_3_STEPS, all_agree
from emu.trs80.clock import tstates_to_ms

STEPS_RANGE = (2, 1000)


@dataclass(frozen=True)
class TimingParameters:
    delays: list
    conts: list
    steps: int
    arm: int
    plot: str | None = None


def check_parameters(delays: str | None, conts: str | None, steps, arm,
                     plot: str | None = None) -> TimingParameters:
    """The sweeps and settings from their option texts, or one UserError naming
    the option: --delays / --conts lists (each value in range), --steps a whole
    number 2..1000, --arm 1 or 2, --plot a .png in a folder that exists."""
    delay_list = parse_int_list(delays, DEFAULT_DELAYS, "--delays", 0, dm.max_delay(1))
    cont_list = parse_int_list(conts, DEFAULT_CONTS, "--conts", 0, 0xFFFF)
    steps_text = str(steps).strip()
    lo, hi = STEPS_RANGE
    if not re.fullmatch(r"[0-9]{1,4}", steps_text) or not lo <= int(steps_text) <= hi:
        raise UserError(f"--steps {steps}: give a whole number {lo}..{hi}")
    arm_text = str(arm).strip()
    if arm_text not in ("1", "2"):
        raise UserError(f"--arm {arm}: choose 1 (ports 98H-9FH) or 2 (B8H-BFH), VII-E")
    if plot is not None:
        if not plot.lower().endswith(".png"):
            raise UserError(f"--plot {plot}: the name must end in .png")
        folder = os.path.dirname(os.path.abspath(plot))
        if not os.path.isdir(folder):
            raise UserError(f"--plot {plot}: folder {folder} does not exist")
    return TimingParameters(delay_list, cont_list, int(steps_text), int(arm_text), plot)


def report_text(results) -> str:
    """The experiment's results as ``mm5 timing`` prints them."""
    model = results["model"]
    fixed, extra, turn = (model["pass_fixed_tstates"], model["step_extra_tstates"],
                          model["delay_iteration_tstates"])
    static = f"{fixed} + {extra} s + {turn} K"
    out = []
    add = out.append
    add("VII-A: \"Delay = 1.2 + 0.03 D (milliseconds)\" -- measured on the Table 17 bytes")
    add(f"(emulated TRS-80 Model I at {results['clock_hz']:.0f} Hz, driver at "
        f"{results['load_address']:04X}H, arm {results['arm']}; a period is the T-states "
        f"between two step events of one motor; static = {static}, docs/driver.md)")
    add("")
    add(f"1. step period against D ({model['cont_rule']}), s motors stepping "
        "every pass, ms:")
    head = f"  {'D':>5} {'CONT':>5} {'VII-A':>8}" + "".join(f"{'s=' + str(s):>9}" for s in range(1, 7)) \
        + f"{'s=1 - VII-A':>13}"
    add(head)
    for row in results["delay_sweep"]:
        cells = []
        for s in range(1, 7):
            m = row["by_motors"][s]
            cells.append(f"{m['ms']:9.4f}" if m["ms"] is not None else f"{'varies':>9}")
        one = row["by_motors"][1]["ms"]
        diff = f"{1000 * (one - row['manual_ms']):+10.1f} us" if one is not None else ""
        add(f"  {row['delay']:>5} {row['cont']:>5} {row['manual_ms']:8.4f}" + "".join(cells) + diff)
    if results["delay_fits"]:
        add("  least-squares line through the measured periods (period = a + b D ms):")
    else:
        add("  (no least-squares line: it needs two or more different D values)")
    for s, fit in sorted(results["delay_fits"].items()):
        add(f"    s={s}: a = {fit['intercept_ms']:.5f} ms, b = {fit['slope_ms_per_d']:.6f} ms/D"
            f"   (VII-A: 1.2, 0.03; largest |measured - VII-A| {fit['max_manual_difference_us']:.1f} us)")
    add("")
    add("2. step period against CONT, one motor stepping:")
    add(f"  {'CONT':>6} {'turns K':>8} {'T-states':>9} {'ms':>10} {'static':>9}")
    for r in results["cont_sweep"]:
        t = r["tstates"]
        add(f"  {r['cont']:>6} {dm.delay_loop_iterations(r['cont']):>8} "
            f"{t if t is not None else 'varies':>9} "
            f"{(tstates_to_ms(t) if t else float('nan')):10.4f} "
            f"{r['static_tstates']:>9}{'' if r['agrees'] else '  DIFFERS'}")
    fit = results["cont_fit"]
    if fit:
        add(f"  fit: period = {fit['intercept_tstates']:.2f} + {fit['slope_tstates_per_turn']:.4f} K "
            f"T-states (static: {fixed + extra} + {turn} K)")
    else:
        add("  (no fit: it needs two or more different CONT values)")
    add("")
    mc = results["motor_count"]
    add(f"3. period against motors stepping in the same pass (CONT {mc['cont']} = D {mc['delay']}):")
    add("  " + "   ".join(f"s={r['motors_stepping']}: {r['tstates']} T" for r in mc["rows"]))
    if mc["fit"]:
        add(f"  fit: {mc['fit']['intercept_tstates']:.2f} + {mc['fit']['slope_tstates_per_motor']:.2f} s "
            f"T-states: each further motor stepping adds {extra} T = {tstates_to_ms(extra):.4f} ms "
            f"(the stepping branch is {model['stepping_path_tstates']} T, the \"equal time\" idle "
            f"branch {model['idle_path_tstates']} T)")
    add("")
    f29 = results["figure_29"]
    add(f"4. Figure 29, {f29['command']} (CONT {f29['cont']}): base intervals "
        + ", ".join(f"{t} T x{n}" for t, n in f29["base_intervals"])
        + f"; shoulder on passes {', '.join(map(str, f29['shoulder_passes']))} of "
        f"{sum(n for _, n in f29['base_intervals']) + 1}; "
        f"STEP..RET {f29['tstates']} T")
    fw = results["first_latch_write"]
    add(f"   first latch write of {fw['command']} (CONT {fw['cont']}): T {fw['t']} after STEP "
        f"(static {fw['static']})")
    add("")
    add("5. Table 3 (V-C): ARMBASIC's delays against the maximum no-slip rates; the shoulder "
        f"moved {TABLE_3_STEPS} steps with s-1 other motors stepping beside it:")
    for entry in results["table_3"]:
        add(f"  D = {entry['delay']} (CONT {entry['cont']}), load {entry['load']}: Table 3 allows "
            f"{entry['table_3_rate']} half-steps/s, i.e. >= {entry['min_interval_tstates']:.1f} T "
            "between steps")
        for s, m in sorted(entry["by_motors"].items()):
            rate = m["steps_per_second"]
            verdict = ("slips: " + f"{m['shoulder_slipped']} of {TABLE_3_STEPS} shoulder steps lost"
                       if m["shoulder_slipped"] else "no slip")
            margin = m["period_tstates"] - entry["min_interval_tstates"]
            close = (f"  (by {abs(margin):.1f} T, less than one {turn}-T delay turn: the verdict "
                     "rests on our D -> CONT rule, the manual does not print ARMBASIC's)"
                     if abs(margin) < turn else "")
            add(f"    s={s}: {m['period_tstates']} T = {rate:7.1f} steps/s  -> {verdict}{close}")
        low = entry["lowest_no_slip_delay"]
        checks = "; ".join(f"D = {d}: {c['period_tstates']} T, "
                           f"{c['shoulder_slipped']} slipped"
                           for d, c in sorted(entry["lowest_no_slip_check"].items()))
        add(f"    smallest D for a lone motor at this load: {low}  (measured {checks})")
    good, total = all_agree(results)
    add("")
    add(f"measured = static count (docs/driver.md) in {good} of {total} measurements"
        + ("" if good == total else "  <-- DISAGREEMENT"))
    return "\n".join(out) + "\n"


def jsonable(value):
    """The results with every key a string (JSON objects key by strings)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    return value
