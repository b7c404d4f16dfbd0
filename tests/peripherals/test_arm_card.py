"""The arm behind the real card: OUT to the motor ports moves the joints, and
the checkout procedure of Section II-C reads the grip switch through IN 9FH."""

from __future__ import annotations

import pytest

from peripherals.arm import HAND, ArmPose, MiniMoverArm
from peripherals.minimover_card import MiniMoverCard
from peripherals.stepper import PHASE_SEQUENCE

BASE_PORT = 0x98          # VI-B, J1 E1-E2: 98H..9DH motors, 9FH aux input


def test_out_to_each_motor_port_steps_that_motor():
    arm = MiniMoverArm(pose=ArmPose(0, 45, -45, -45, -45, 1.5))
    card = MiniMoverCard(BASE_PORT, arm=arm)
    t = 0
    for motor in range(6):
        for i in range(1, 11):               # ten half-steps forward through Table 16
            card.io_write(BASE_PORT + motor, PHASE_SEQUENCE[i % 8], t)
            t += 50_000
    assert arm.positions == (10, 10, 10, 10, 10, 10)
    assert len(arm.latch_log) == 60
    assert list(arm.latch_log["tstate"][:2]) == [0, 50_000]


def test_checkout_procedure_grip_switch_reads_15_then_143():
    # II-C steps (5)-(8): OUT 0 frees the motors; turn the hand gear by hand
    # until the switch clicks; PRINT INP(159) shows 15 open, 143 closed.
    arm = MiniMoverArm(pose=ArmPose(0, 45, -45, -45, -45, 0.1))
    card = MiniMoverCard(BASE_PORT, arm=arm)
    for port in range(0x98, 0x9E):
        card.io_write(port, 0, 0)
    assert card.io_read(0x9F, 10) == 15
    arm.back_drive(HAND, -round(0.1 * 309), 20)
    assert arm.grip_switch_closed
    assert card.io_read(0x9F, 30) == 143


def test_energised_motor_cannot_be_back_driven_through_the_card():
    # II-C step (3)-(4): OUT I,10 locks the gears
    arm = MiniMoverArm()
    card = MiniMoverCard(BASE_PORT, arm=arm)
    card.io_write(0x9D, 10, 0)
    with pytest.raises(ValueError, match="energised"):
        arm.back_drive(HAND, 1, 10)
