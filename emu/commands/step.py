"""``mm5 step D J1 [J2 ... J6]``: ARMBASIC's ``@STEP D,J1,...,J6`` (VII-A) on
the emulated TRS-80, running the Table 17 driver's own bytes.

The runner is :class:`emu.minimover.armbasic.StepRunner`: the driver assembled for the
arm's port, loaded at the top 256-byte block of a 16K Model I (7F00H: our
choice; VII-G says only that ARMBASIC sat in the top ~1000 bytes, relocated in
256-byte blocks),
CONT and DEL written through the assembler's symbols, STEP CALLed from a
``CALL STEP / HALT`` stub.  D becomes CONT by ``emu.minimover.driver_model.cont_for_delay``
(the CONT whose one-motor pass is nearest 1.2 + 0.03 D ms: CONT =
round(23.496 + 2.04702 D), docs/driver.md section 7); ``--cont N`` passes CONT
directly (D is then only shown beside the manual's 1.2 + 0.03 D).

Several @STEPs in one run: ``--then "D,J1,...,J6"`` (repeatable) runs further
calls on the same machine, card and arm, so PHASE and the arm's position
carry over, exactly as successive @STEP statements of a BASIC program did.
``--cont N`` applies to every call.  Between calls nothing runs: the next
STEP starts right after the previous RET (BASIC's own time is not modelled).

Times: ``t`` in the JSON and the report counts T-states from the first
T-state of that call's STEP; ``--events`` files keep the arm's absolute
machine T-state (``tstate``) and seconds, and the report names the T-state at
which the first STEP began (17: the stub's CALL takes 17 T from power-on).
"""

from __future__ import annotations

# start-up: this module imports the library inside its functions, so that
# `mm5 --help` and an argument error import no emulator (docs/architecture.md).

import argparse
import json
import os
import sys

from emu.common.files import output_path
from emu.common.numbers import tstates_arg

NAME = "step"
HELP = """ARMBASIC's @STEP D,J1,...,J6 (VII-A) on the emulated Model I running the Table 17 driver:
  mm5 step 50 21 3 --plot fig29.png      (Figure 29: base 21 steps, shoulder 3, D = 50)
  mm5 step 50 21 3 --then 50,-21,-3 --json    (two @STEPs; PHASE and the arm carry over)"""

EVENT_SUFFIXES = (".csv", ".npz")
#: The default budget of a whole ``mm5 step`` run, all its @STEPs together: the
#: same as ``mm5 run``'s, about 9.4 minutes of emulated time.
DEFAULT_MAX_TSTATES = 10**9
#: Above this many T-states (about a minute of emulated time) the command
#: says on stderr how long the run will be before it starts.
LONG_RUN_TSTATES = 10**8


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from peripherals.minimover import NO_SLIP_RATES

    from emu.minimover.driver_model import max_delay

    parser.add_argument("delay", metavar="D",
                        help="ARMBASIC's delay D: step period 1.2 + 0.03 D ms (VII-A), "
                             f"0..{max_delay(1)}")
    parser.add_argument("joints", metavar="J", nargs="*", default=[],
                        help="J1..J6: steps for base, shoulder, elbow, wrist right, wrist left, "
                             "hand (signed, -32768..32767; missing ones are 0); signs as Table 13 "
                             "uses them: +J1 raises theta1, +J2 lowers theta2, +J3 raises "
                             "theta3, +J6 opens the hand (docs/machine.md)")
    parser.add_argument("--then", action="append", default=[], metavar="'D,J1,...'",
                        help="a further @STEP on the same machine and arm (repeatable), "
                             "e.g. --then '50,-21,-3'; an empty field is 0, as in "
                             "@STEP 50,,1 (VII-A)")
    parser.add_argument("--cont", metavar="N",
                        help="pass the driver's CONT (0..65535; 126, 7EH, 0x7E) directly "
                             "instead of mapping D")
    parser.add_argument("--max-tstates", type=tstates_arg, default=DEFAULT_MAX_TSTATES,
                        metavar="N",
                        help="T-state budget of the whole run, all @STEPs together (default "
                             f"{DEFAULT_MAX_TSTATES:.0e}, about 9.4 min emulated; 1e10 style "
                             "accepted); a run the static model says is longer is refused "
                             "before it starts")
    parser.add_argument("--arm", default="1", metavar="1|2",
                        help="@ARM 1 (card J1 E1-E2, ports 98H-9FH) or 2 (E1-E3, B8H-BFH); "
                             "default 1")
    parser.add_argument("--load", metavar="ADDR",
                        help="load address of the driver: 7F00H (default, our choice: the top "
                             "256-byte block of 16K RAM, after VII-G's top-of-memory "
                             "relocation), 0x7F00, $7F00 or decimal")
    parser.add_argument("--load-condition", default="none", metavar="none|half|rated",
                        help="the load in the hand (Table 3: "
                             + " / ".join(f"{load} {rate}" for load, rate in NO_SLIP_RATES.items())
                             + " half-steps/s without slipping); default none")
    parser.add_argument("--as-listed", action="store_true",
                        help="run the bytes as printed (PORT = 0C8H) against a card jumpered "
                             "as VI-B says: shows that no motor moves")
    from emu.commands.run import add_engine_argument
    add_engine_argument(parser)
    parser.add_argument("--json", action="store_true",
                        help="print everything as JSON, every step event included")
    parser.add_argument("--events", metavar="FILE", type=output_path,
                        help="write the step events (.csv, or .npz with the latch log)")
    parser.add_argument("--vcd", metavar="FILE", type=output_path,
                        help="write the six latches (winding lines, 4-bit latch values, a marker "
                             "per step event) as a VCD file (GTKWave, PulseView)")
    parser.add_argument("--bus", action="store_true",
                        help="with --vcd: run on the cycle-level engine and add the Z-80 bus "
                             "pins (A0-A15, D0-D7, strobes) to the VCD, beside the latches")
    parser.add_argument("--trace", metavar="FILE", type=output_path,
                        help="write every instruction of the @STEP(s), mm5 trace's columns "
                             "with the Table 17 source line beside each")
    parser.add_argument("--plot", metavar="FILE.png", type=output_path,
                        help="write a step timing diagram in the style of Figure 29")


# --------------------------------------------------------------------------- parsing

def _integer(text: str, what: str) -> int:
    """A signed whole number through the one number reader (emu/common/numbers.py):
    50, -21, 7EH, 0x7E, $7E; ASCII digits only, at most MAX_DIGITS of them."""
    from emu.common.errors import UserError
    from emu.common.numbers import parse_signed_int

    try:
        return parse_signed_int(str(text))
    except ValueError as exc:
        shown = repr(text) if len(str(text)) <= 40 else repr(str(text)[:40]) + "..."
        raise UserError(f"{what}: {shown} is not a whole number"
                        + (f" ({exc})" if "too long" in str(exc) else "")) from None


def parse_step_statement(text: str, what: str) -> tuple[int, list[int]]:
    """'50,21,3', '@STEP 50,21,3' or '50 21 3' -> (D, [J1, ...]).

    With commas, every field counts: an empty one is a joint of 0 (VII-A:
    ``@STEP 50,,1`` moves the shoulder, not the base), and a trailing comma
    leaves the next joint 0.  Without commas, blanks separate the fields."""
    from emu.common.errors import UserError

    body = text.strip()
    if body.upper().startswith("@STEP"):
        body = body[5:]
    body = body.strip()
    if "," in body:
        fields = [f.strip() for f in body.split(",")]
    else:
        fields = body.split()
    if not fields or not fields[0]:
        raise UserError(f"{what}: {text!r} has no D")
    if len(fields) > 7:
        raise UserError(f"{what}: {text!r}: @STEP takes D and at most six joints")
    delay = _integer(fields[0], f"{what} D")
    joints = [_integer(f, f"{what} J{i + 1}") if f else 0 for i, f in enumerate(fields[1:])]
    return delay, joints


def _check_output(path: str | None, option: str, suffixes: tuple[str, ...] | None) -> None:
    from emu.common.errors import UserError

    if path is None:
        return
    if suffixes is not None and os.path.splitext(path)[1].lower() not in suffixes:
        raise UserError(f"{option} {path}: the name must end in " + " or ".join(suffixes))
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise UserError(f"{option} {path}: folder {folder} does not exist")
    if os.path.isdir(path):
        raise UserError(f"{option} {path}: is a folder")


def _count(value: int) -> str:
    """5.59e10 style for a large count, as --max-tstates accepts it."""
    if value < 100_000:
        return str(value)
    return f"{value:.3g}".replace("e+0", "e").replace("e+", "e")


def _emulated_time(tstates: int) -> str:
    from emu.trs80.clock import tstates_to_seconds

    seconds = tstates_to_seconds(tstates)
    if seconds >= 3600:
        return f"{seconds / 3600:.1f} h"
    if seconds >= 60:
        return f"{seconds / 60:.1f} min"
    return f"{seconds:.1f} s"


# --------------------------------------------------------------------------- running

def run(args) -> int:
    from emu.minimover import armbasic
    from emu.minimover import step_analysis as sa
    from emu.common.errors import UserError
    from peripherals.minimover import NO_SLIP_RATES

    if len(args.joints) > 6:
        raise UserError(f"@STEP takes at most six joints J1..J6, got {len(args.joints)}")
    statements = [(_integer(args.delay, "D"),
                   [_integer(j, f"J{i + 1}") for i, j in enumerate(args.joints)])]
    for n, text in enumerate(args.then, start=1):
        statements.append(parse_step_statement(text, f"--then #{n}"))
    arm_text = str(args.arm).strip()
    if arm_text not in ("1", "2"):
        raise UserError(f"--arm {args.arm}: choose 1 (J1 E1-E2, ports 98H-9FH) or 2 "
                        "(J1 E1-E3, ports B8H-BFH), VII-E")
    cont = None if args.cont is None else armbasic.check_cont(_integer(args.cont, "--cont"),
                                                              "--cont")
    if args.load_condition not in NO_SLIP_RATES:
        raise UserError(f"--load-condition {args.load_condition}: choose "
                        + ", ".join(NO_SLIP_RATES) + " (Table 3)")
    _check_output(args.events, "--events", EVENT_SUFFIXES)
    _check_output(args.vcd, "--vcd", (".vcd",))
    _check_output(args.plot, "--plot", (".png",))
    if args.plot:
        sa.require_matplotlib("--plot")
    load = None if args.load is None else parse_address(args.load)
    # Every statement is checked before the first one runs: nothing half done.
    expected = 0
    for n, (delay, joints) in enumerate(statements):
        what = "" if n == 0 else f"--then #{n}: "
        try:
            values = armbasic.normalise_joints(joints)
            sent = armbasic.compensate_hand(values, _coupling())
            mapped = armbasic.delay_to_cont(delay)   # D is checked even when --cont is given
        except UserError as exc:
            raise UserError(f"{what}{exc}") from None
        expected += sa.expected_tstates(sent, mapped if cont is None else cont)
    if expected > args.max_tstates:
        raise UserError(f"the run needs about {_count(expected)} T-states "
                        f"({_emulated_time(expected)} of emulated time), more than "
                        f"--max-tstates {_count(args.max_tstates)}: raise --max-tstates to run it")
    if expected >= LONG_RUN_TSTATES:
        print(f"mm5 step: about {_emulated_time(expected)} of emulated time "
              f"({_count(expected)} T-states); this takes a while", file=sys.stderr, flush=True)

    if args.bus and not args.vcd:
        raise UserError("--bus: only with --vcd FILE (the bus pins go into that VCD)")
    runner = armbasic.StepRunner(int(arm_text), load_address=load,
                                 load_condition=args.load_condition,
                                 as_listed=args.as_listed, engine=args.engine)
    args.bus_recorder = None
    if args.bus:
        from emu.z80.cycles import CycleEngine
        from emu.z80.vcd import BusRecorder

        args.bus_recorder = BusRecorder()
        runner.machine.cycle_engine = CycleEngine(runner.machine.cpu, sink=args.bus_recorder)
    if args.trace:
        calls = _traced_calls(runner, statements, cont, args.trace)
    else:
        calls = [runner.step(delay, *joints, cont=cont) for delay, joints in statements]
    if args.json:
        json.dump(sa.step_report(runner, calls), sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(report_text(runner, calls))
    written = write_outputs(runner, calls, args)
    if not args.json:
        for line in written:
            print(line)
    return 0


def _traced_calls(runner, statements, cont, path) -> list:
    """--trace: the same calls, stepped and written to ``path`` whole (emu/minimover/steptrace.py)."""
    from emu.common.files import atomic_write
    from emu.minimover.steptrace import traced

    calls, counts = [], []

    def fill(handle):
        with traced(runner, handle) as tracer:
            for delay, joints in statements:
                handle.write(f"-- @STEP {','.join(str(v) for v in [delay] + list(joints))}\n")
                calls.append(runner.step(delay, *joints, cont=cont))
                handle.write(f"-- STEP began at T={calls[-1].start_tstate}, returned at "
                             f"T={calls[-1].end_tstate} ({calls[-1].tstates} T)\n")
            counts.append(tracer.count)

    atomic_write(path, fill)
    print(f"{counts[0]} instructions traced, with their Table 17 lines -> {path}",
          file=sys.stderr)
    return calls


def parse_address(text: str) -> int:
    from emu.common.errors import UserError
    from emu.common.numbers import address_arg

    try:
        return address_arg(text)
    except argparse.ArgumentTypeError as exc:
        raise UserError(f"--load: {exc}") from None


def _coupling() -> int:
    from peripherals.arm import ELBOW_TO_HAND_COUPLING
    return ELBOW_TO_HAND_COUPLING


def write_outputs(runner, calls, args) -> list[str]:
    from emu.minimover import step_analysis as sa

    written = []
    if args.events:
        if args.events.lower().endswith(".npz"):
            runner.arm.write_npz(args.events)
        else:
            runner.arm.write_events_csv(args.events)
        written.append(f"step events ({len(runner.arm.step_events)} rows, tstate = absolute "
                       f"machine T-state; STEP began at {calls[0].start_tstate}) -> {args.events}")
    if args.vcd:
        recorder = getattr(args, "bus_recorder", None)
        runner.arm.write_vcd(args.vcd, end_tstate=calls[-1].end_tstate,
                             extra_signals=() if recorder is None else recorder.signals())
        written.append(f"the six latches (windings, latch values, step markers"
                       f"{'; Z-80 bus pins' if recorder is not None else ''}; VCD, ns) -> {args.vcd}")
    if args.plot:
        sa.plot_step_timing(calls, args.plot)
        written.append(f"step timing diagram (Figure 29 style) -> {args.plot}")
    return written


# --------------------------------------------------------------------------- rendering

def _describe_port(runner) -> str:
    from peripherals.minimover import ARM_JUMPERS

    base = runner.card_base
    return (f"arm {runner.arm_number}: card J1 {ARM_JUMPERS[runner.arm_number]}, ports "
            f"{base:02X}H-{base + 7:02X}H ({base}-{base + 7})")


def report_text(runner, calls) -> str:
    from emu.minimover import step_analysis as sa
    from emu.z80.isa import hex_number
    from peripherals.minimover import HAND, JOINT_NAMES, MOTOR_COUNT, MOTOR_NAMES, PORT_AS_LISTED

    model = sa.model_figures()
    out = []
    add = out.append
    where = (f"driver at {runner.load_address:04X}H-{runner.load_address + runner.image_length - 1:04X}H "
             f"(STEP {runner.step_address:04X}H, TABP {runner.tabp_address:04X}H), "
             f"CALL stub at {runner.stub_address:04X}H")
    add(f"MiniMover-5 on a TRS-80 Model I ({runner.machine.ram_kb}K), {_describe_port(runner)}")
    add(f"  {where}; load in the hand: {runner.load_condition}")
    if runner.as_listed:
        add(f"  --as-listed: PORT = {hex_number(PORT_AS_LISTED, 2)} as printed in Table 17, "
            f"the card answers {runner.card_base:02X}H-{runner.card_base + 7:02X}H (VI-B)")
    for call in calls:
        add("")
        add(call.command)
        if not call.cont_given:
            add(f"  D = {call.delay} -> CONT = {call.cont}  ({model['cont_rule']}: "
                "the nearest one-motor pass to 1.2 + 0.03 D ms, docs/driver.md section 7)")
        else:
            add(f"  CONT = {call.cont} given directly"
                + (" (0 = 65536 delay turns, the LONGEST delay)" if call.cont == 0 else "")
                + (f"; D = {call.delay} is only shown beside VII-A's 1.2 + 0.03 D"
                   if call.delay is not None else ""))
        if call.del_words[HAND] != call.joints[HAND]:
            add(f"  J6 compensated for the elbow (VII-A, IV-C): DEL[5] = J6 + "
                f"{runner.coupling} x J3 = {call.del_words[HAND]}")
        add(f"  {'motor':<15}{'asked':>7}{'sent':>7}{'latched':>9}{'moved':>7}"
            f"{'slipped':>9}{'stalled':>9}")
        made, slipped, stalled = call.steps_made, call.slipped, call.stalled
        latched = call.latch_counts
        for m in range(MOTOR_COUNT):
            if not (call.joints[m] or call.del_words[m] or latched[m]):
                continue
            add(f"  {MOTOR_NAMES[m] + ' (' + JOINT_NAMES[m] + ')':<15}"
                f"{call.joints[m]:>7}{call.del_words[m]:>7}{latched[m]:>9}{made[m]:>7}"
                f"{slipped[m]:>9}{stalled[m]:>9}")
        dominant = call.dominant_motor
        if dominant is not None:
            passes = max(abs(n) for n in call.del_words)
            for m in range(MOTOR_COUNT):
                stepped = call.passes_stepped(m)
                if m == dominant or not stepped or len(stepped) > 12:
                    continue
                add(f"  {MOTOR_NAMES[m]} latched on passes "
                    + ", ".join(map(str, stepped))
                    + f" of {passes} (the DDA of XI-B spreads its steps evenly through the "
                    f"{MOTOR_NAMES[dominant]}'s)")
        add(f"  emulated time: {call.ms:.3f} ms ({call.tstates} T-states from STEP's first "
            "T-state to the end of its RET)")
        summary = sa.period_summary(call)
        if summary and summary["intervals"]:
            name = MOTOR_NAMES[summary["motor"]]
            parts = [f"{i['tstates']} T = {i['ms']:.4f} ms x{i['count']}"
                     for i in summary["intervals"][:4]]
            more = len(summary["intervals"]) - 4
            add(f"  step period ({name}, the dominant motor): " + ", ".join(parts)
                + (f", ... ({more} more values)" if more > 0 else ""))
            manual = summary["manual_ms"]
            line = f"    mean {summary['mean_ms']:.4f} ms"
            if manual is not None:
                line += (f"   VII-A: 1.2 + 0.03 x {call.delay} = {manual:.4f} ms "
                         f"({1000.0 * (summary['mean_ms'] - manual):+.1f} us)")
            add(line)
            if len(summary["intervals"]) > 1:
                add(f"    (each other motor stepping in a pass adds {model['step_extra_tstates']} T "
                    f"= {model['step_extra_ms']:.4f} ms to it: the driver's idle branch is not "
                    "\"equal time\", docs/driver.md section 8)")
        if call.unclaimed_writes:
            ports = sorted({p for p, _, _ in call.unclaimed_writes})
            add(f"  {len(call.unclaimed_writes)} OUTs to ports nothing answers: "
                + ", ".join(hex_number(p, 2) for p in ports))
    if runner.as_listed:
        add("")
        moved = sum(abs(v) for c in calls for v in c.steps_made)
        add(f"--as-listed: {'no motor moved' if moved == 0 else f'{moved} half-steps moved (!)'}"
            f"; {len(runner.card.latch_events)} latch writes reached the card. "
            "Unclaimed ports written:")
        for entry in runner.unclaimed_summary():
            add(f"  {hex_number(entry['port'], 2)} ({entry['port']}): {entry['count']} writes, "
                f"first at T {entry['first_tstate'] - calls[0].start_tstate} after STEP, values "
                + " ".join(hex_number(v, 1) for v in entry["values"]))
    diagram = sa.text_diagram(calls)
    if diagram:
        add("")
        add("step timing (cf. Figure 29; | steps made, x slipped, s stalled, ! made and lost):")
        out.extend(diagram)
    add("")
    out.extend(_final_pose_lines(runner))
    return "\n".join(out) + "\n"


def _final_pose_lines(runner) -> list[str]:
    arm = runner.arm
    angles = arm.joint_angles_deg()
    tip, tip_mm = arm.fingertip(), arm.fingertip(mm=True)
    lines = ["final pose (Table 6 steps -> degrees, Table 8 forward solution, Table 7 lengths):",
             "  base theta1 {:+.2f} deg   shoulder theta2 {:+.2f} deg   elbow theta3 {:+.2f} deg"
             .format(*angles[:3]),
             f"  wrist theta4 {angles[3]:+.2f} / theta5 {angles[4]:+.2f} deg  ->  pitch "
             f"{arm.pitch_deg:+.2f} deg, roll {arm.roll_deg:+.2f} deg",
             f"  hand opening {arm.hand_opening_in:.3f} in"
             + ("  (grip switch closed)" if arm.grip_switch_closed else ""),
             f"  fingertip x {tip.x:.3f} in, y {tip.y:.3f} in, z {tip.z:.3f} in   "
             f"({tip_mm.x:.1f}, {tip_mm.y:.1f}, {tip_mm.z:.1f} mm)"]
    return lines


def report_json(runner, calls) -> dict:
    """The JSON document (:func:`emu.minimover.step_analysis.step_report`)."""
    from emu.minimover import step_analysis as sa
    return sa.step_report(runner, calls)
