"""Reports of an ARMBASIC session's commands (text and JSON).

Library code under the ``mm5 reset/read/close/set`` commands: the commands
parse options and print; what a command did is described here.  (The
``--before`` statements are read by :mod:`emu.minimover.requests` and run by
:meth:`emu.minimover.arm_session.ArmSession.execute`.)
"""

from __future__ import annotations

from emu.common.errors import UserError
from emu.minimover import armbasic as ab
from emu.minimover import driver_model as dm
from emu.minimover.step_analysis import plot_step_timing
from emu.trs80.clock import CLOCK_HZ

# ------------------------------------------------------------------------- reports

def _ms(tstates: float) -> float:
    return tstates / CLOCK_HZ * 1000.0


def period_lines(result) -> list[str]:
    """The measured time per step of the moving motors, beside VII-A."""
    lines = []
    counts = result.latch_counts
    for motor in range(ab.MOTORS):
        intervals = result.motor_intervals(motor)
        if not intervals:
            continue
        values = sorted(set(intervals))
        shown = ", ".join(f"{v} T = {_ms(v):.4f} ms x{intervals.count(v)}" for v in values[:3])
        if len(values) > 3:
            shown += f", ... ({len(values) - 3} more values, mostly pauses between keys)"
        line = f"  time per step, {ab.MOTOR_NAMES[motor]} ({counts[motor]} latch writes): {shown}"
        lines.append(line)
    if lines and result.delay is not None:
        lines.append(f"    VII-A: 1.2 + 0.03 x {result.delay} = "
                     f"{dm.manual_delay_ms(result.delay):.4f} ms between steps")
    return lines


def command_lines(result) -> list[str]:
    lines = [result.command + (f"   (arm {result.arm_number})" if result.arm_number != 1 else "")]
    if result.cont is not None and result.delay is not None:
        lines.append(f"  D = {result.delay} -> CONT = {result.cont} (ARMBASIC's GETCNT, "
                     "docs/armbasic.md)")
    lines.append(f"  emulated time: {result.ms:.3f} ms ({result.tstates} T-states)"
                 + {"break": "; ended by BREAK", "budget": "; STOPPED at the T-state budget",
                    None: ""}[result.ended_by])
    commanded, made = result.steps_commanded, result.steps_made
    slipped, stalled, latched = result.slipped, result.stalled, result.latch_counts
    rows = [m for m in range(ab.MOTORS) if commanded[m] or latched[m] or made[m]]
    if rows:
        lines.append(f"  {'motor':<19}{'counted':>8}{'latched':>9}{'moved':>7}"
                     f"{'slipped':>9}{'stalled':>9}")
        for m in rows:
            label = f"{ab.MOTOR_NAMES[m]} ({ab.JOINT_NAMES[m]})"
            lines.append(f"  {label:<19}{commanded[m]:>8}{latched[m]:>9}{made[m]:>7}"
                         f"{slipped[m]:>9}{stalled[m]:>9}")
    lines.extend(period_lines(result))
    if result.key_log:
        shown = ", ".join(f"{kind} {key} at {_ms(t - result.start_tstate):.1f} ms"
                          for t, kind, key in result.key_log[:8])
        more = len(result.key_log) - 8
        lines.append("  keys: " + shown + (f", ... ({more} more)" if more > 0 else ""))
    return lines


def pose_lines(session) -> list[str]:
    arm = session.current_arm
    if arm is None:
        return [f"no arm on ports {session.port:02X}H-{session.port + 7:02X}H"]
    angles = arm.joint_angles_deg()
    tip = arm.fingertip()
    lines = ["final pose (arm %d):" % session.arm_number,
             "  base theta1 {:+.2f}  shoulder theta2 {:+.2f}  elbow theta3 {:+.2f} deg".format(
                 *angles[:3]),
             f"  pitch {arm.pitch_deg:+.2f} deg, roll {arm.roll_deg:+.2f} deg; hand opening "
             f"{arm.hand_opening_in:.3f} in" + ("  (grip switch closed)"
                                                 if arm.grip_switch_closed else ""),
             f"  fingertip x {tip.x:.3f} in, y {tip.y:.3f} in, z {tip.z:.3f} in",
             "  motors " + ("free (no current)" if not any(arm.energised) else "energised")]
    for box in session.boxes():
        lines.append(f"  box {box['name']}: x {box['x']:.3f}, y {box['y']:.3f}, bottom z "
                     f"{box['z']:.3f} in, rotation {box['rotation_deg']:.1f} deg"
                     + ("  (held)" if box["held"] else ""))
    return lines


def report_text(session, results) -> str:
    place = session.placement
    out = [f"ARMBASIC on a TRS-80 Model I ({session.machine.ram_kb}K): jump table at "
           f"{place.armbasic:04X}H, Table 17 STEP at {session.step_address:04X}H "
           f"(VII-G: {place.blocks} blocks below {place.top:04X}H); arm "
           f"{session.arm_number} at ports {session.port:02X}H-{session.port + 7:02X}H"]
    for result in results:
        out.append("")
        if isinstance(result, tuple):
            out.append("@READ -> " + ", ".join(str(v) for v in result))
            continue
        out.extend(command_lines(result))
    out.append("")
    out.append("position registers (VII-D): " + ", ".join(str(v) for v in session.registers))
    out.extend(pose_lines(session))
    return "\n".join(out) + "\n"


def report_json(session, results) -> dict:
    items = []
    for result in results:
        if isinstance(result, tuple):
            items.append({"command": "@READ", "values": list(result)})
        else:
            items.append(result.summary())
    arm = session.current_arm
    return {
        "machine": {"model": "TRS-80 Model I", "ram_kb": session.machine.ram_kb,
                    "clock_hz": CLOCK_HZ},
        "placement": {"armbasic": session.placement.armbasic,
                      "driver": session.placement.driver, "top": session.placement.top},
        "arm": session.arm_number,
        "port": session.port,
        "commands": items,
        "registers": list(session.registers),
        "final": None if arm is None else arm.state(),
        "boxes": session.boxes(),
    }


__all__ = ["report_text", "report_json", "command_lines", "pose_lines", "period_lines"]


def command_results(session, items) -> list:
    """The results to report for what a session ran: a StepCall (a StepRunner
    call inside the session) is reported through its CommandResult."""
    out = []
    for item in items:
        if isinstance(item, ab.StepCall):
            item = next((r for r in session.commands
                         if getattr(r, "step_call", None) is item), item)
        out.append(item)
    return out


def write_outputs(session, results, *, events=None, vcd=None, plot=None) -> list[str]:
    """The files ``mm5 reset/read/close/set`` were asked for, of the current
    arm: step events (.csv/.npz), the latches' VCD, the step timing plot; one
    line per file written, for the report."""
    arm = session.current_arm
    timed = [r for r in results if not isinstance(r, tuple)]
    written = []
    if arm is None:
        return written
    if events:
        if events.lower().endswith(".npz"):
            arm.write_npz(events)
        else:
            arm.write_events_csv(events)
        written.append(f"step events ({len(arm.step_events)} rows, tstate = absolute machine "
                       f"T-state) -> {events}")
    if vcd:
        end = timed[-1].end_tstate if timed else session.tstates
        arm.write_vcd(vcd, end_tstate=end)
        written.append(f"winding lines of the six latches (VCD, ns) -> {vcd}")
    if plot:
        if not timed:
            raise UserError("--plot: no command to plot")
        plot_step_timing(timed, plot, title="; ".join(r.command for r in timed),
                         origin_name=timed[0].command.split()[0])
        written.append(f"step timing diagram -> {plot}")
    return written
