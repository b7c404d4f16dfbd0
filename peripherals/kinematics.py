"""MiniMover-5 kinematics: motor steps <-> joint angles, and the forward and
backward arm solutions of Section VIII.

Everything here is pure arithmetic on numbers; the stepper/cable state lives in
:mod:`peripherals.arm`.

Angles follow VIII-A / Figure 31: theta1 base swivel, theta2 shoulder and
theta3 elbow, both measured from the horizontal (the cable drives of IV-B keep
the forearm's angle to the horizontal fixed when the shoulder moves, so theta3
is an absolute angle, not the bend between the segments), theta4 / theta5 the
right / left wrist angles, also from the horizontal.  The wrist differential
(Eqs. 1, 2; Table 8 steps 1, 2) gives Pitch P = (theta5 + theta4) / 2 and Roll
R = (theta5 - theta4) / 2.  (Eq. 5 in the text prints "theta5 - theta4" for P;
Eq. 1, Table 8 and Table 10 statement 460 all say "+", so we follow them.)
"""

from __future__ import annotations

import math
from typing import NamedTuple

# Table 6: motor half-steps per revolution of each revolute joint (motor 1..5 =
# index 0..4: base, shoulder, elbow, wrist right, wrist left).
STEPS_PER_REVOLUTION = (5893, 5893, 3465, 1280, 1280)

# Table 13, statement 420: ``@STEP S,C1,-C2,C3,-C4,C5`` where Cn = INT(Sn*Tn)
# is the change of joint angle n in steps.  So a positive step of motor 2
# (shoulder) or motor 4 (wrist right) DEcreases theta2 / theta4; motors 1, 3, 5
# turn their joint the same way as the step sign.
STEP_SIGN = (+1, -1, +1, -1, +1)

# VIII-E: hand opening proportional to the hand motor's steps, S6 = 309
# steps/inch.  Table 13 (statements 460-470: "OPEN HAND IF GR>0",
# ``@STEP S,0,0,0,0,0,GR``) shows a positive hand step opens the hand.
HAND_STEPS_PER_INCH = 309

# Table 7 segment lengths, inches.  (Table 7's mm column prints 117.8 for L,
# a misprint of 177.8 = 7.00 in; we keep inches and convert with 25.4.)
SHOULDER_HEIGHT_IN = 7.68   # H: table top to shoulder axis
SEGMENT_LENGTH_IN = 7.00    # L: shoulder-elbow and elbow-wrist
HAND_LENGTH_IN = 3.80       # LL: wrist axis to the point between the fingertips
MM_PER_INCH = 25.4

# VIII-E, Eq. 32 constants (hand length as a function of the opening G).
HAND_L1_IN = 2.20
HAND_L2_IN = 1.70
HAND_G0_IN = 1.52


def steps_to_degrees(joint: int, steps: float) -> float:
    """Joint angle change (degrees) made by ``steps`` motor half-steps of
    revolute joint ``joint`` (0..4), with the Table 13 sign convention."""
    return STEP_SIGN[joint] * steps * 360.0 / STEPS_PER_REVOLUTION[joint]


def degrees_to_steps(joint: int, degrees: float) -> float:
    """Inverse of :func:`steps_to_degrees` (not rounded)."""
    return STEP_SIGN[joint] * degrees * STEPS_PER_REVOLUTION[joint] / 360.0


def hand_length_in(opening_in: float) -> float:
    """VIII-E Eq. 32: hand length LL for a hand opening G (inches).

    The printed equation is garbled in our copy ("L1 + L2^2 - (G - G0^2)/2");
    the reading consistent with the text is the two-bar linkage
    LL = L1 + sqrt(L2^2 - ((G - G0)/2)^2): it gives LL = L1 + L2 = 3.90 in at
    G = G0 and 3.72-3.73 in at G = 0 and 3 in, i.e. the "+-0.10 in" variation
    the text states around the nominal 3.80 in.
    """
    half = (opening_in - HAND_G0_IN) / 2.0
    return HAND_L1_IN + math.sqrt(max(HAND_L2_IN * HAND_L2_IN - half * half, 0.0))


class Fingertip(NamedTuple):
    """The end point (centre between the fingertips) and hand orientation."""
    x: float          # in front of the base pivot (inches, or mm)
    y: float          # to the left of the arm
    z: float          # above the table top
    pitch_deg: float  # P, from the horizontal, up positive (Figure 32)
    roll_deg: float   # R, clockwise positive looking along the hand (Figure 32)

    def to_mm(self) -> "Fingertip":
        return Fingertip(self.x * MM_PER_INCH, self.y * MM_PER_INCH,
                         self.z * MM_PER_INCH, self.pitch_deg, self.roll_deg)


def forward_solution(theta1_deg: float, theta2_deg: float, theta3_deg: float,
                     theta4_deg: float, theta5_deg: float, *,
                     h: float = SHOULDER_HEIGHT_IN, l: float = SEGMENT_LENGTH_IN,
                     ll: float = HAND_LENGTH_IN) -> Fingertip:
    """Table 8: joint angles (degrees) -> X, Y, Z (units of h, l, ll), P, R."""
    t1, t2, t3 = (math.radians(a) for a in (theta1_deg, theta2_deg, theta3_deg))
    pitch = math.radians((theta5_deg + theta4_deg) / 2.0)      # step 1
    roll_deg = (theta5_deg - theta4_deg) / 2.0                 # step 2
    rr = l * math.cos(t2) + l * math.cos(t3) + ll * math.cos(pitch)   # step 3
    x = rr * math.cos(t1)                                      # step 4
    y = rr * math.sin(t1)                                      # step 5
    z = h + l * math.sin(t2) + l * math.sin(t3) + ll * math.sin(pitch)  # step 6
    return Fingertip(x, y, z, math.degrees(pitch), roll_deg)


class JointAngles(NamedTuple):
    theta1_deg: float
    theta2_deg: float
    theta3_deg: float
    theta4_deg: float
    theta5_deg: float


def backward_solution(x: float, y: float, z: float, pitch_deg: float,
                      roll_deg: float, *, h: float = SHOULDER_HEIGHT_IN,
                      l: float = SEGMENT_LENGTH_IN,
                      ll: float = HAND_LENGTH_IN) -> JointAngles:
    """Table 9 / Table 10 (statements 170-350), arm-frame roll (R1 = 0).

    The wrist angles are the inverse of Table 8 steps 1-2 (theta5 = P + R,
    theta4 = P - R, as Table 10 statements 210-220), so that
    forward_solution(*backward_solution(...)) returns the input.  Raises
    ValueError when the point is beyond the arm's reach (Table 10 line 320).
    """
    rr = math.hypot(x, y)
    t1 = math.atan2(y, x)
    p = math.radians(pitch_deg)
    r0 = rr - ll * math.cos(p)
    z0 = z - ll * math.sin(p) - h
    beta = math.atan2(z0, r0)
    d2 = r0 * r0 + z0 * z0
    if d2 == 0.0:
        raise ValueError("backward solution: wrist at the shoulder axis")
    a = 4.0 * l * l / d2 - 1.0
    if a < 0.0:
        raise ValueError(f"backward solution: ({x}, {y}, {z}) is past the arm's reach")
    alpha = math.atan(math.sqrt(a))
    return JointAngles(math.degrees(t1), math.degrees(alpha + beta),
                       math.degrees(beta - alpha), pitch_deg - roll_deg,
                       pitch_deg + roll_deg)
