"""The interface check-out of Section II-C on the emulated Model I (the
library side of ``mm5 checkout``).

II-C checks the card from Level II BASIC: ``FOR I=152 TO 157: OUT I,10: NEXT I``
must lock all six motors, ``... OUT I,0 ...`` must free them, and
``PRINT INP(159)`` must print 15 with the hand open and 143 once the hand has
been closed on the grip switch (184..191 for a card with J1 at E1-E3).  We
have no BASIC ROM to ship, so each BASIC line becomes a small Z-80 program
kept as source beside the driver (asm/checkout_out.asm, asm/checkout_in.asm),
assembled by the project's assembler with the ports defined for the arm,
loaded at 4200H and run to its HALT on a 16K Model I with the card on the
I/O bus.  :func:`run_checkout` returns what each step saw; the command only
prints it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import asm
from emu.minimover.rig import build_rig
from peripherals.arm import MiniMoverArm
from peripherals.minimover import ARM_PORTS, AUX_INPUT_OFFSET, HAND, MOTOR_COUNT, MOTOR_NAMES
from peripherals.minimover_card import winding_list
from tools.assemble import assemble_file

PROGRAM_ORG = 0x4200
RESULT_ADDR = 0x4300        # where the IN program stores what it read
LOCK_PATTERN = 10           # II-C step (3): OUT I,10
FREE_PATTERN = 0            # II-C step (5): OUT I,0
HAND_OPEN_READS = 15        # II-C step (7)
GRIP_CLOSED_READS = 143     # II-C step (8)
HAND_OPEN_HALF_STEPS = 309  # II-C (7): open the hand about an inch more (309 steps/in, VIII-E)
HAND_CLOSE_LIMIT = 3000     # more half-steps than the hand's whole 0-3 in travel (Table 2)
STEP_BUDGET = 10_000        # T-states allowed per program (each takes well under 200)


OUT_LOOP_SOURCE = "checkout_out.asm"
IN_SOURCE = "checkout_in.asm"


def _assemble(name: str, defines: dict[str, int]) -> bytes:

    return assemble_file(asm.source_path(name), defines=defines, org=PROGRAM_ORG).flat_image()


def out_loop_program(first_port: int, pattern: int) -> bytes:
    """``FOR I=first TO first+5: OUT I,pattern: NEXT I`` at 4200H, assembled by
    the project's assembler from asm/checkout_out.asm."""
    return _assemble(OUT_LOOP_SOURCE, {"FIRST": first_port, "PATTERN": pattern})


def in_program(input_port: int) -> bytes:
    """``PRINT INP(input_port)`` at 4200H (the value lands at RESULT_ADDR),
    assembled from asm/checkout_in.asm."""
    return _assemble(IN_SOURCE, {"PORT": input_port, "RESULT": RESULT_ADDR})


@dataclass
class CheckoutStep:
    number: int
    text: str
    ok: bool
    details: list[str] = field(default_factory=list)


@dataclass
class CheckoutResult:
    arm: int
    first_port: int
    card_base: int
    steps: list[CheckoutStep]
    tstates: int
    unclaimed_writes: list[tuple[int, int, int]] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return all(step.ok for step in self.steps)


def run_checkout(arm: int = 1, card_base: int | None = None) -> CheckoutResult:
    """Run II-C steps (3)-(8) for ``arm`` (1: 152-159, 2: 184-191) on a card at
    ``card_base`` (default: the card jumpered for that arm), with the arm model
    (peripherals.arm.MiniMoverArm) on the card: the "manual" parts of II-C --
    trying the drive gears, opening and closing the hand by turning its gear --
    are the arm model's ``back_drive``, which a motor holding torque refuses."""

    first_port = ARM_PORTS[arm]
    model = MiniMoverArm()
    rig = build_rig((arm,), arm=model, card_base=card_base)
    machine, card = rig.machine, rig.card

    def run_program(code: bytes) -> None:
        machine.load(PROGRAM_ORG, code)
        machine.set_entry(PROGRAM_ORG)
        machine.run(STEP_BUDGET)

    def turn_by_hand(motor: int, half_steps: int) -> int | None:
        """Turn a drive gear by hand: half-steps moved, or None if it resists (locked)."""
        try:
            return model.back_drive(motor, half_steps, machine.cpu.tstates)
        except ValueError:
            return None

    def gear_turns(motor: int) -> bool:
        """II-C (4)/(6): try the gear one half-step each way and put it back."""
        moved = turn_by_hand(motor, 1)
        if moved is None:
            return False
        if moved:
            turn_by_hand(motor, -moved)
            return True
        back = turn_by_hand(motor, -1)          # at an end stop: try the other way
        if back:
            turn_by_hand(motor, -back)
        return bool(back)

    last = first_port + MOTOR_COUNT - 1
    input_port = first_port + AUX_INPUT_OFFSET
    steps = []

    run_program(out_loop_program(first_port, LOCK_PATTERN))
    details = []
    for motor, name in enumerate(MOTOR_NAMES):
        on = card.energised(motor)
        details.append(f"{name:<12} latch {card.motor_latches[motor]:02X}H  windings "
                       f"{winding_list(on)} on")
    steps.append(CheckoutStep(3, f"FOR I={first_port} TO {last}: OUT I,{LOCK_PATTERN}: NEXT I",
                              True, details))
    turning = [name for motor, name in enumerate(MOTOR_NAMES) if gear_turns(motor)]
    steps.append(CheckoutStep(4, "the six drive gears are locked and resist turning",
                              not turning,
                              [f"turns freely: {', '.join(turning)}"] if turning else []))

    run_program(out_loop_program(first_port, FREE_PATTERN))
    steps.append(CheckoutStep(5, f"FOR I={first_port} TO {last}: OUT I,0: NEXT I", True))
    stuck = [name for motor, name in enumerate(MOTOR_NAMES) if not gear_turns(motor)]
    steps.append(CheckoutStep(6, "the six drive gears are free to turn again", not stuck,
                              [f"resists turning: {', '.join(stuck)}"] if stuck else []))

    # (7) open the hand by turning its gear (positive hand steps open it).
    opened = turn_by_hand(HAND, HAND_OPEN_HALF_STEPS) or 0
    run_program(in_program(input_port))
    value = machine.memory.memory[RESULT_ADDR]
    steps.append(CheckoutStep(
        7, f"hand opened by turning its drive gear; PRINT INP({input_port})",
        value == HAND_OPEN_READS,
        [f"{value}    (the manual expects {HAND_OPEN_READS}; hand {model.hand_opening_in:.2f} in "
         f"open after {opened} half-steps by hand)"]))

    # (8) close it by hand until the grip switch clicks.
    closing = 0
    while not model.grip_switch_closed and closing < HAND_CLOSE_LIMIT:
        if not turn_by_hand(HAND, -1):
            break
        closing += 1
    run_program(in_program(input_port))
    value = machine.memory.memory[RESULT_ADDR]
    click = "click" if model.grip_switch_closed else "no click"
    steps.append(CheckoutStep(
        8, f"hand closed until the grip switch clicks; PRINT INP({input_port})",
        value == GRIP_CLOSED_READS,
        [f"{value}    (the manual expects {GRIP_CLOSED_READS}; {click} after {closing} "
         "half-steps by hand)"]))
    return CheckoutResult(arm, first_port, card.base, steps, machine.cpu.tstates,
                          list(machine.unclaimed_writes))
