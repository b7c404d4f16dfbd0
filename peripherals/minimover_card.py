"""The MiniMover-5 interface card (manual Section VI), on the Model I's I/O bus.

How the card decodes addresses (VI-B, Figure 24).  The card sees A0-A7, D0-D7
and the TRS-80's OUT and IN strobes on the expansion connector.  IC17 (74LS00)
compares A3-A7 with the value set by jumper J1 and, on a match, enables IC16,
a 74LS138 1-of-8 decoder whose select inputs are A0-A2.  Each decoder output
is NOR'd (IC14, IC18: 74LS02) with the OUT pulse, so an OUT to one of the
card's eight ports gives a positive device-select pulse DEV0..DEV6 that loads
one output latch; DEV7 enables the input buffer for an IN.  So the card
answers exactly eight consecutive ports whose low three bits are the offset:

    J1 E1-E2 (as shipped):  98H-9FH = 152-159      J1 E1-E3:  B8H-BFH = 184-191
    base+0 base motor       base+1 shoulder        base+2 elbow
    base+3 wrist right      base+4 wrist left      base+5 hand
    base+6 auxiliary 4-bit output                  base+7 auxiliary 4-bit input

J1 is an etched trace (VI-B footnote): a card rewired for another computer can
be given any base whose low three bits are zero (A0-A2 go to the decoder);
any other base cannot be produced by the circuit and is refused.  Two cards,
one per jumper setting, share one machine (VI-A, IX-E).

Output latches (VI-C, Figure 25): D0-D3 pass through four inverters of IC15
into seven 74LS75 quad latches; a latch holds its four bits until the next OUT
to its port.  Each change is stamped with the absolute T-state of the write
strobe as the CPU hands it over (OUT (n),A: offset 9, OUT (C),r: offset 10,
per the SingleStepTests cycle data).  The latches offer both polarities; for
the motors the phase pattern the program writes is the pattern that drives
the windings (Table 16 is given in the values software writes), so patterns
are kept here as written.  On the auxiliary output the inverter shows: P8
pins 1, 3, 5, 7 carry the complement of D0-D3 and pins 2, 4, 6, 8 the data as
written (VI-C, Table 4).

Motor drivers (VI-E, Figure 27): the UDN5707A quad NAND drivers gate each
winding with its pair partner, so the two windings of a pair (D0/D1 and
D2/D3) are never on together whatever the latch holds: a winding is on when
its bit is set and its partner's is clear.  The half-step sequence of Table 16
(1, 5, 4, 6, 2, 0AH, 8, 9) never asks for both windings of a pair; a latch
value outside it (other than 0, all off) is recorded as an anomaly with what
the windings actually do.  All windings off: the motor holds no torque and can
be back-driven (II-C step 6).

Auxiliary input (VI-D, Figure 26): IC19, a 74LS366 inverting tri-state buffer,
drives the data bus only while DEV7 is active (an IN from base+7).  Each input
has a pull-up, so an open input reads 0 and an input switched to ground reads
1.  VI-D counts four inputs, and Table 4 puts them on D4-D7 (pins 11-14), the
grip switch on D7; the user's three are D4-D6.  D0-D3 read 1: II-C expects
IN 159 to give 15 (0FH) with the hand open and 143 (8FH) once the grip switch
has closed.  (Table 4 also lists D2 and D3 "from pads E4/E6"; the manual does
not say how those pads are strapped, only that the result reads 15, so D0-D3
are modelled as constant 1s.)

Section X, the 8-bit parallel-port configuration, is a second ``mode`` of the
same card: IC17 and IC19 are replaced by jumpers (X-A), so the card no longer
decodes a port; the host's parallel output register carries the pattern on
bits 0-3 and the motor number on bits 4-6, and bit 7 is the OUT line.  The
four bits are strobed into the addressed latch on the rising edge of bit 7
(X-B: clear bit 7, output, set bit 7, output again).  X-B's footnote numbers
the motors 1 (001, the base) to 6 (110, the hand); numbers 0 and 7 select no
motor here and such strobes are recorded in ``unmapped_strobes``.  With IC19
replaced by jumpers the inputs reach the host uninverted: an open input reads
1, the closed grip switch reads 0 on bit 7 (D0-D3, which the manual does not
describe for this configuration, are returned as 1s).  Some parallel ports invert
(X-B footnote): ``inverting_port=True`` complements every value written.
"""

from __future__ import annotations

from functools import partial
from typing import Protocol

from emu.common.errors import UserError
from emu.common.numbers import parse_int
# Motor names, ports, jumpers and Table 16: the one set in peripherals/minimover.py.
from peripherals.minimover import (ARM_JUMPERS, AUX_INPUT_OFFSET,  # noqa: F401 (re-exported)
                                   AUX_OUTPUT_OFFSET, JUMPER_BASES, MOTOR_COUNT, MOTOR_NAMES,
                                   PHASE_TABLE, PORTS_PER_CARD)

ALL_OFF = 0x0
PATTERN_MASK = 0x0F

#: VI-D: the grip switch is on D7; D4-D6 are the user's auxiliary inputs.
GRIP_SWITCH_BIT = 0x80
USER_INPUT_BITS = 0x70
#: D0-D3 read 1 through the TRS-80 card (II-C: 15 with the hand open).
UNDRIVEN_INPUT_BITS = 0x0F

#: Section X: the parallel register's fields.
PARALLEL_STROBE_BIT = 0x80
PARALLEL_MOTOR_SHIFT = 4
PARALLEL_MOTOR_MASK = 0x07

MODES = ("trs80", "parallel")


class Arm(Protocol):
    """What the card needs of an attached arm (peripherals/arm.py, MiniMoverArm)."""

    grip_switch_closed: bool

    def on_latch(self, motor: int, energised: int, tstate: int) -> None: ...


def energised_windings(pattern: int) -> int:
    """VI-E: the 4-bit mask of windings actually on for a latched pattern.

    The UDN5707A NAND gating lets a winding conduct only when its bit is set
    and its pair partner's bit (D0/D1, D2/D3) is clear.
    """
    pattern &= PATTERN_MASK
    on = 0
    for bit, partner in ((0x1, 0x2), (0x2, 0x1), (0x4, 0x8), (0x8, 0x4)):
        if pattern & bit and not pattern & partner:
            on |= bit
    return on


#: energised_windings of every 4-bit pattern (the card looks it up on each latch write)
_ENERGISED = tuple(energised_windings(p) for p in range(16))
_PHASES = frozenset(PHASE_TABLE)


def winding_list(mask: int) -> str:
    """'1 and 4' style list of the windings (1-4 = D0-D3) in a mask."""
    names = [str(bit + 1) for bit in range(4) if mask & (1 << bit)]
    if not names:
        return "none"
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def describe_pattern(pattern: int) -> str:
    """What a latched pattern does to the windings, in words."""
    pattern &= PATTERN_MASK
    on = energised_windings(pattern)
    if pattern == ALL_OFF:
        return "all windings off: no holding torque, the motor can be back-driven"
    if pattern in PHASE_TABLE:
        return (f"Table 16 state {PHASE_TABLE.index(pattern)} ({pattern:X}H): "
                f"windings {winding_list(on)} on")
    clashes = [pair for pair, bits in (("1/2", 0x3), ("3/4", 0xC)) if pattern & bits == bits]
    text = (f"{pattern:X}H is not in Table 16: the NAND gating turns both windings of pair "
            f"{' and '.join(clashes)} off, so windings {winding_list(on)} are on")
    if on == 0:
        text += " (no holding torque)"
    elif on in PHASE_TABLE:
        text += f" (the same as Table 16 state {PHASE_TABLE.index(on)})"
    return text


def check_base(base: int) -> int:
    """A card base address the jumper (or a rewired card) can produce, else one clear error."""
    if not isinstance(base, int) or not 0 <= base <= 0xFF:
        raise UserError(f"card base {base!r} is not an 8-bit port address (00H-FFH)")
    if base & 0x07:
        raise UserError(f"card base {base:02X}H ({base}) cannot be produced by the card: "
                        "A0-A2 select the latch (VI-B), so the base's low three bits must be "
                        f"zero (e.g. {base & 0xF8:02X}H or {(base & 0xF8) + 8 & 0xFF:02X}H); "
                        "J1 E1-E2 gives 98H, E1-E3 gives B8H")
    return base


def parse_card_spec(text: str, what: str = "--card") -> int:
    """A card's base from '1' / '2' (the jumper, as @ARM numbers it), 'E1-E2' / 'E1-E3',
    or a port: decimal '184', hex '0xB8' / 'B8H' / '$B8'."""
    spec = str(text).strip().upper()
    if spec in ("1", "2"):
        return JUMPER_BASES[ARM_JUMPERS[int(spec)]]
    if spec in JUMPER_BASES:
        return JUMPER_BASES[spec]
    try:
        value = parse_int(spec)
    except ValueError:
        raise UserError(f"{what} {text!r}: give 1 (J1 E1-E2, ports 98H-9FH), 2 (J1 E1-E3, "
                        "ports B8H-BFH) or a base port such as 0xB8 or B8H") from None
    try:
        return check_base(value)
    except UserError as exc:
        raise UserError(f"{what} {text!r}: {exc}") from None


class MiniMoverCard:
    """One MiniMover-5 interface card.

    ``MiniMoverCard(0x98)`` is the card as shipped (J1 E1-E2),
    ``MiniMoverCard(0xB8)`` the second arm's (E1-E3), ``MiniMoverCard.for_jumper("E1-E3")``
    likewise, and ``MiniMoverCard.parallel(port)`` the Section X configuration
    on a host parallel port.  Attach it with ``machine.io.attach(card, card.ports())``
    (``Model1.attach_card`` does this).  ``card.arm`` (or ``arm=`` here) is told
    every motor-latch write as ``arm.on_latch(motor, energised, tstate)`` and is
    asked ``arm.grip_switch_closed`` for the grip switch; without an arm the
    grip switch is the settable ``grip_switch`` attribute.
    """

    def __init__(self, base: int = JUMPER_BASES["E1-E2"], *, arm: Arm | None = None,
                 mode: str = "trs80", inverting_port: bool = False,
                 name: str | None = None, record: bool = True) -> None:
        if mode not in MODES:
            raise UserError(f"card mode {mode!r}: choose one of {', '.join(MODES)}")
        if mode == "trs80":
            check_base(base)
        elif not isinstance(base, int) or not 0 <= base <= 0xFF:
            raise UserError(f"parallel port {base!r} is not an 8-bit port address (00H-FFH)")
        self.base = base
        self.mode = mode
        self.inverting_port = inverting_port
        self.arm = arm
        self.record = record
        self.name = name or (f"MiniMover-5 card at {base:02X}H" if mode == "trs80"
                             else f"MiniMover-5/8P card on parallel port {base:02X}H")
        self.motor_latches = [ALL_OFF] * MOTOR_COUNT   # D0-D3 as last written
        self.aux_output = ALL_OFF
        self.grip_switch = False        # used when no arm is attached
        self._user_inputs = 0           # D4-D6 inputs switched to ground
        #: (tstate, motor, pattern, energised) for every motor-latch write
        self.latch_events: list[tuple[int, int, int, int]] = []
        #: (tstate, motor, pattern, energised, description) for patterns outside Table 16
        self.anomalies: list[tuple[int, int, int, int, str]] = []
        #: (tstate, value) of writes no latch takes (OUT base+7; parallel mode: see below)
        self.ignored_writes: list[tuple[int, int]] = []
        #: parallel mode: (tstate, value) of strobes whose motor number is 0 or 7
        self.unmapped_strobes: list[tuple[int, int]] = []
        self.aux_output_events: list[tuple[int, int]] = []
        self._parallel_register = 0     # parallel mode: last value on the port

    # -- construction helpers ---------------------------------------------------------
    @classmethod
    def for_jumper(cls, jumper: str, **kwargs) -> "MiniMoverCard":
        """The card with J1 at 'E1-E2' (98H) or 'E1-E3' (B8H)."""
        if jumper.upper() not in JUMPER_BASES:
            raise UserError(f"jumper J1 {jumper!r}: VI-B offers E1-E2 (98H) or E1-E3 (B8H)")
        return cls(JUMPER_BASES[jumper.upper()], **kwargs)

    @classmethod
    def for_arm(cls, arm_number: int, **kwargs) -> "MiniMoverCard":
        """Arm 1 or 2 as @ARM numbers them (VII-E): J1 E1-E2 or E1-E3."""
        if arm_number not in ARM_JUMPERS:
            raise UserError(f"arm number {arm_number!r}: choose 1 (J1 E1-E2) or 2 (J1 E1-E3)")
        return cls.for_jumper(ARM_JUMPERS[arm_number], **kwargs)

    @classmethod
    def parallel(cls, port: int, *, inverting_port: bool = False, **kwargs) -> "MiniMoverCard":
        """The Section X configuration on a host parallel port (one port, out and in)."""
        return cls(port, mode="parallel", inverting_port=inverting_port, **kwargs)

    def ports(self) -> list[int]:
        """The ports this card answers: base..base+7 (VI-B), or the one parallel port."""
        if self.mode == "parallel":
            return [self.base]
        return list(range(self.base, self.base + PORTS_PER_CARD))

    @property
    def jumper(self) -> str | None:
        """'E1-E2', 'E1-E3', or None for a rewired card / the parallel mode."""
        if self.mode != "trs80":
            return None
        for jumper, base in JUMPER_BASES.items():
            if base == self.base:
                return jumper
        return None

    # -- inputs -----------------------------------------------------------------------
    @property
    def grip_switch_closed(self) -> bool:
        if self.arm is not None:
            return bool(self.arm.grip_switch_closed)
        return bool(self.grip_switch)

    @property
    def user_inputs(self) -> int:
        """Bits 4-6 set for the auxiliary inputs (Table 4 pins 11-13) switched to ground."""
        return self._user_inputs

    @user_inputs.setter
    def user_inputs(self, bits: int) -> None:
        if not isinstance(bits, int) or bits & ~USER_INPUT_BITS:
            raise UserError(f"auxiliary inputs {bits!r}: only bits 4-6 (mask 70H) are the "
                            "user's inputs; bit 7 is the grip switch (VI-D, Table 4)")
        self._user_inputs = bits

    def set_user_input(self, bit: int, closed: bool) -> None:
        """Switch auxiliary input ``bit`` (4, 5 or 6) to ground (closed) or leave it open."""
        if bit not in (4, 5, 6):
            raise UserError(f"auxiliary input bit {bit!r}: the user's inputs are bits 4-6 "
                            "(Table 4 pins 11-13); bit 7 is the grip switch")
        if closed:
            self._user_inputs |= 1 << bit
        else:
            self._user_inputs &= ~(1 << bit)

    def aux_input_value(self) -> int:
        """What an IN from the input port returns now."""
        active = self._user_inputs | (GRIP_SWITCH_BIT if self.grip_switch_closed else 0)
        if self.mode == "parallel":
            # X-A: IC19 replaced by jumpers: no inversion, pull-ups read 1 when open.
            return 0xFF & ~active
        # VI-D: the inverting buffer: an input switched to ground reads 1.
        return UNDRIVEN_INPUT_BITS | active

    # -- outputs ------------------------------------------------------------------------
    def energised(self, motor: int) -> int:
        """VI-E: the windings of ``motor`` that are on."""
        return energised_windings(self.motor_latches[motor])

    def motor_free(self, motor: int) -> bool:
        """True when no winding is on: no torque, the motor can be back-driven."""
        return self.energised(motor) == 0

    def aux_output_pins(self) -> dict[int, int]:
        """Table 4: P8 pin -> logic level.  Pins 1,3,5,7 carry D0-D3 inverted
        (the IC15 inverter ahead of the latch), pins 2,4,6,8 the data as written."""
        pins = {}
        for bit in range(4):
            level = (self.aux_output >> bit) & 1
            pins[2 * bit + 1] = level ^ 1
            pins[2 * bit + 2] = level
        return pins

    def _latch_motor(self, motor: int, port: int, value: int, tstate: int) -> None:
        """Motor latch ``motor`` takes D0-D3 of ``value`` at ``tstate`` (``port``,
        the OUT's port, is what the bus passes: see io_writer)."""
        pattern = value & PATTERN_MASK
        self.motor_latches[motor] = pattern
        energised = _ENERGISED[pattern]
        if self.record:
            self.latch_events.append((tstate, motor, pattern, energised))
            if pattern != ALL_OFF and pattern not in _PHASES:
                self.anomalies.append((tstate, motor, pattern, energised,
                                       f"{MOTOR_NAMES[motor]}: {describe_pattern(pattern)}"))
        if self.arm is not None:
            self.arm.on_latch(motor, energised, tstate)

    # -- the I/O bus side ---------------------------------------------------------------
    def io_writer(self, port: int):
        """The callable ``(port, value, tstate)`` the I/O bus calls for an OUT to
        ``port``, resolved once when the card is attached (emu/trs80/iobus.py): a
        motor port's latch itself, so a latch write skips io_write's decoding;
        every other port, io_write."""
        offset = port - self.base
        if self.mode == "trs80" and 0 <= offset < MOTOR_COUNT:
            return partial(self._latch_motor, offset)
        return self.io_write

    def io_read(self, port: int, tstate: int) -> int:
        if self.mode == "parallel" or port - self.base == AUX_INPUT_OFFSET:
            return self.aux_input_value()
        # Only IC19 drives the data bus (on DEV7); elsewhere it floats high.
        return 0xFF

    def io_write(self, port: int, value: int, tstate: int) -> None:
        if self.mode == "parallel":
            self._parallel_write(port, value, tstate)
            return
        offset = port - self.base
        if offset < MOTOR_COUNT:
            self._latch_motor(offset, port, value, tstate)
        elif offset == AUX_OUTPUT_OFFSET:
            self.aux_output = value & PATTERN_MASK
            if self.record:
                self.aux_output_events.append((tstate, self.aux_output))
        else:
            # DEV7 only enables the input buffer; no latch takes an OUT here.
            self.ignored_writes.append((tstate, value))

    def _parallel_write(self, port: int, value: int, tstate: int) -> None:
        if self.inverting_port:
            value ^= 0xFF
        rising = value & PARALLEL_STROBE_BIT and not self._parallel_register & PARALLEL_STROBE_BIT
        self._parallel_register = value
        if not rising:
            return
        number = (value >> PARALLEL_MOTOR_SHIFT) & PARALLEL_MOTOR_MASK
        if 1 <= number <= MOTOR_COUNT:   # X-B footnote: motor 1 (001) base .. 6 (110) hand
            self._latch_motor(number - 1, port, value, tstate)
        else:
            self.unmapped_strobes.append((tstate, value))

    # -- reporting ----------------------------------------------------------------------
    def state(self) -> dict:
        """A JSON-ready summary: latches, aux output and pins, windings, grip switch."""
        return {
            "name": self.name,
            "mode": self.mode,
            "base": self.base,
            "ports": self.ports(),
            "jumper": self.jumper,
            "motor_latches": {name: self.motor_latches[i] for i, name in enumerate(MOTOR_NAMES)},
            "windings_energised": {name: self.energised(i) for i, name in enumerate(MOTOR_NAMES)},
            "aux_output": self.aux_output,
            "aux_output_pins": {str(pin): level for pin, level in self.aux_output_pins().items()},
            "grip_switch_closed": self.grip_switch_closed,
            "aux_input": self.aux_input_value(),
            "latch_writes": len(self.latch_events),
            "anomalies": [{"tstate": t, "motor": MOTOR_NAMES[m], "pattern": p,
                           "energised": e, "description": d}
                          for t, m, p, e, d in self.anomalies],
        }
