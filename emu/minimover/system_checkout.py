"""Section II-E, the system check-out, run end to end through ARMBASIC on the
emulated Model I with a scripted keyboard.

II-E: (1) ``@ARM 2`` if the jumper was changed; (2) ``@SET``; (3)-(8) each key
pair moves the joint II-E names, the way it names (1 base clockwise, Q back;
2 upper arm up, W down; 3/E forearm up/down at the elbow, the hand keeping its
orientation; 4/R pitch up/down and 5/T roll, two motors each; 6/Y hand open /
closed, left open); (9) the 0 key leaves manual mode; (10) ``@CLOSE`` closes
the hand and the prompt comes back -- with the grip switch shorted the hand
does not close, with it open the motor goes on closing and the prompt never
comes: BREAK.  Each key is held :data:`HOLD_MS`, the keys one after another;
what each did is read from the arm model's step events inside its window.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from emu.minimover.arm_session import ArmSession
from emu.minimover.keyscript import ms_to_tstates
from peripherals import kinematics as kin

HOLD_MS = 250           # each key held this long
GAP_MS = 100            # between keys
#: (step of II-E, key, what it must do: (quantity, sign), the words of II-E)
KEY_TESTS = (
    (3, "1", ("theta1", -1), "the base rotates clockwise"),
    (3, "Q", ("theta1", +1), "the base rotates the opposite way"),
    (4, "2", ("theta2", +1), "the upper arm rotates up about the shoulder"),
    (4, "W", ("theta2", -1), "the upper arm moves down"),
    (5, "3", ("theta3", +1), "the forearm bends up at the elbow, the hand keeps its orientation"),
    (5, "E", ("theta3", -1), "the forearm bends down"),
    (6, "4", ("pitch", +1), "the hand moves up (pitch), two motors driven"),
    (6, "R", ("pitch", -1), "the hand moves down (pitch)"),
    (7, "5", ("roll", +1), "the hand twists (roll), two motors driven"),
    (7, "T", ("roll", -1), "the hand twists back"),
    (8, "Y", ("opening", -1), "the hand closes"),
    (8, "6", ("opening", +1), "the hand opens (and is left open)"),
)
#: How long @CLOSE may go on with the grip switch open before BREAK (ms).
BREAK_AFTER_MS = 5000
MOTORS_OF = {"theta1": {0}, "theta2": {1}, "theta3": {2, 5}, "pitch": {3, 4},
             "roll": {3, 4}, "opening": {5}}


@dataclass
class SystemStep:
    number: int
    text: str
    ok: bool
    details: list[str] = field(default_factory=list)


@dataclass
class SystemCheckout:
    arm: int
    steps: list[SystemStep]
    tstates: int
    session: object = None

    @property
    def passed(self) -> bool:
        return all(step.ok for step in self.steps)


def key_script() -> str:
    items, t = [], 0
    for _, key, _, _ in KEY_TESTS:
        items.append(f"{key}@{t}-{t + HOLD_MS}")
        t += HOLD_MS + GAP_MS
    items.append(f"0@{t}")
    return " ".join(items)


def _window_change(events, arm, t0: int, t1: int) -> dict:
    """Joint quantities' change from the half-steps moved in [t0, t1)."""
    rows = events[(events["tstate"] >= t0) & (events["tstate"] < t1)]
    moved = [int(rows["moved"][rows["motor"] == m].sum()) for m in range(6)]
    deg = [kin.steps_to_degrees(j, moved[j]) for j in range(5)]
    return {"theta1": deg[0], "theta2": deg[1], "theta3": deg[2],
            "pitch": (deg[3] + deg[4]) / 2.0, "roll": (deg[3] - deg[4]) / 2.0,   # kinematics
            "opening": (moved[5] - moved[2]) / kin.HAND_STEPS_PER_INCH, "moved": moved}


def run_system_checkout(arm: int = 1, *, delay: int = 50, grip_fault: str | None = None,
                        world=None) -> SystemCheckout:

    session = ArmSession(arms=(arm,), grip_switch_fault=grip_fault, world=world)
    steps: list[SystemStep] = []
    if arm == 2:
        session.arm(2)
        steps.append(SystemStep(1, "@ARM 2 (the jumper moved to E1-E3)", session.port == 0xB8,
                                [f"ARMBASIC now addresses ports {session.port}-{session.port + 7}"]))
    script = key_script()
    result = session.set(delay, keys=script)
    steps.append(SystemStep(2, f"@SET {delay}: manual mode", True,
                            [f"keys: {script}"]))
    events = result.events
    t = result.start_tstate
    arm_model = session.current_arm
    for number, key, (quantity, sign), words in KEY_TESTS:
        t0, t1 = t, t + ms_to_tstates(HOLD_MS + GAP_MS)
        change = _window_change(events, arm_model, t0, t1)
        t = t1
        value = change[quantity]
        others = [q for q in ("theta1", "theta2", "theta3", "pitch", "roll", "opening")
                  if q != quantity and abs(change[q]) > 1e-9]
        moving = {m for m in range(6) if change["moved"][m]}
        ok = value * sign > 0 and not others and moving <= MOTORS_OF[quantity]
        unit = "in" if quantity == "opening" else "deg"
        detail = (f"{quantity} {value:+.2f} {unit}; motors moved "
                  + (", ".join(f"J{m + 1} {change['moved'][m]:+d}" for m in sorted(moving))
                     or "none"))
        if others:
            detail += "; also changed: " + ", ".join(f"{q} {change[q]:+.2f}" for q in others)
        steps.append(SystemStep(number, f"key {key}: {words}", ok, [detail]))
    steps.append(SystemStep(9, "the 0 key leaves manual mode (the > prompt)",
                            result.ended_by is None,
                            [f"@SET returned after {result.ms:.1f} ms"]))
    close = session.close(delay, keys=f"BREAK@{BREAK_AFTER_MS}-{BREAK_AFTER_MS + 200}")
    hand = close.steps_commanded[5]
    if close.ended_by == "break":
        text = ("@CLOSE: the motor went on closing and the prompt did not come back: "
                "BREAK pressed -- the grip switch is open (II-E step 10)")
        ok = False
    elif hand == 0 and not arm_model.hand_opening_in == 0.0:
        text = "@CLOSE: the hand did not close -- the grip switch is shorted (II-E step 10)"
        ok = False
    else:
        text = "@CLOSE: the hand closed and the prompt came back"
        ok = arm_model.grip_switch_closed
    steps.append(SystemStep(10, text, ok,
                            [f"{-hand} closing steps in {close.ms:.1f} ms; hand "
                             f"{arm_model.hand_opening_in:.3f} in open; stalled "
                             f"{close.stalled[5]}"]))
    return SystemCheckout(arm, steps, session.tstates, session)


def report(check: SystemCheckout) -> str:
    out = [f"MiniMover-5 system check-out (Section II-E) through ARMBASIC, arm {check.arm}"]
    for step in check.steps:
        out.append(f"({step.number}) {step.text}  {'OK' if step.ok else 'FAILED'}")
        out.extend(f"      {line}" for line in step.details)
    out.append(f"system check-out {'passed' if check.passed else 'FAILED'} "
               f"({check.tstates} T-states emulated)")
    return "\n".join(out) + "\n"


__all__ = ["run_system_checkout", "report", "key_script", "KEY_TESTS"]
