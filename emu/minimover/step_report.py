"""``mm5 step``'s report and files, as library code: the budget a list of
@STEP requests needs (from the static model, before anything runs), the text
report of the calls, the --trace run and the --events/--vcd/--plot files.
The JSON document is :func:`emu.minimover.step_analysis.step_report`; the
numbers all come from :mod:`emu.minimover.step_analysis`."""

from __future__ import annotations

from emu.common.errors import UserError
from emu.common.files import atomic_write
from emu.minimover.step_analysis import (expected_tstates, model_figures, period_summary,
                                         plot_step_timing, text_diagram)
from emu.minimover.steptrace import traced
from emu.trs80.clock import tstates_to_seconds
from emu.z80.isa import hex_number
from peripherals.minimover import (ARM_JUMPERS, HAND, JOINT_NAMES, MOTOR_COUNT, MOTOR_NAMES,
                                   PORT_AS_LISTED)


def count_text(value: int) -> str:
    """5.59e10 style for a large count, as --max-tstates accepts it."""
    if value < 100_000:
        return str(value)
    return f"{value:.3g}".replace("e+0", "e").replace("e+", "e")


def emulated_time_text(tstates: int) -> str:
    """1.5 h / 3.2 min / 4.0 s: how long a run is on the emulated Model I."""
    seconds = tstates_to_seconds(tstates)
    if seconds >= 3600:
        return f"{seconds / 3600:.1f} h"
    if seconds >= 60:
        return f"{seconds / 60:.1f} min"
    return f"{seconds:.1f} s"


#: Above this many T-states (about a minute of emulated time) ``mm5 step``
#: says on stderr how long the run will be before it starts.
LONG_RUN_TSTATES = 10**8


def check_budget(statements, max_tstates: int) -> str | None:
    """Every statement's T-states from the static model, before anything runs:
    a UserError naming the figure when they pass ``max_tstates``, else the
    warning to print for a run of LONG_RUN_TSTATES or more (or None)."""
    expected = sum(expected_tstates(list(request.del_words), request.cont_word)
                   for request in statements)
    if expected > max_tstates:
        raise UserError(f"the run needs about {count_text(expected)} T-states "
                        f"({emulated_time_text(expected)} of emulated time), more than "
                        f"--max-tstates {count_text(max_tstates)}: raise --max-tstates to run it")
    if expected >= LONG_RUN_TSTATES:
        return (f"about {emulated_time_text(expected)} of emulated time "
                f"({count_text(expected)} T-states); this takes a while")
    return None


def traced_calls(runner, statements, path) -> tuple[list, int]:
    """``--trace``: the calls, stepped one instruction at a time with their Table 17
    lines written to ``path`` whole (emu/minimover/steptrace.py); the calls and
    the number of instructions traced."""
    calls, counts = [], []

    def fill(handle):
        with traced(runner, handle) as tracer:
            for request in statements:
                handle.write(f"-- {request.text}\n")
                calls.append(runner.run(request))
                handle.write(f"-- STEP began at T={calls[-1].start_tstate}, returned at "
                             f"T={calls[-1].end_tstate} ({calls[-1].tstates} T)\n")
            counts.append(tracer.count)

    atomic_write(path, fill)
    return calls, counts[0]


def write_outputs(runner, calls, *, events=None, vcd=None, plot=None,
                  bus_recorder=None) -> list[str]:
    """Write the files asked for (``events`` .csv/.npz, ``vcd``, ``plot`` .png);
    one line per file written, for the report."""
    written = []
    if events:
        if events.lower().endswith(".npz"):
            runner.arm.write_npz(events)
        else:
            runner.arm.write_events_csv(events)
        written.append(f"step events ({len(runner.arm.step_events)} rows, tstate = absolute "
                       f"machine T-state; STEP began at {calls[0].start_tstate}) -> {events}")
    if vcd:
        runner.arm.write_vcd(vcd, end_tstate=calls[-1].end_tstate,
                             extra_signals=() if bus_recorder is None else bus_recorder.signals())
        written.append(f"the six latches (windings, latch values, step markers"
                       f"{'; Z-80 bus pins' if bus_recorder is not None else ''}; VCD, ns) -> {vcd}")
    if plot:
        plot_step_timing(calls, plot)
        written.append(f"step timing diagram (Figure 29 style) -> {plot}")
    return written


def describe_port(runner) -> str:
    """The arm's card: its jumper and ports (VI-B, VII-E)."""
    base = runner.card_base
    return (f"arm {runner.arm_number}: card J1 {ARM_JUMPERS[runner.arm_number]}, ports "
            f"{base:02X}H-{base + 7:02X}H ({base}-{base + 7})")


def report_text(runner, calls) -> str:
    """``mm5 step``'s text report of a run of @STEP calls: the driver's place,
    each call's D and CONT, steps per motor, the step period beside VII-A's
    1.2 + 0.03 D ms, the text diagram and the final pose."""
    model = model_figures()
    out = []
    add = out.append
    where = (f"driver at {runner.load_address:04X}H-{runner.load_address + runner.image_length - 1:04X}H "
             f"(STEP {runner.step_address:04X}H, TABP {runner.tabp_address:04X}H), "
             f"CALL stub at {runner.stub_address:04X}H")
    add(f"MiniMover-5 on a TRS-80 Model I ({runner.machine.ram_kb}K), {describe_port(runner)}")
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
        summary = period_summary(call)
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
    diagram = text_diagram(calls)
    if diagram:
        add("")
        add("step timing (cf. Figure 29; | steps made, x slipped, s stalled, ! made and lost):")
        out.extend(diagram)
    add("")
    out.extend(final_pose_lines(runner))
    return "\n".join(out) + "\n"


def final_pose_lines(runner) -> list[str]:
    """The arm's joints, hand and fingertip after the run (Tables 6-8)."""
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
