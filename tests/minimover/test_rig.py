"""The one builder of the Model I + card(s) + arm model(s) + world (emu/minimover/rig.py)."""

from __future__ import annotations

import pytest

from emu.common.errors import UserError
from emu.minimover.arm_session import ArmSession
from emu.minimover.armbasic import StepRunner
from emu.minimover.rig import build_rig
from emu.ui.session import Session
from peripherals.arm import MiniMoverArm
from peripherals.world import World


def test_one_arm_at_its_port():
    rig = build_rig()
    assert rig.card.base == 0x98 and rig.machine.cards == [rig.card]
    assert rig.card.arm is rig.arm and rig.arm.load == "none"
    assert rig.machine.ram_kb == 16 and not rig.machine.expansion_interface
    assert not rig.machine.heartbeat


def test_two_arms_the_world_with_the_first():
    world = World(table=False)
    rig = build_rig((2, 1), world=world, load_condition="half", grip_switch_fault="open")
    assert [c.base for c in rig.machine.cards] == [0xB8, 0x98]
    assert rig.arms[2].world is world and rig.arms[1].world is not world
    assert rig.arms[1].load == "half" and rig.arms[2].grip_switch_fault == "open"


def test_more_ram_fits_the_expansion_interface_and_a_card_at_another_port():
    rig = build_rig(ram_kb=48, arm=MiniMoverArm(), card_base=0xB8)
    assert rig.machine.expansion_interface and not rig.machine.heartbeat
    assert rig.card.base == 0xB8


@pytest.mark.parametrize("kwargs, message", [
    ({"arms": (3,)}, "arm number 3"), ({"arms": (1, 1)}, "once each"), ({"arms": ()}, "once each"),
    ({"load_condition": "heavy"}, "load condition"), ({"grip_switch_fault": "bent"}, "grip"),
    ({"arms": (1, 2), "card_base": 0x98}, "one arm"),
])
def test_bad_rigs(kwargs, message):
    with pytest.raises(UserError, match=message):
        build_rig(**kwargs)


def test_every_builder_starts_from_the_rig():
    runner = StepRunner(2)
    assert runner.machine.cards == [runner.card] and runner.card.base == 0xB8
    session = ArmSession(arms=(1, 2))
    assert [c.base for c in session.machine.cards] == [0x98, 0xB8]
    lab = Session.for_source(text=" ORG 5000H\n HALT\n END\n")
    assert [c.base for c in lab.machine.cards] == [0x98] and lab.card.arm is lab.arm
