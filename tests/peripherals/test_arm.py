"""Joints (Table 6, Table 13 signs), end stops (Table 2), the hand, grip
switch and spring (IV-C), the elbow-to-hand coupling, the default pose."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import pytest

from peripherals.arm import (BASE, DEFAULT_POSE, ELBOW, ELBOW_TO_HAND_COUPLING, HAND, SHOULDER,
                             TABLE13_START_POSE, WRIST_LEFT, WRIST_RIGHT, ArmPose, MiniMoverArm)
from peripherals.stepper import PHASE_SEQUENCE

SLOW = 100_000
STEPS_PER_REV = (5893, 5893, 3465, 1280, 1280)          # Table 6
MID_POSE = ArmPose(0.0, 45.0, -45.0, -45.0, -45.0, 1.5)


class Driver:
    """Steps motors one half-step per write, slowly (no slip)."""

    def __init__(self, arm):
        self.arm = arm
        self.t = 0
        self.index = [0] * 6

    def step(self, motor, n):
        sign = 1 if n > 0 else -1
        for _ in range(abs(n)):
            self.index[motor] = (self.index[motor] + sign) % 8
            self.arm.on_latch(motor, PHASE_SEQUENCE[self.index[motor]], self.t)
            self.t += SLOW


def deg(joint, steps):
    return steps * 360.0 / STEPS_PER_REV[joint]


@pytest.mark.parametrize("joint,sign", [(0, 1), (1, -1), (2, 1), (3, -1), (4, 1)])
def test_joint_angle_per_step_and_sign(joint, sign):
    arm = MiniMoverArm(pose=MID_POSE)
    d = Driver(arm)
    before = arm.joint_angles_deg()[joint]
    d.step(joint, 25)
    after = arm.joint_angles_deg()[joint]
    assert after - before == pytest.approx(sign * deg(joint, 25), abs=1e-12)
    # and against Table 6's printed steps-per-degree column
    per_degree = (16.37, 16.37, 9.63, 3.56, 3.56)[joint]
    assert abs(after - before) == pytest.approx(25 / per_degree, rel=2e-3)


def test_wrist_differential_pitch_and_roll():
    arm = MiniMoverArm(pose=MID_POSE)
    d = Driver(arm)
    # theta4 and theta5 both up (motor 4 negative, motor 5 positive): pitch
    d.step(WRIST_RIGHT, -20)
    d.step(WRIST_LEFT, 20)
    assert arm.pitch_deg == pytest.approx(-45.0 + deg(3, 20))
    assert arm.roll_deg == pytest.approx(0.0, abs=1e-12)
    # theta4 down, theta5 up: roll (R = (theta4 - theta5) / 2, negative), pitch unchanged
    d.step(WRIST_RIGHT, 20)
    d.step(WRIST_LEFT, 20)
    assert arm.pitch_deg == pytest.approx(-45.0 + deg(3, 20))
    assert arm.roll_deg == pytest.approx(-deg(3, 20))


def test_base_end_stops_stall_and_count():
    arm = MiniMoverArm(pose=MID_POSE)
    d = Driver(arm)
    limit = math.floor(90 * 5893 / 360)       # 1473.25 -> 1473 steps to +90 deg
    d.step(BASE, limit + 27)
    assert arm.positions[BASE] == limit
    assert arm.stalled_steps[BASE] == 27
    ev = arm.step_events
    assert ev["stalled"].sum() == 27 and (ev["moved"][ev["stalled"]] == 0).all()
    d.step(BASE, -10)                          # off the stop at once
    assert arm.positions[BASE] == limit - 10
    d.step(BASE, -(2 * limit + 50))
    assert arm.positions[BASE] == -limit and arm.stalled_steps[BASE] == 27 + 60
    assert arm.joint_angles_deg()[0] == pytest.approx(-deg(0, limit))


def test_shoulder_upper_stop():
    arm = MiniMoverArm(pose=ArmPose(0, 140, 30, 0, 0, 1.0))
    d = Driver(arm)
    d.step(SHOULDER, -100)                     # negative motor-2 steps raise theta2
    allowed = math.floor(4 * 5893 / 360)
    assert arm.positions[SHOULDER] == -allowed and arm.stalled_steps[SHOULDER] == 100 - allowed


def test_elbow_bend_stops_straight_and_folded():
    # bend = theta3 - theta2 in [-149, 0] (Table 2; Table 10 line 370)
    arm = MiniMoverArm(pose=ArmPose(0, 10, 10, 10, 10, 1.0))   # straight: on the stop
    d = Driver(arm)
    d.step(ELBOW, 1)                          # would bend past straight
    d.step(SHOULDER, 1)                       # lowering the shoulder: the same
    assert arm.positions[:3] == (0, 0, 0)
    assert arm.stalled_steps[ELBOW] == 1 and arm.stalled_steps[SHOULDER] == 1
    d.step(ELBOW, -5)
    assert arm.positions[ELBOW] == -5
    arm2 = MiniMoverArm(pose=ArmPose(0, 100, -45, -45, -45, 1.0))  # bend -145
    d2 = Driver(arm2)
    d2.step(ELBOW, -60)
    allowed = math.floor(4 * 3465 / 360)      # 38.5 -> 38 steps to -149
    assert arm2.positions[ELBOW] == -allowed and arm2.stalled_steps[ELBOW] == 60 - allowed


def test_elbow_stalls_on_the_wrist_pitch_stop():
    # hand pitched 90 deg below the forearm: on the wrist's relative stop
    arm = MiniMoverArm(pose=ArmPose(0, 45, -45, -135, -135, 1.0))
    d = Driver(arm)
    d.step(ELBOW, 1)                          # raising the forearm: past the stop
    assert arm.positions[ELBOW] == 0 and arm.stalled_steps[ELBOW] == 1
    d.step(ELBOW, -3)                         # lowering it: into range
    assert arm.positions[ELBOW] == -3


def test_wrist_roll_stop():
    arm = MiniMoverArm(pose=ArmPose(0, 45, -45, -45 + 179, -45 - 179, 1.0))  # roll 179
    d = Driver(arm)
    d.step(WRIST_LEFT, -20)                   # +0.140625 deg of roll per step
    assert arm.positions[WRIST_LEFT] == -math.floor(1 / (180 / 1280))
    assert arm.stalled_steps[WRIST_LEFT] == 20 - 7


def test_start_pose_outside_limits_is_rejected():
    with pytest.raises(ValueError, match="base"):
        MiniMoverArm(pose=ArmPose(95, 45, -45, -45, -45, 1.0))
    with pytest.raises(ValueError, match="elbow_bend"):
        MiniMoverArm(pose=ArmPose(0, 45, 50, 0, 0, 1.0))
    with pytest.raises(ValueError, match="hand_opening"):
        MiniMoverArm(pose=ArmPose(0, 45, -45, -45, -45, 0.5), object_width_in=1.0)
    with pytest.raises(ValueError, match="load"):
        MiniMoverArm(load="heavy")


# ------------------------------------------------------------------ the hand

def test_grip_switch_closes_at_the_object_width_then_the_spring_stretches():
    arm = MiniMoverArm(pose=ArmPose(0, 45, -45, -45, -45, 1.52), object_width_in=1.0)
    d = Driver(arm)
    # (1.52 - 1.00) in * 309 steps/in = 160.68 steps of closing to contact
    to_contact = math.ceil((1.52 - 1.00) * 309)
    assert to_contact == 161
    d.step(HAND, -(to_contact - 1))
    assert not arm.grip_switch_closed
    assert arm.hand_opening_in == pytest.approx(1.52 - 160 / 309)
    d.step(HAND, -1)
    assert arm.grip_switch_closed and arm.hand_opening_in == 1.0
    d.step(HAND, -9)                           # squeezing: the hand stays on the object
    assert arm.hand_opening_in == 1.0
    assert arm.grip_spring_steps == pytest.approx(170 - 160.68)
    assert arm.positions[HAND] == -170        # the motor did turn
    # opening again first relaxes the spring
    d.step(HAND, 9)
    assert arm.grip_switch_closed and arm.grip_spring_steps == pytest.approx(0.32)
    d.step(HAND, 1)
    assert not arm.grip_switch_closed and arm.grip_spring_steps == 0.0
    assert arm.hand_opening_in == pytest.approx(1.0 + 0.68 / 309)
    ev = arm.step_events
    first_closed = int(ev["grip_switch_closed"].argmax())
    assert ev["pos_hand"][first_closed] == -161


def test_hand_closes_on_itself_at_zero_width():
    arm = MiniMoverArm(pose=ArmPose(0, 45, -45, -45, -45, 0.5))
    d = Driver(arm)
    d.step(HAND, -154)                         # 0.5 * 309 = 154.5
    assert not arm.grip_switch_closed
    d.step(HAND, -1)
    assert arm.grip_switch_closed and arm.hand_opening_in == 0.0


def test_grip_spring_travel_limit_stalls_the_hand_motor():
    arm = MiniMoverArm(pose=ArmPose(0, 45, -45, -45, -45, 1.52), object_width_in=1.0,
                       grip_spring_travel_steps=20)
    d = Driver(arm)
    d.step(HAND, -200)
    assert arm.positions[HAND] == -math.floor(160.68 + 20)
    assert arm.stalled_steps[HAND] == 200 - 180
    assert arm.grip_spring_steps == pytest.approx(180 - 160.68)


def test_hand_open_stop_at_three_inches():
    arm = MiniMoverArm(pose=ArmPose(0, 45, -45, -45, -45, 2.9))
    d = Driver(arm)
    d.step(HAND, 40)                           # 0.1 in * 309 = 30.9 steps of room
    assert arm.positions[HAND] == 30 and arm.stalled_steps[HAND] == 10
    assert arm.hand_opening_in == pytest.approx(2.9 + 30 / 309)


def test_elbow_moves_the_hand_unless_the_hand_plays_out_the_coupling():
    assert ELBOW_TO_HAND_COUPLING != 0
    arm = MiniMoverArm(pose=MID_POSE)
    d = Driver(arm)
    d.step(ELBOW, 20)
    assert arm.hand_opening_in == pytest.approx(1.5 - 20 * ELBOW_TO_HAND_COUPLING / 309)
    d.step(ELBOW, -20)
    assert arm.hand_opening_in == pytest.approx(1.5)
    # the @STEP uncoupling of VII-A: J6 += COUPLING * J3
    d.step(ELBOW, -30)
    d.step(HAND, -30 * ELBOW_TO_HAND_COUPLING)
    assert arm.hand_opening_in == pytest.approx(1.5)
    assert arm.joint_angles_deg()[2] == pytest.approx(-45.0 - deg(2, 30))


def test_elbow_motion_can_close_the_grip_switch():
    arm = MiniMoverArm(pose=ArmPose(0, 45, -45, -45, -45, 2 / 309))   # 2 steps open
    d = Driver(arm)
    sign = 1 if ELBOW_TO_HAND_COUPLING > 0 else -1
    d.step(ELBOW, sign * 1)
    assert not arm.grip_switch_closed
    d.step(ELBOW, sign * 2)
    assert arm.grip_switch_closed
    assert arm.stalled_steps[ELBOW] == 0      # the coupling never stalls the elbow


# ------------------------------------------------------------------ pose, fingertip

def test_table13_pose_is_its_initialisation_point():
    # Table 13 statement 10000: X=5, Y=0, Z=0, pitch -90, roll 0
    p = TABLE13_START_POSE
    t2, t3 = math.radians(p.shoulder_deg), math.radians(p.elbow_deg)
    pitch = math.radians((p.wrist_left_deg + p.wrist_right_deg) / 2)
    rr = 7.0 * math.cos(t2) + 7.0 * math.cos(t3) + 3.8 * math.cos(pitch)
    z = 7.68 + 7.0 * math.sin(t2) + 7.0 * math.sin(t3) + 3.8 * math.sin(pitch)
    assert (rr, z) == (pytest.approx(5.0), pytest.approx(0.0, abs=1e-9))
    assert p.base_deg == 0.0 and pitch == pytest.approx(-math.pi / 2)
    # Table 10 lines 360-370 accept it
    assert -35 <= p.shoulder_deg <= 144 and 0 <= p.shoulder_deg - p.elbow_deg <= 149
    arm = MiniMoverArm(pose=TABLE13_START_POSE)
    tip = arm.fingertip()
    assert (tip.x, tip.y, tip.z) == (pytest.approx(5.0), 0.0, pytest.approx(0.0, abs=1e-9))
    assert arm.fingertip(mm=True).x == pytest.approx(127.0)
    assert not arm.grip_switch_closed
    assert all(m == 0 for m in arm.energised)          # starts free
    state = json.loads(json.dumps(arm.state()))
    assert state["fingertip_in"]["x"] == pytest.approx(5.0)
    assert state["grip_switch_closed"] is False


def test_fingertip_follows_the_joints():
    arm = MiniMoverArm(pose=ArmPose(0, 0, -0.0, 0, 0, 1.52),
                       joint_limits={"elbow_bend": (-149.0, 0.0)})
    assert arm.fingertip().x == pytest.approx(17.8)
    assert arm.fingertip(variable_hand_length=True).x == pytest.approx(14.0 + 3.9)
    d = Driver(arm)
    d.step(BASE, 5893 // 8)                    # ~45 degrees of swivel
    a = math.radians(deg(0, 5893 // 8))
    tip = arm.fingertip()
    assert (tip.x, tip.y) == (pytest.approx(17.8 * math.cos(a)), pytest.approx(17.8 * math.sin(a)))


def test_clock_constant_is_exact():
    arm = MiniMoverArm()
    assert arm.clock_hz == Fraction(10_644_500, 6)
    assert MiniMoverArm(clock_hz=10_644_500 / 6).clock_hz == Fraction(10_644_500, 6)


def test_two_state_jump_into_a_stop_moves_part_way():
    # one half-step of room below +90 degrees: a two-state jump makes one
    room = ArmPose(90.0 - 1.5 * 360 / 5893, 45, -45, -45, -45, 1.0)
    arm = MiniMoverArm(pose=room)
    arm.on_latch(BASE, PHASE_SEQUENCE[2], 0)
    ev = arm.step_events[-1]
    assert (ev["requested"], ev["moved"], ev["stalled"]) == (2, 1, True)
    assert arm.positions[BASE] == 1 and arm.stalled_steps[BASE] == 1
    assert arm.steps_made[BASE] == 1


def test_bad_tstates_are_rejected():
    arm = MiniMoverArm()
    for bad in (-1, 1.5, "10"):
        with pytest.raises(ValueError, match="tstate"):
            arm.on_latch(BASE, 1, bad)
    with pytest.raises(ValueError, match="motor"):
        arm.back_drive(7, 1, 0)


def test_numpy_and_bool_arguments_take_the_checked_path_to_the_same_records():
    """on_latch checks plain ints in one combined test and everything else in
    _check_latch: numpy integers (and a bool motor, an int to Python) give the
    records plain ints give, and a write earlier than the last is refused on
    both paths."""
    import numpy as np

    writes = [(motor, PHASE_SEQUENCE[(k * (motor + 1)) % 8], 4000 * k)
              for k in range(1, 60) for motor in (BASE, 1, ELBOW, HAND)]
    plain, numpy_args, bools = MiniMoverArm(), MiniMoverArm(), MiniMoverArm()
    for motor, mask, t in writes:
        plain.on_latch(motor, mask, t)
        numpy_args.on_latch(np.int64(motor), np.uint8(mask), np.int64(t))
        bools.on_latch(True if motor == 1 else motor, mask, t)
    for other in (numpy_args, bools):
        assert other.step_events.tobytes() == plain.step_events.tobytes()
        assert other.latch_log.tobytes() == plain.latch_log.tobytes()
        assert other.state() == plain.state()
    assert plain.steps_made[BASE] > 0
    for arm, t in ((plain, 4000), (numpy_args, np.int64(4000))):
        with pytest.raises(ValueError, match="earlier than the previous write"):
            arm.on_latch(BASE, 1, t)


def test_default_pose_is_half_an_inch_above_the_table13_point():
    tip = MiniMoverArm().fingertip()
    assert (tip.x, tip.y, tip.z) == (pytest.approx(5.0), pytest.approx(0.0),
                                     pytest.approx(0.5))
    assert tip.pitch_deg == pytest.approx(-90.0)


# -- ArmPose.parse: every command's --start X,Y,Z,P,R[,G] ----------------------

def test_start_pose_parse_five_and_six_fields():
    from peripherals.arm import ArmPose
    five = ArmPose.parse("5,0,0.5,-90,0")
    assert five == ArmPose.from_fingertip(5, 0, 0.5, -90, 0) and five.hand_opening_in == 1.0
    six = ArmPose.parse("5, 0, 0.5, -90, 0, 1.5")
    assert six.hand_opening_in == 1.5 and six.base_deg == five.base_deg


@pytest.mark.parametrize("text, why", [("5,0,0.5,-90", "expected X,Y,Z,P,R[,G]"),
                                       ("5,0,0.5,-90,0,1,2", "expected X,Y,Z,P,R[,G]"),
                                       ("", "expected"), ("5,0,nan,-90,0", "finite"),
                                       ("5,0,inf,-90,0", "finite"), ("5,0,x,-90,0", "not a number")])
def test_start_pose_parse_refuses_with_the_option_named(text, why):
    from emu.common.errors import UserError
    from peripherals.arm import ArmPose
    with pytest.raises(UserError) as info:
        ArmPose.parse(text, "--start")
    assert str(info.value).startswith("--start") and why in str(info.value)


def test_start_pose_out_of_reach_is_a_user_error():
    from emu.common.errors import UserError
    from peripherals.arm import ArmPose
    with pytest.raises(UserError, match="--start 40,0,0,-90,0"):
        ArmPose.parse("40,0,0,-90,0")
