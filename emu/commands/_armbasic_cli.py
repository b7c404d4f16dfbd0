"""What ``mm5 reset``, ``mm5 read``, ``mm5 close`` and ``mm5 set`` share: the
options (the ``mm5 step`` conventions: --arm, --json, --events, --vcd,
--plot), building the ARMBASIC session, and writing the outputs."""

from __future__ import annotations

# start-up: this module imports the library inside its functions, so that
# `mm5 --help` and an argument error import no emulator (docs/architecture.md).

import json
import os
import sys

from emu.common.errors import UserError
from emu.common.files import input_path, output_path

EVENT_SUFFIXES = (".csv", ".npz")


def add_common_arguments(parser) -> None:
    parser.add_argument("--arm", default="1", metavar="1|2",
                        help="the arm: 1 = ports 98H-9FH (J1 E1-E2), 2 = B8H-BFH (E1-E3), VII-E")
    parser.add_argument("--before", action="append", default=[], metavar="STATEMENT",
                        help="an ARMBASIC statement run first (repeatable, in order), e.g. "
                             "'@STEP 50,21,3', '@SET 50 1@0-300 0@400', '@CLOSE', '@ARM 2'")
    parser.add_argument("--load-condition", default="none", metavar="none|half|rated",
                        help="the load in the hand (Table 3 slip rates)")
    parser.add_argument("--memory-size", metavar="N",
                        help="the MEMORY SIZE? answer (VII-G placement); default: ENTER")
    parser.add_argument("--world", metavar="FILE.json|FILE.toml", type=input_path,
                        help="boxes on the table: {\"boxes\": [{\"name\": \"A\", \"x\": 6, "
                             "\"y\": 2, \"size\": [1, 1, 1], \"rotation_deg\": 0}]}")
    parser.add_argument("--box", action="append", default=[], metavar="[NAME=]X,Y,SX,SY,SZ[,ROT[,Z]]",
                        help="a box on the table (inches, degrees; repeatable)")
    parser.add_argument("--start", metavar="X,Y,Z,P,R[,G]",
                        help="start pose: fingertip X, Y, Z (in), pitch, roll (deg), hand "
                             "opening G (in); default 5,0,0.5,-90,0,1")
    parser.add_argument("--budget-ms", metavar="MS",
                        help="emulated time after which a @CLOSE or @SET that has not "
                             "ended stops (default: 60000 for @CLOSE; the key script's end "
                             "+ 2000 for @SET)")
    parser.add_argument("--json", action="store_true", help="the report as JSON")
    parser.add_argument("--events", metavar="FILE", type=output_path,
                        help="step events as CSV or .npz (absolute T-states)")
    parser.add_argument("--vcd", metavar="FILE", type=output_path, help="the six latches' windings as VCD")
    parser.add_argument("--plot", metavar="FILE.png", type=output_path, help="step timing diagram (matplotlib)")


def add_delay_argument(parser) -> None:
    parser.add_argument("delay", metavar="D", nargs="?",
                        help="the delay expression D (VII-A: 1.2 + 0.03 D ms); default 50")


def add_keys_argument(parser, what: str) -> None:
    parser.add_argument("--keys", metavar="SCRIPT", default=None,
                        help=f"{what}: KEYS@START[-END] items in emulated ms from the "
                             "command's start, e.g. '1@0-500 2+3@100-300 0@600' "
                             "(docs/armbasic.md, key scripts)")
    parser.add_argument("--grip-fault", metavar="open|shorted", default=None,
                        help="fault the grip switch as II-E step 10 describes")


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise UserError(f"{what}: {text!r} is not a number") from None
    if not value == value or value in (float("inf"), float("-inf")):
        raise UserError(f"{what}: {text!r} is not a finite number")
    return value


def _check_output(path, option, suffixes) -> None:
    """The name's ending (the rest -- folder, links, inputs -- is emu.common.files's)."""
    from emu.common.files import STDOUT, check_output
    if path is None:
        return
    if path != STDOUT and suffixes is not None and \
            os.path.splitext(path)[1].lower() not in suffixes:
        raise UserError(f"{option} {path}: the name must end in " + " or ".join(suffixes))
    check_output(path, option)


def parse_delay(args):
    from emu.minimover import armbasic as ab
    if getattr(args, "delay", None) is None:
        return None
    text = str(args.delay).strip()
    try:
        value = int(text)
    except ValueError:
        raise UserError(f"D: {args.delay!r} is not a whole number") from None
    ab.delay_to_cont(value)
    return value


def build_session(args, *, grip_fault=None):
    """Check every option (nothing runs, nothing is written, on a bad one),
    then build the session and run the --before statements."""
    from emu.minimover.arm_report import check_statement, parse_statement
    from emu.minimover.arm_session import ArmSession
    from emu.common.numbers import parse_int
    from peripherals.arm import ArmPose
    from peripherals.world import build_world, load_world_file, parse_box_spec

    arm_text = str(args.arm).strip()
    if arm_text not in ("1", "2"):
        raise UserError(f"--arm {args.arm}: choose 1 (J1 E1-E2, ports 98H-9FH) or 2 "
                        "(J1 E1-E3, ports B8H-BFH), VII-E")
    if args.load_condition not in ("none", "half", "rated"):
        raise UserError(f"--load-condition {args.load_condition}: choose none, half or rated "
                        "(Table 3)")
    if grip_fault not in (None, "open", "shorted"):
        raise UserError(f"--grip-fault {grip_fault}: choose open or shorted (II-E step 10)")
    statements = []
    for n, text in enumerate(args.before, start=1):
        name, values = parse_statement(text, f"--before #{n}")
        check_statement(name, values, f"--before #{n}")
        statements.append((name, values))
    memory_size = None
    if args.memory_size is not None:
        try:
            memory_size = parse_int(args.memory_size)
        except (UserError, ValueError) as exc:
            raise UserError(f"--memory-size {args.memory_size}: {exc}") from None
    budget = None
    if args.budget_ms is not None:
        from emu.minimover.keyscript import ms_to_tstates
        ms = _number(args.budget_ms, "--budget-ms")
        if ms <= 0:
            raise UserError(f"--budget-ms {args.budget_ms}: must be positive")
        budget = max(1, ms_to_tstates(ms))
    pose = None
    if args.start is not None:
        fields = [f for f in args.start.replace(" ", "").split(",") if f]
        if len(fields) not in (5, 6):
            raise UserError(f"--start {args.start}: expected X,Y,Z,P,R[,G]")
        values = [_number(f, "--start") for f in fields]
        try:
            pose = ArmPose.from_fingertip(*values[:5], hand_opening_in=values[5]
                                          if len(values) == 6 else 1.0)
        except ValueError as exc:
            raise UserError(f"--start {args.start}: {exc}") from None
    boxes = []
    world = None
    if args.world is not None:
        world = load_world_file(args.world)
        boxes = list(world.boxes)
    for n, spec in enumerate(args.box, start=len(boxes) + 1):
        boxes.append(parse_box_spec(spec, "--box", n))
    if boxes:
        try:
            world = build_world(boxes)
        except UserError as exc:
            raise UserError(f"--box: {exc}") from None
    _check_output(args.events, "--events", EVENT_SUFFIXES)
    _check_output(args.vcd, "--vcd", (".vcd",))
    _check_output(args.plot, "--plot", (".png",))
    try:
        session = ArmSession(arms=(int(arm_text),), load_condition=args.load_condition,
                             memory_size=memory_size, pose=pose, world=world,
                             grip_switch_fault=grip_fault)
    except ValueError as exc:
        raise UserError(f"--start/--box: {exc}") from None
    session.budget_tstates = budget
    results = []
    from emu.minimover.arm_report import run_statement
    for name, values in statements:
        results.append(run_statement(session, name, values))
    return session, results


def _as_result(session, item):
    """StepCalls are reported through their CommandResult."""
    from emu.minimover.armbasic import StepCall
    if isinstance(item, StepCall):
        for result in session.commands:
            if getattr(result, "step_call", None) is item:
                return result
    return item


def finish(session, results, args, stopped: str | None = None) -> int:
    """Print the report, write the outputs; ``stopped`` is the budget message."""
    from emu.minimover.arm_report import report_json, report_text

    results = [_as_result(session, r) for r in results]
    if args.json:
        data = report_json(session, results)
        if stopped:
            data["stopped"] = stopped
        json.dump(data, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(report_text(session, results))
    written = write_outputs(session, results, args)
    if not args.json:
        for line in written:
            print(line)
    if stopped:
        print(f"mm5 {args.command}: stopped: {stopped}", file=sys.stderr)
        return 1
    return 0


def write_outputs(session, results, args) -> list[str]:
    from emu.minimover.step_analysis import plot_step_timing

    arm = session.current_arm
    timed = [r for r in results if not isinstance(r, tuple)]
    written = []
    if arm is None:
        return written
    if args.events:
        if args.events.lower().endswith(".npz"):
            arm.write_npz(args.events)
        else:
            arm.write_events_csv(args.events)
        written.append(f"step events ({len(arm.step_events)} rows, tstate = absolute machine "
                       f"T-state) -> {args.events}")
    if args.vcd:
        end = timed[-1].end_tstate if timed else session.tstates
        arm.write_vcd(args.vcd, end_tstate=end)
        written.append(f"winding lines of the six latches (VCD, ns) -> {args.vcd}")
    if args.plot:
        if not timed:
            raise UserError("--plot: no command to plot")
        plot_step_timing(timed, args.plot, title="; ".join(r.command for r in timed),
                         origin_name=timed[0].command.split()[0])
        written.append(f"step timing diagram -> {args.plot}")
    return written


def run_one(args, action) -> int:
    """Build the session, run ``action(session)`` (one command), report."""
    from emu.minimover.arm_session import CommandBudgetExceeded

    session, results = build_session(args, grip_fault=getattr(args, "grip_fault", None))
    try:
        results.append(action(session))
    except CommandBudgetExceeded as exc:
        results.append(exc.result)
        return finish(session, results, args, stopped=str(exc))
    return finish(session, results, args)
