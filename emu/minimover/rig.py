"""The rig: a TRS-80 Model I with MiniMover-5 card(s) on its I/O bus, the arm
model(s) behind them and the table-top world they act on.

:func:`build_rig` is the one place that puts these together; the @STEP runner
(:class:`emu.minimover.armbasic.StepRunner`), the ARMBASIC session
(:class:`emu.minimover.arm_session.ArmSession`), the II-C check-out and the
lab's / monitor's session (emu/ui/session.py) all start from it, then load
their programs into ``rig.machine``.

* ``arms``: the arm numbers (1: card jumpered J1 E1-E2, ports 98H-9FH = 152;
  2: E1-E3, B8H-BFH = 184; VI-B, VII-E), one card and one arm model each;
* ``card_base``: a card at another base port than the arm number's (the
  check-out of a card jumpered for the other arm; one arm only);
* the arm models: ``arm`` (one, built by the caller), ``arm_factory(number)``,
  or :class:`peripherals.arm.MiniMoverArm` with ``load_condition`` (Table 3),
  ``pose`` and ``world`` (the world goes to the first arm only: one world, one
  arm acting in it);
* the machine: ``ram_kb`` (more than 16K needs the Expansion Interface, which
  is then fitted), ``heartbeat`` (the Expansion Interface's 40 Hz interrupt;
  off by default, as the timing measurements assume), ``rom``, ``engine``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

from emu.common.errors import UserError
from emu.minimover.requests import check_arm_number
from emu.trs80.model1 import Model1
from peripherals.arm import NO_SLIP_RATES, MiniMoverArm
from peripherals.minimover import ARM_PORTS
from peripherals.minimover_card import MiniMoverCard

GRIP_SWITCH_FAULTS = (None, "open", "shorted")


@dataclass
class Rig:
    """The parts: ``machine``, ``arms`` and ``cards`` by arm number, ``world``."""

    machine: Model1
    arms: dict = field(default_factory=dict)
    cards: dict = field(default_factory=dict)
    world: object = None

    @property
    def arm(self):
        """The first arm model."""
        return next(iter(self.arms.values()))

    @property
    def card(self):
        """The first card."""
        return next(iter(self.cards.values()))


def check_load_condition(load_condition: str, name: str = "load condition") -> str:
    """Table 3's loads in the hand: none, half, rated."""
    if load_condition not in NO_SLIP_RATES:
        shown = load_condition if name.startswith("--") else repr(load_condition)
        raise UserError(f"{name} {shown}: choose " + ", ".join(NO_SLIP_RATES) + " (Table 3)")
    return load_condition


def build_rig(arms: Sequence[int] | int = (1,), *, ram_kb: int = 16,
              heartbeat: bool = False, rom=None, engine: str | None = None,
              load_condition: str = "none", pose=None, world=None, arm=None,
              arm_factory=None, grip_switch_fault: str | None = None,
              card_base: int | None = None) -> Rig:
    """A Model I with a MiniMover-5 card and an arm model per arm number."""
    if isinstance(arms, int) and not isinstance(arms, bool):
        arms = (arms,)
    arms = tuple(arms)
    if not arms or len(set(arms)) != len(arms):
        raise UserError(f"arms {arms!r}: give 1, 2 or both, once each")
    for number in arms:
        check_arm_number(number)
    if (arm is not None or card_base is not None) and len(arms) != 1:
        raise UserError("one arm model or card base port is for one arm")
    if arm is None and arm_factory is None:
        check_load_condition(load_condition)
    if grip_switch_fault not in GRIP_SWITCH_FAULTS:
        raise UserError(f"grip switch fault {grip_switch_fault!r}: choose open or "
                        "shorted (II-E step 10)")
    machine = Model1(ram_kb=ram_kb, expansion_interface=ram_kb > 16 or heartbeat,
                     heartbeat=heartbeat, rom=rom, engine=engine)
    rig = Rig(machine, world=world)
    for number in arms:
        if arm is not None:
            model = arm
        elif arm_factory is not None:
            model = arm_factory(number)
        else:
            kwargs = {"load": load_condition}
            if pose is not None:
                kwargs["pose"] = pose
            if world is not None and number == arms[0]:
                kwargs["world"] = world
            model = MiniMoverArm(**kwargs)
        if grip_switch_fault is not None:
            model.grip_switch_fault = grip_switch_fault
        card = MiniMoverCard(ARM_PORTS[number] if card_base is None else card_base, arm=model)
        machine.attach_card(card)
        rig.arms[number] = model
        rig.cards[number] = card
    return rig


__all__ = ["Rig", "build_rig", "check_load_condition", "GRIP_SWITCH_FAULTS"]
