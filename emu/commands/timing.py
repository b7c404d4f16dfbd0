"""``mm5 timing``: the claim of VII-A -- "Delay = 1.2 + 0.03 D (milliseconds)"
-- measured on the original Table 17 bytes.

A thin face over :mod:`emu.minimover.timing_experiment` (what is measured and how is
described there; docs/timing.md explains the numbers from the instruction
timings): parse the sweeps, run the experiment with a progress line on a
terminal, render the report, the JSON or the plot.
"""

from __future__ import annotations

# start-up: this module imports the library inside its functions, so that
# `mm5 --help` and an argument error import no emulator (docs/architecture.md).

import argparse
import json
import os
import re
import sys

from emu.common.files import output_path
from emu.minimover.timing_experiment import DEFAULT_CONTS, DEFAULT_DELAYS, DEFAULT_STEPS, TABLE_3_STEPS

NAME = "timing"
HELP = """Measure VII-A's step period 1.2 + 0.03 D ms on the emulated Table 17 driver (D and CONT sweeps, 1-6 motors, Table 3):
  mm5 timing --plot timing.png       mm5 timing --json"""

def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--delays", metavar="D,D,...",
                        help="the D values to sweep (default "
                             + ",".join(map(str, DEFAULT_DELAYS)) + ")")
    parser.add_argument("--conts", metavar="K,K,...",
                        help="the CONT values to sweep (default "
                             + ",".join(map(str, DEFAULT_CONTS)) + "; 0 = 65536 turns)")
    parser.add_argument("--steps", default=str(DEFAULT_STEPS), metavar="N",
                        help=f"steps per motor in each measurement, 2..1000 (default {DEFAULT_STEPS})")
    parser.add_argument("--quiet", "-q", action="store_true",
                        help="no progress line on stderr (there is none unless stderr is a terminal)")
    parser.add_argument("--arm", default="1", metavar="1|2", help="@ARM 1 or 2 (default 1)")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--plot", metavar="FILE.png", type=output_path,
                        help="plot the measured period against D (1-6 motors) beside 1.2 + 0.03 D")


def _user_error(message):
    from emu.common.errors import UserError
    return UserError(message)


def parse_int_list(text: str | None, default, option: str, lo: int, hi: int) -> list[int]:
    """'0,50,100' (or blanks between) through the one number reader: 7EH, 0x7E too."""
    from emu.common.numbers import parse_signed_int

    if text is None:
        return list(default)
    values = []
    for field in [f for f in re.split(r"[,\s]+", text.strip()) if f]:
        try:
            value = parse_signed_int(field)
        except ValueError:
            shown = repr(field) if len(field) <= 40 else repr(field[:40]) + "..."
            raise _user_error(f"{option}: {shown} is not a whole number") from None
        if not lo <= value <= hi:
            raise _user_error(f"{option}: {value} is outside {lo}..{hi}")
        values.append(value)
    if not values:
        raise _user_error(f"{option}: no values given")
    return values


# --------------------------------------------------------------------------- reporting

def report_text(results) -> str:
    from emu.minimover import driver_model as dm
    from emu.minimover.timing_experiment import all_agree
    from emu.trs80.clock import tstates_to_ms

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


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value


def run(args) -> int:
    # start-up: the emulator is imported only once a run is asked for (mm5 --help)
    from emu.common.progress import Progress
    from emu.minimover.step_analysis import plot_measured_period_vs_delay, require_matplotlib
    from emu.minimover.timing_experiment import measure_all
    from emu.minimover import driver_model as dm
    from emu.common.errors import UserError

    delays = parse_int_list(args.delays, DEFAULT_DELAYS, "--delays", 0, dm.max_delay(1))
    conts = parse_int_list(args.conts, DEFAULT_CONTS, "--conts", 0, 0xFFFF)
    steps_text = str(args.steps).strip()
    if not re.fullmatch(r"[0-9]{1,4}", steps_text) or not 2 <= int(steps_text) <= 1000:
        raise UserError(f"--steps {args.steps}: give a whole number 2..1000")
    arm_text = str(args.arm).strip()
    if arm_text not in ("1", "2"):
        raise UserError(f"--arm {args.arm}: choose 1 (ports 98H-9FH) or 2 (B8H-BFH), VII-E")
    if args.plot is not None:
        if not args.plot.lower().endswith(".png"):
            raise UserError(f"--plot {args.plot}: the name must end in .png")
        folder = os.path.dirname(os.path.abspath(args.plot))
        if not os.path.isdir(folder):
            raise UserError(f"--plot {args.plot}: folder {folder} does not exist")
    if args.plot is not None:
        require_matplotlib("--plot")

    with Progress("mm5 timing", 0, unit=" measurements", quiet=args.quiet) as bar:
        def progress(done, total):
            bar.total = total
            bar.update(done)
        results = measure_all(delays, conts, int(steps_text), int(arm_text), progress=progress)
    if args.json:
        json.dump(_jsonable(results), sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(report_text(results))
    if args.plot:
        plot_measured_period_vs_delay(results, args.plot)
        if not args.json:
            print(f"plot -> {args.plot}")
    return 0
