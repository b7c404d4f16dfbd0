"""The Table 14 trainer's lesson (IX-C): "starting with position 0 and ten
blocks on the table, the user can control the arm to stack the ten blocks.
Then, telling the program to move back to position 0 will cause the blocks
to be unstacked and returned to their initial position; telling the computer
to go to the final position will stack them once again."

:func:`plan` computes, from the arm's geometry (Table 6 and 7 through
peripherals/kinematics.py, and the hand frame of peripherals/world.py), the
world (the boxes), the trainer's positions (the six position registers at
each), the key script that teaches them with @SET 200 (`mm5 basic --keys`'s
format) and the INPUT lines.  Nothing here is typed by hand but the layout's
few dimensions below; ``python -m emu.minimover.stacking`` writes the files
examples/table14_stack.* (docs/programs.md).

*Our lesson, not the manual's* (the manual prints no positions).  The layout:

* the boxes stand on an arc of radius :data:`RADIUS_IN` in front of the arm,
  one slot every :data:`SLOT_IN` in, the stack's slot in the middle, each box
  turned to face the base (its width :data:`BOX_WIDTH_IN` across the grip);
* the hand points straight down (pitch -90, roll 0) all the time and opens
  :data:`OPEN_IN` in; only the base, shoulder, elbow and hand move;
* for each box, eight positions: above it (open), down to its middle, closed
  on it (the grip switch closes, then :data:`SQUEEZE_STEPS` more steps
  stretch the grip spring), up (carrying it), over the stack at the same
  height, down onto the stack, open (released), up.

Two properties make the run exactly reversible, so that M 0 unstacks what S
stacked, to the step:

* every vertical move is made at one radius with the shoulder and elbow
  both turning the same way (both angles from the horizontal rise or both
  fall, in the forearm-below-horizontal poses at this radius), so every
  half-step of either raises the hand or every one lowers it: on the way
  down, a carried box is never lower than where the move ends;
* a box is released exactly where it rests: the stack's levels are the
  heights the shoulder and elbow steps reach (the backward solution rounded
  to steps, then the forward solution), and each box is made as tall as the
  level above it needs (about :data:`BOX_HEIGHT_IN`, each within a few
  thousandths).  A box let go higher would drop, and putting it back down
  on the table in reverse would push it into the table top: the arm model
  stalls there (peripherals/world.py), and the registers and the arm would
  part.

The key script holds one key at a time, each for as many steps as the
position needs: @SET's loop steps once per pass while a key is down, so a key
held from t to t + (n - 1/2) P (P the loop's period for that key, measured
on the emulated machine by :func:`set_periods`) is seen n times.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

from emu.common.files import write_bytes
from emu.minimover.arm_session import ArmSession
from emu.minimover.basic_runner import parse_start
from emu.minimover.keyscript import TSTATES_PER_MS
from peripherals import kinematics as kin
from peripherals.world import World, hand_geometry

#: the layout (inches)
RADIUS_IN = 7.5
SLOT_IN = 1.1
BOX_WIDTH_IN = 0.6        # across the grip
BOX_DEPTH_IN = 0.8        # along the arm
BOX_HEIGHT_IN = 0.5       # nominal: each box's height is fitted to the levels
OPEN_IN = 1.0             # the hand's opening while it moves empty
CLEARANCE_IN = 0.5        # a carried box's bottom over everything it passes
SQUEEZE_STEPS = 12        # hand steps past contact (the grip spring takes 150)
#: @SET's D in Table 14 (line 250) and @STEP's (480, 540)
TRAINER_D = 200

PITCH_DEG = -90.0
MOTORS = 6
BASE, SHOULDER, ELBOW, HAND = 0, 1, 2, 5
#: @SET's keys (asm/armbasic.asm KEYS, JOINTS): the key that adds +1 / -1 to
#: each motor's register
KEY_PLUS = {BASE: "Q", SHOULDER: "W", ELBOW: "3", HAND: "6"}
KEY_MINUS = {BASE: "1", SHOULDER: "2", ELBOW: "E", HAND: "Y"}


@dataclass
class Position:
    """One taught position: the six registers and what it is."""
    registers: tuple[int, ...]
    label: str


@dataclass
class Plan:
    start: str                      # --start X,Y,Z,P,R,G
    boxes: list[dict]               # the world file's boxes
    positions: list[Position]
    keys: str = ""                  # the key script (one @SET per position)
    inputs: list[str] = field(default_factory=list)
    stack_xy: tuple[float, float] = (0.0, 0.0)
    levels: list[float] = field(default_factory=list)   # each box's bottom on the stack
    order: list[str] = field(default_factory=list)      # box names, bottom first

    def world_json(self) -> str:
        return json.dumps({"boxes": self.boxes}, indent=1) + "\n"


def _number(v: float) -> str:
    return f"{v:g}" if float(f"{v:g}") == v else repr(v)


def _start_text(x: float, y: float, z: float, opening: float) -> str:
    return ",".join(_number(v) for v in (x, y, z, PITCH_DEG, 0.0, opening))


def _start_pose(text: str):
    return parse_start(text)


class _Frame:
    """Joint angles <-> motor positions relative to the start pose, as the
    arm model (peripherals/arm.py) computes them."""

    def __init__(self, pose):
        self.theta0 = (pose.base_deg, pose.shoulder_deg, pose.elbow_deg,
                       pose.wrist_right_deg, pose.wrist_left_deg)
        self.per_step = tuple(s * 360.0 / n for s, n in
                              zip(kin.STEP_SIGN, kin.STEPS_PER_REVOLUTION))

    def steps(self, x: float, y: float, z: float) -> list[int]:
        angles = kin.backward_solution(x, y, z, PITCH_DEG, 0.0)
        return [round((a - t0) / d) for a, t0, d in zip(angles, self.theta0, self.per_step)]

    def thetas(self, pos) -> tuple[float, ...]:
        return tuple(t0 + d * p for t0, d, p in zip(self.theta0, self.per_step, pos))

    def centre(self, pos):
        """The point between the fingertips and the grip line's direction
        (peripherals/world.py's hand_geometry, the world's own function)."""
        g = hand_geometry(self.thetas(pos), OPEN_IN, h=kin.SHOULDER_HEIGHT_IN,
                          l=kin.SEGMENT_LENGTH_IN, ll=kin.HAND_LENGTH_IN)
        return g.centre, g.grip_yaw_deg


def _vertical_ok(frame: _Frame, low, high) -> None:
    """Between ``low`` and ``high`` (same base) both the shoulder and the
    elbow angle must move the same way, and the elbow must stay below the
    horizontal and above straight down, the shoulder above: then each of
    their half-steps moves the hand the same way up or down."""
    t_low, t_high = frame.thetas(low), frame.thetas(high)
    for j in (SHOULDER, ELBOW):
        if not t_high[j] > t_low[j]:
            raise ValueError(f"layout: joint {j + 1} does not rise with the hand")
    for t in (t_low, t_high):
        if not (0 < t[SHOULDER] < 90 and -90 < t[ELBOW] < 90):
            raise ValueError("layout: a vertical move leaves the poses where "
                             "every step moves the hand one way")


def plan(boxes: int = 10) -> Plan:
    """The lesson for ``boxes`` boxes (1..10): world, positions, keys, inputs."""
    if not 1 <= boxes <= 10:
        raise ValueError("boxes: 1..10 (the trainer holds 100 positions, 8 a box)")
    slot = SLOT_IN / RADIUS_IN                        # radians between slots
    # the stack in the middle, the boxes beside it nearest first, alternately
    order = []
    for i in range(1, boxes + 1):
        k = (i + 1) // 2
        order.append(k if i % 2 else -k)
    z_grip = BOX_HEIGHT_IN / 2.0
    # the start: over the stack, the hand open, at the first box's travel height
    top_first = BOX_HEIGHT_IN + CLEARANCE_IN + z_grip
    start = _start_text(RADIUS_IN, 0.0, top_first, OPEN_IN)
    frame = _Frame(_start_pose(start))

    def at(angle: float, z: float) -> list[int]:
        return frame.steps(RADIUS_IN * math.cos(angle), RADIUS_IN * math.sin(angle), z)

    # the grip: the same shoulder and elbow steps at every source and for the
    # stack's first level, so the box's middle is at one height z_s everywhere
    low = at(0.0, z_grip)
    z_s = frame.centre(low)[0][2]
    levels_pos = [low]
    for k in range(1, boxes):
        pos = at(0.0, z_grip + k * BOX_HEIGHT_IN)
        levels_pos.append([low[0]] + pos[1:])
    level_z = [frame.centre(p)[0][2] - z_s for p in levels_pos]    # each box's bottom
    heights = [level_z[k + 1] - level_z[k] for k in range(boxes - 1)] + [BOX_HEIGHT_IN]
    tallest = max(heights)
    close_steps = math.ceil((OPEN_IN - BOX_WIDTH_IN) * kin.HAND_STEPS_PER_INCH) + SQUEEZE_STEPS

    positions: list[Position] = []
    world_boxes: list[dict] = []
    stack_xy = frame.centre(low)[0][:2]

    def add(pos, hand, label):
        regs = tuple(pos[:5]) + (hand,)
        positions.append(Position(regs, label))

    for k, slot_index in enumerate(order):
        name = f"B{k + 1}"
        angle = slot_index * slot
        src_low = at(angle, z_grip)
        src_low = [src_low[0]] + low[1:]
        (cx, cy, _), yaw = frame.centre(src_low)
        # the box faces the base: its width (size y) along the grip line
        world_boxes.append({"name": name, "x": cx, "y": cy,
                            "size": [BOX_DEPTH_IN, BOX_WIDTH_IN, heights[k]],
                            "rotation_deg": yaw - 90.0, "z": 0.0})
        travel = max(level_z[k], tallest) + CLEARANCE_IN + z_s
        up = at(angle, travel)
        src_up = [src_low[0]] + up[1:]
        stack_up = [low[0]] + up[1:]
        stack_low = levels_pos[k]
        _vertical_ok(frame, src_low, src_up)
        _vertical_ok(frame, stack_low, stack_up)
        opened, closed = 0, -close_steps
        add(src_up, opened, f"{name}: above it, open")
        add(src_low, opened, f"{name}: down, open")
        add(src_low, closed, f"{name}: gripped")
        add(src_up, closed, f"{name}: lifted")
        add(stack_up, closed, f"{name}: over the stack")
        add(stack_low, closed, f"{name}: on the stack (level {k + 1})")
        add(stack_low, opened, f"{name}: released")
        add(stack_up, opened, f"{name}: up from the stack")
    result = Plan(start, world_boxes, positions, stack_xy=tuple(stack_xy),
                  levels=level_z, order=[b["name"] for b in world_boxes])
    result.keys = key_script([(0,) * MOTORS] + [p.registers for p in positions])
    n = len(positions)
    result.inputs = ["S"] * n + ["M", "0", "M", str(n)]
    return result


# -- the key script ---------------------------------------------------------------------

_PERIODS: dict | None = None


def set_periods() -> dict[str, int]:
    """@SET 200's loop period (T-states) with each key held: measured on the
    emulated machine (ARMBASIC's SET loop and one Table 17 pass each turn),
    from the latch writes of a calibration @SET (one Table 17 pass of the
    key's motors, ARMBASIC's DOSTEP and its look at the keys)."""
    global _PERIODS
    if _PERIODS is not None:
        return _PERIODS
    session = ArmSession(world=World(table=False))
    out = {}
    for motor in (BASE, SHOULDER, ELBOW, HAND):
        for key in (KEY_PLUS[motor], KEY_MINUS[motor]):
            r = session.set(TRAINER_D, keys=f"{key}@0-60 0@100")
            intervals = set(r.motor_intervals(motor))
            if len(intervals) != 1:
                raise RuntimeError(f"@SET's period with {key} held is not constant: "
                                   f"{sorted(intervals)}")
            out[key] = intervals.pop()
    _PERIODS = out
    return out


def _ms(tstates) -> Fraction:
    return Fraction(tstates) / TSTATES_PER_MS


def key_script(targets) -> str:
    """One @SET per step from ``targets[i]`` to ``targets[i + 1]`` (register
    tuples): each motor's key held alone for its steps, the motors that
    raise the hand first (shoulder and elbow angles rising), then the base
    and the hand, then those that lower it; then the 0 key."""
    periods = set_periods()
    items = []
    for before, after in zip(targets, targets[1:]):
        delta = [a - b for a, b in zip(after, before)]
        if any(delta[j] for j in (3, 4)):
            raise ValueError("the lesson never moves the wrists")
        # rising: shoulder angle up = motor 2 down (STEP_SIGN), elbow angle up = motor 3 up
        rising = [j for j in (SHOULDER, ELBOW)
                  if delta[j] and (delta[j] * kin.STEP_SIGN[j]) > 0]
        falling = [j for j in (SHOULDER, ELBOW) if delta[j] and j not in rising]
        t = Fraction(0)
        for j in rising + [BASE, HAND] + falling:
            n = delta[j]
            if not n:
                continue
            key = KEY_PLUS[j] if n > 0 else KEY_MINUS[j]
            period = periods[key]
            hold = _ms(Fraction(period) * (abs(n) - 1) + Fraction(period, 2))
            items.append(f"{key}@{_fmt(t)}-{_fmt(t + hold)}")
            t += hold + _ms(Fraction(3 * period, 2))
        items.append(f"0@{_fmt(t)}")
    return " ".join(items)


def _fmt(ms: Fraction) -> str:
    # the key script takes decimal milliseconds: a hundredth of a ms is
    # 17.7 T-states, far inside the half-period margin
    return f"{float(ms):.2f}".rstrip("0").rstrip(".")


def write_files(directory, boxes: int = 10, stem: str = "table14_stack") -> list:
    """Write STEM_world.json, STEM.keys and STEM.inputs into ``directory``
    (the start pose is :attr:`Plan.start`, given to ``--start``)."""
    p = plan(boxes)
    d = Path(directory)
    files = {f"{stem}_world.json": p.world_json(), f"{stem}.keys": p.keys + "\n",
             f"{stem}.inputs": "\n".join(p.inputs) + "\n"}
    for name, text in files.items():
        write_bytes(d / name, text.encode("ascii"))
    return [d / name for name in files]


if __name__ == "__main__":      # pragma: no cover
    target = sys.argv[1] if len(sys.argv) > 1 else "examples"
    for path in write_files(target):
        print(path)
