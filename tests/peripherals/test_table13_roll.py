"""Table 13's pick-and-place: the roll from 0 to 90 degrees turns the box the way
the program intends (the wrist convention of peripherals/kinematics.py).

The program's own arithmetic (statements 5020-5220 with R1 = 1, 220-260 and
330-420: C = INT(S*T) - W, ``@STEP S,C1,-C2,C3,-C4,C5``) is done here in
Python; the moves run through ARMBASIC on the emulated Model I.  Table 7's
H = 7.68 in is used (the program prints 8.1; issue 12 compares the two).
"""

import math

import pytest

from emu.minimover.arm_session import ArmSession
from peripherals import kinematics as kin
from peripherals.arm import ArmPose
from peripherals.world import build_world, parse_box_spec

S = (937.8, 937.8, 551.4, 203.7, 203.7)      # statements 121-123, steps per radian
R1 = 1                                        # statement 113
A = (8, 0, 0.5, -90, 0)
B = (8, 0, 1.5, -90, 0)
C = (6, 5, 1.5, -90, 90)
D = (6, 5, 0.5, -90, 90)


def table13_angles(x, y, z, p, r):
    """Subroutine 5000 (radians), H = 7.68."""
    t = kin.backward_solution(x, y, z, p, r, r1=R1, software_limits=True)
    return [math.radians(a) for a in t]


def counts(point):
    return [int(s * t) for s, t in zip(S, table13_angles(*point))]   # INT(S*T)


def test_roll_0_to_90_turns_the_box_clockwise_seen_from_above():
    world = build_world([parse_box_spec("BOX=8,0,1.6,0.8,1.0")])
    session = ArmSession(world=world, pose=ArmPose.from_fingertip(*B, hand_opening_in=1.2))
    where = counts(B)

    def move(point, delay=50):
        nonlocal where
        new = counts(point)
        c = [n - w for n, w in zip(new, where)]
        where = new
        session.step(delay, c[0], -c[1], c[2], -c[3], c[4])    # statement 420

    move(A)
    session.close(50)                                           # statement 500
    session.step(100, 0, 0, 0, 0, 0, -20)                       # 520: squeeze, GR < 0
    assert session.boxes()[0]["held"]
    move(B)
    move(C)
    tip = session.current_arm.fingertip()
    # The Cartesian roll (Eq. 9) is what the program asked for.
    t = session.current_arm.joint_angles_deg()
    cartesian = kin.forward_solution(*t, r1=1)
    assert cartesian.roll_deg == pytest.approx(90, abs=0.5)
    assert (tip.x, tip.y, tip.z) == (pytest.approx(6, abs=0.02), pytest.approx(5, abs=0.02),
                                     pytest.approx(1.5, abs=0.02))
    move(D)
    session.step(50, 0, 0, 0, 0, 0, 100)                        # statement 470: open
    box = session.boxes()[0]
    assert not box["held"]
    assert (box["x"], box["y"]) == (pytest.approx(6, abs=0.05), pytest.approx(5, abs=0.05))
    assert box["z"] == 0.0
    # Roll +90 is clockwise looking along the hand (Figure 32): seen from above the
    # box turned by -90 degrees; under Eq. 2's sign it would have turned by +90.
    turn = (box["rotation_deg"] + 180) % 360 - 180
    assert turn == pytest.approx(-90, abs=1.0)


def test_table10_and_table9_agree_on_the_point_but_not_the_wrists():
    # Table 10 (lines 210-220) swaps theta4 and theta5 against Table 9 / Table 13.
    t9 = kin.backward_solution(6, 5, 1.5, -90, 90, r1=1)
    assert t9.theta4_deg == pytest.approx(-90 + 90 + math.degrees(math.atan2(5, 6)))
    tip = kin.forward_solution(*t9, r1=1)
    assert (tip.x, tip.y, tip.z, tip.pitch_deg, tip.roll_deg) == pytest.approx(
        (6, 5, 1.5, -90, 90))


@pytest.mark.parametrize("point, statement", [
    ((1, 1, 1, -90, 0), 180), ((-3, 4, 2, -90, 0), 200), ((8, 0, 1, -90, 300), 240),
    ((2.3, 0, 3, 0, 0), 280), ((30, 0, 2, -90, 0), 320), ((6.3, 0, 7.68, 0, 0), 370),
])
def test_table10_software_limits(point, statement):
    with pytest.raises(kin.OutOfReach) as info:
        kin.backward_solution(*point, software_limits=True)
    assert info.value.statement == statement
