"""An independent model of the manual's Table 17 stepper driver (no CPU).

Three things, all pure Python, none of which runs the emulator:

1. :func:`dda_reference` -- the ideal coordinated-motion algorithm exactly as
   Section XI-B states it (M = the largest step count, six counters set to
   M/2, M passes of "subtract |n|; if the counter is below 0, step that motor
   and add M").  It is the yardstick the emulated driver is tested against.

2. :func:`table17_run` -- what the *bytes* of Table 17 compute: 16-bit words,
   the sign taken from bit 15 by RLCA, the negation by CPL/CPL/INC DE, the
   unsigned comparison of SBC HL,DE / JR NC, the halving of MAX by SRA H /
   RR L, the PHASE update (PHASE + DIRC) AND 7 and the phase table TABP
   (Table 16: 1,5,4,6,2,0AH,8,9).  For |n| <= 32767 it equals the reference;
   for n = -32768 (the only value whose magnitude is 8000H) it does not: see
   docs/driver.md, "SRA and 8000H".

3. A static timing model: every instruction of the driver with its
   T-states from the instruction spec (emu/z80/isa.py: the sum of each
   encoding's machine cycles, Zilog Z80 CPU User Manual UM0080)
   (:data:`LISTING`, keyed by the listing's line numbers and code-relative
   addresses), the path costs as sums over those instructions, the pass
   period as a function of CONT and of the number of motors stepping in the
   pass, and :func:`latch_schedule`, the T-state (counted from the first
   T-state of STEP) of every motor-latch write strobe.  The strobe of
   OUT (C),r is 10 T-states into that 12-T instruction (SingleStepTests
   ed_51: the cycle whose pins contain 'i').

The driver's data segment (Table 17 lines 25-35), offsets from its start:
CONT 0000", ARRAY = 0002"; relative to ARRAY: DEL +00H (6 words), SUM +0CH
(6 words), DIRC +18H and PHASE +19H interleaved (byte pairs), MAX at 0026".
"""

from __future__ import annotations

import functools
import numbers
import operator
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Sequence

from emu.common.errors import UserError
from emu.trs80.clock import CLOCK_HZ, CRYSTAL_HZ, tstates_to_ms
from emu.z80 import isa
# Table 16 (TABP, Table 17 line 162), the listing's PORT 0C8H and the card's
# ports for @ARM 1/2 (VI-B): the one set in peripherals/minimover.py.
from peripherals.minimover import ARM_PORTS as CARD_PORTS  # noqa: F401 (re-exported)
from peripherals.minimover import MOTOR_COUNT as MOTORS
from peripherals.minimover import PHASE_TABLE, PORT_AS_LISTED  # noqa: F401 (re-exported)

#: Code-relative address of TABP (Table 17 line 162) and the code length.
TABP_OFFSET = 0x00B4
CODE_LENGTH = 0x00BC
DATA_LENGTH = 0x0028
#: Data-relative offsets (Table 17 lines 26-35).
CONT_OFFSET = 0x0000
ARRAY_OFFSET = 0x0002
DEL_OFFSET = ARRAY_OFFSET + 0x00
SUM_OFFSET = ARRAY_OFFSET + 0x0C
DIRC_OFFSET = ARRAY_OFFSET + 0x18
PHASE_OFFSET = ARRAY_OFFSET + 0x19
MAX_OFFSET = 0x0026

# The manual's claim (VII-A): Delay = 1.2 + 0.03 D milliseconds.
DELAY_BASE_MS = 1.2
DELAY_PER_D_MS = 0.03
#: The OUT (C),r write strobe is this many T-states into the instruction:
#: the T3 of its I/O cycle (M1 M1 IOW = 4,4,4; SingleStepTests ed_51:
#: cycle 10 of 12 carries the 'w' and 'i' pins).
OUT_C_STROBE_OFFSET = isa.ED[0x51].io_at


# --------------------------------------------------------------------------
# 1. The ideal algorithm of Section XI-B
# --------------------------------------------------------------------------

def _check_steps(steps: Sequence[int]) -> list[int]:
    values = list(steps)
    if len(values) != MOTORS:
        raise UserError(f"steps: expected {MOTORS} step counts, got {len(values)}")
    for motor, raw in enumerate(values):
        if isinstance(raw, bool):
            raise UserError(f"steps[{motor}]: not an integer: {raw!r}")
        try:
            value = operator.index(raw)      # int, numpy integers; not floats
        except TypeError:
            raise UserError(f"steps[{motor}]: not an integer: {raw!r}") from None
        values[motor] = value
        if not -32768 <= value <= 32767:
            raise UserError(
                f"steps[{motor}]: {value} is outside the driver's 16-bit "
                "range -32768..32767")
    return values


def _sign(value: int) -> int:
    return (value > 0) - (value < 0)


def dda_reference(steps: Sequence[int]) -> list[tuple[int, ...]]:
    """The Section XI-B algorithm, literally, on unbounded integers.

    Returns one entry per pass (M passes, M = max |n|): a 6-tuple whose
    element i is +1 or -1 when motor i steps in that pass (in the direction
    of the sign of its count) and 0 when it does not.
    """
    counts = _check_steps(steps)
    magnitudes = [abs(n) for n in counts]
    largest = max(magnitudes)
    counters = [largest // 2] * MOTORS           # "Set all six counters to M/2"
    passes = []
    for _ in range(largest):                     # "Repeat ... M times"
        this_pass = [0] * MOTORS
        for motor in range(MOTORS):
            counters[motor] -= magnitudes[motor]
            if counters[motor] < 0:              # "less than 0": step, add M
                this_pass[motor] = _sign(counts[motor])
                counters[motor] += largest
        passes.append(tuple(this_pass))
    return passes


def steps_per_motor(passes: Sequence[Sequence[int]]) -> list[int]:
    """Signed sum of the steps each motor makes over a list of passes."""
    totals = [0] * MOTORS
    for this_pass in passes:
        for motor, direction in enumerate(this_pass):
            totals[motor] += direction
    return totals


# --------------------------------------------------------------------------
# 2. What the Table 17 bytes compute
# --------------------------------------------------------------------------

@dataclass
class Table17Run:
    """The outcome of one CALL STEP as the bytes compute it."""

    passes: list[tuple[int, ...]]          # per pass: -1/0/+1 per motor
    #: every latch write in order: (pass index, motor, PHASE index, value)
    latch_writes: list[tuple[int, int, int, int]]
    #: (pass index, motor) of the steps whose TABP look-up carried into H
    page_crossings: list[tuple[int, int]]
    dirc: list[int]                        # DIRC bytes left in memory
    phase: list[int]                       # PHASE bytes left in memory
    del_words: list[int]                   # DEL words left (|n| as 16 bits)
    sum_words: list[int]                   # SUM words left
    max_word: int                          # MAX left in memory
    #: per motor: did the prepare loop store a new MAX (JR NC,ST3 not taken)?
    new_max: list[bool]
    negative: list[bool]                   # per motor: RLCA set CF (bit 15)


def table17_run(steps: Sequence[int], phase_bytes: Sequence[int] = (0,) * MOTORS,
                tabp_address: int = TABP_OFFSET) -> Table17Run:
    """Model the driver's arithmetic byte for byte (16-bit, unsigned borrow).

    ``phase_bytes`` are the six PHASE bytes in the data segment before the
    call (DEFS leaves them as whatever memory held: zeros in a fresh flat
    image).  ``tabp_address`` is the absolute address of TABP; only its low
    byte matters, for the page-crossing branch at 0088' (JR NC,ST7).
    """
    counts = _check_steps(steps)
    phases = [int(p) & 0xFF for p in phase_bytes]
    if len(phases) != MOTORS:
        raise UserError(f"phase_bytes: expected {MOTORS} bytes, got {len(phases)}")
    # 1. PREPARE PARAMETERS (lines 49-79)
    max_word = 0                                  # LD HL,0 / LD (MAX),HL
    dirc, del_words, new_max, negative = [], [], [], []
    for n in counts:
        word = n & 0xFFFF                         # DE ::= DEL[I]
        is_negative = bool(word & 0x8000)         # LD A,D / RLCA: CF = bit 15
        if is_negative:                           # JR NC,ST2 not taken
            word = ((word ^ 0xFFFF) + 1) & 0xFFFF  # CPL D, CPL E, INC DE
            direction_byte = 0xFF                 # LD A,-1
        else:
            direction_byte = 0x01                 # LD A,1
        dirc.append(direction_byte)
        del_words.append(word)
        negative.append(is_negative)
        # XOR A clears CF; SBC HL,DE borrows iff MAX < DE (unsigned).
        larger = max_word < word
        new_max.append(larger)
        if larger:
            max_word = word                       # LD (MAX),DE
    # 2. GET READY (lines 84-92): SUM[I] ::= MAX SRA 1 (sign bit copied)
    halved = (max_word >> 1) | (max_word & 0x8000)
    sums = [halved] * MOTORS
    # 3. THE MAIN LOOP (lines 109-158): BC = MAX passes, unsigned.
    passes, latch_writes, crossings = [], [], []
    tabp_low = tabp_address & 0xFF
    for pass_index in range(max_word):
        this_pass = [0] * MOTORS
        for motor in range(MOTORS):
            borrow = sums[motor] < del_words[motor]      # SBC HL,DE -> CF
            value = (sums[motor] - del_words[motor]) & 0xFFFF
            if borrow:                                   # JR NC,ST8 not taken
                value = (value + max_word) & 0xFFFF      # ADD HL,DE (DE = MAX)
                index = (phases[motor] + dirc[motor]) & 0xFF & 0x07
                phases[motor] = index                    # LD (IX+PHASE),A
                if tabp_low + index > 0xFF:              # ADD A,L carries
                    crossings.append((pass_index, motor))
                latch_writes.append((pass_index, motor, index, PHASE_TABLE[index]))
                this_pass[motor] = 1 if dirc[motor] == 0x01 else -1
            sums[motor] = value                          # ST10
        passes.append(tuple(this_pass))
    return Table17Run(passes, latch_writes, crossings, dirc, phases, del_words,
                      sums, max_word, new_max, negative)


def phase_sequences(steps: Sequence[int],
                    phase_bytes: Sequence[int] = (0,) * MOTORS) -> list[list[int]]:
    """The Table 16 values each motor is sent, in order, by one call.

    Computed from the ideal passes (not from :func:`table17_run`): each step
    moves the motor's PHASE index one place along Table 16, forwards for a
    positive count, backwards for a negative one, wrapping (XI-B); the index
    starts at the PHASE byte modulo 8 (the driver's AND 7).
    """
    indices = [int(p) % 8 for p in phase_bytes]
    sent: list[list[int]] = [[] for _ in range(MOTORS)]
    for this_pass in dda_reference(steps):
        for motor, direction in enumerate(this_pass):
            if direction:
                indices[motor] = (indices[motor] + direction) % 8
                sent[motor].append(PHASE_TABLE[indices[motor]])
    return sent


# --------------------------------------------------------------------------
# 3. The static timing model
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Instruction:
    """One line of Table 17; its T-states are the instruction spec's
    (emu/z80/isa.py: the sum of the encoding's machine cycles)."""

    line: int            # the listing's line number
    addr: int            # code-relative address (the listing's ' column)
    obj: str             # object bytes as printed (relocation marks dropped)
    text: str            # the instruction as in the listing

    @property
    def length(self) -> int:
        return len(self.obj) // 2

    @functools.cached_property
    def encoding(self) -> isa.Encoding:
        enc = isa.decode(bytes.fromhex(self.obj) + bytes(4), 0).encoding
        assert enc is not None, f"line {self.line}: {self.obj} is no instruction"
        return enc

    @property
    def tstates(self) -> int:
        """T-states; for a conditional: not taken / the last time round."""
        return self.encoding.tstates

    @property
    def taken(self) -> int | None:
        """T-states when taken / repeating; None for an unconditional one."""
        return self.encoding.tstates_taken

    @property
    def cycles(self) -> str:
        """The T-states by machine cycle, e.g. ``4,4,3,5,3``."""
        return isa.cycles_text(self.encoding.cycles)


# Every instruction of Table 17; the T-states come from the instruction spec
# (emu/z80/isa.py, machine cycles per Zilog UM0080, checked against the
# SingleStepTests cycle data); M-cycle splits in docs/driver.md.
# The object bytes are the listing's (relocatable operands as printed, for
# code origin 0000' and data origin 0000").
LISTING: tuple[Instruction, ...] = (
    # 1. PREPARE PARAMETERS
    Instruction(49, 0x00, "0606", "LD B,6"),
    Instruction(50, 0x02, "210000", "LD HL,0"),
    Instruction(51, 0x05, "222600", "LD (MAX),HL"),
    Instruction(52, 0x08, "DD210200", "LD IX,ARRAY"),
    Instruction(53, 0x0C, "C5", "ST1: PUSH BC"),
    Instruction(54, 0x0D, "DD5601", "LD D,(IX+DEL+1)"),
    Instruction(55, 0x10, "DD5E00", "LD E,(IX+DEL)"),
    Instruction(56, 0x13, "7A", "LD A,D"),
    Instruction(57, 0x14, "07", "RLCA"),
    Instruction(58, 0x15, "3E01", "LD A,1"),
    Instruction(59, 0x17, "3009", "JR NC,ST2"),
    Instruction(60, 0x19, "7A", "LD A,D"),
    Instruction(61, 0x1A, "2F", "CPL"),
    Instruction(62, 0x1B, "57", "LD D,A"),
    Instruction(63, 0x1C, "7B", "LD A,E"),
    Instruction(64, 0x1D, "2F", "CPL"),
    Instruction(65, 0x1E, "5F", "LD E,A"),
    Instruction(66, 0x1F, "13", "INC DE"),
    Instruction(67, 0x20, "3EFF", "LD A,-1"),
    Instruction(68, 0x22, "DD7718", "ST2: LD (IX+DIRC),A"),
    Instruction(69, 0x25, "DD7201", "LD (IX+DEL+1),D"),
    Instruction(70, 0x28, "DD7300", "LD (IX+DEL),E"),
    Instruction(71, 0x2B, "2A2600", "LD HL,(MAX)"),
    Instruction(72, 0x2E, "AF", "XOR A"),
    Instruction(73, 0x2F, "ED52", "SBC HL,DE"),
    Instruction(74, 0x31, "3004", "JR NC,ST3"),
    Instruction(75, 0x33, "ED532600", "LD (MAX),DE"),
    Instruction(76, 0x37, "DD23", "ST3: INC IX"),
    Instruction(77, 0x39, "DD23", "INC IX"),
    Instruction(78, 0x3B, "C1", "POP BC"),
    Instruction(79, 0x3C, "10CE", "DJNZ ST1"),
    # 2. GET READY FOR THE MAIN LOOP
    Instruction(84, 0x3E, "0606", "LD B,6"),
    Instruction(85, 0x40, "2A2600", "LD HL,(MAX)"),
    Instruction(86, 0x43, "CB2C", "SRA H"),
    Instruction(87, 0x45, "CB1D", "RR L"),
    Instruction(88, 0x47, "DD2B", "ST4: DEC IX"),
    Instruction(89, 0x49, "DD2B", "DEC IX"),
    Instruction(90, 0x4B, "DD740D", "LD (IX+SUM+1),H"),
    Instruction(91, 0x4E, "DD750C", "LD (IX+SUM),L"),
    Instruction(92, 0x51, "10F4", "DJNZ ST4"),
    # 3. THE MAIN LOOP
    Instruction(109, 0x53, "ED4B2600", "LD BC,(MAX)"),
    Instruction(110, 0x57, "78", "ST5: LD A,B"),
    Instruction(111, 0x58, "B1", "OR C"),
    Instruction(112, 0x59, "C8", "RET Z"),
    Instruction(113, 0x5A, "C5", "PUSH BC"),
    Instruction(114, 0x5B, "0606", "LD B,6"),
    Instruction(115, 0x5D, "DD210200", "LD IX,ARRAY"),
    Instruction(116, 0x61, "DD660D", "ST6: LD H,(IX+SUM+1)"),
    Instruction(117, 0x64, "DD6E0C", "LD L,(IX+SUM)"),
    Instruction(118, 0x67, "DD5601", "LD D,(IX+DEL+1)"),
    Instruction(119, 0x6A, "DD5E00", "LD E,(IX+DEL)"),
    Instruction(120, 0x6D, "AF", "XOR A"),
    Instruction(121, 0x6E, "ED52", "SBC HL,DE"),
    Instruction(122, 0x70, "3023", "JR NC,ST8"),
    Instruction(123, 0x72, "ED5B2600", "LD DE,(MAX)"),
    Instruction(124, 0x76, "19", "ADD HL,DE"),
    Instruction(125, 0x77, "DD7E19", "LD A,(IX+PHASE)"),
    Instruction(126, 0x7A, "DD8618", "ADD A,(IX+DIRC)"),
    Instruction(127, 0x7D, "E607", "AND 7"),
    Instruction(128, 0x7F, "DD7719", "LD (IX+PHASE),A"),
    Instruction(129, 0x82, "E5", "PUSH HL"),
    Instruction(130, 0x83, "21B400", "LD HL,TABP"),
    Instruction(131, 0x86, "85", "ADD A,L"),
    Instruction(132, 0x87, "6F", "LD L,A"),
    Instruction(133, 0x88, "3001", "JR NC,ST7"),
    Instruction(134, 0x8A, "24", "INC H"),
    Instruction(135, 0x8B, "56", "ST7: LD D,(HL)"),
    Instruction(136, 0x8C, "E1", "POP HL"),
    Instruction(137, 0x8D, "3ECE", "LD A,PORT+6"),
    Instruction(138, 0x8F, "90", "SUB B"),
    Instruction(139, 0x90, "4F", "LD C,A"),
    Instruction(140, 0x91, "ED51", "OUT (C),D"),
    Instruction(141, 0x93, "1806", "JR ST10"),
    Instruction(142, 0x95, "C5", "ST8: PUSH BC"),
    Instruction(143, 0x96, "0601", "LD B,1"),
    Instruction(144, 0x98, "10FE", "ST9: DJNZ ST9"),
    Instruction(145, 0x9A, "C1", "POP BC"),
    Instruction(146, 0x9B, "DD740D", "ST10: LD (IX+SUM+1),H"),
    Instruction(147, 0x9E, "DD750C", "LD (IX+SUM),L"),
    Instruction(148, 0xA1, "DD23", "INC IX"),
    Instruction(149, 0xA3, "DD23", "INC IX"),
    Instruction(150, 0xA5, "10BA", "DJNZ ST6"),
    Instruction(151, 0xA7, "ED4B0000", "LD BC,(CONT)"),
    Instruction(152, 0xAB, "0B", "ST11: DEC BC"),
    Instruction(153, 0xAC, "78", "LD A,B"),
    Instruction(154, 0xAD, "B1", "OR C"),
    Instruction(155, 0xAE, "20FB", "JR NZ,ST11"),
    Instruction(156, 0xB0, "C1", "POP BC"),
    Instruction(157, 0xB1, "0B", "DEC BC"),
    Instruction(158, 0xB2, "18A3", "JR ST5"),
)

#: The listing's labels, code-relative (Table 17).
LABELS = {"STEP": 0x00, "ST1": 0x0C, "ST2": 0x22, "ST3": 0x37, "ST4": 0x47,
          "ST5": 0x57, "ST6": 0x61, "ST7": 0x8B, "ST8": 0x95, "ST9": 0x98,
          "ST10": 0x9B, "ST11": 0xAB, "TABP": 0xB4}

_BY_ADDR = {instr.addr: instr for instr in LISTING}


def instruction_at(addr: int) -> Instruction:
    """The listing's instruction at a code-relative address."""
    return _BY_ADDR[addr]


@dataclass(frozen=True)
class Block:
    """A straight run of instructions [start, end) with no branch inside."""

    name: str
    start: int
    end: int
    lines: str        # the listing lines it covers, for the reader

    @property
    def instructions(self) -> list[Instruction]:
        return [i for i in LISTING if self.start <= i.addr < self.end]

    @functools.cached_property
    def tstates(self) -> int:
        # A constant of the listing, summed once: latch_schedule asks for it
        # for every motor slot of every pass.
        return sum(i.tstates for i in self.instructions)


# Straight-line blocks between the branches; every conditional branch is
# costed separately (taken / not taken) by the path functions below.
BLOCKS = {b.name: b for b in (
    Block("prep_entry", 0x00, 0x0C, "49-52"),        # LD B,6 .. LD IX,ARRAY
    Block("prep_load", 0x0C, 0x17, "53-58"),         # ST1 .. LD A,1
    Block("prep_negate", 0x19, 0x22, "60-67"),       # DE ::= -DE, A ::= -1
    Block("prep_store", 0x22, 0x31, "68-73"),        # ST2 .. SBC HL,DE
    Block("prep_new_max", 0x33, 0x37, "75"),         # LD (MAX),DE
    Block("prep_next", 0x37, 0x3C, "76-78"),         # ST3 .. POP BC
    Block("halve", 0x3E, 0x47, "84-87"),             # LD B,6 .. RR L
    Block("sum_init", 0x47, 0x51, "88-91"),          # ST4 .. LD (IX+SUM),L
    Block("loop_entry", 0x53, 0x57, "109"),          # LD BC,(MAX)
    Block("pass_test", 0x57, 0x59, "110-111"),       # ST5: LD A,B / OR C
    Block("pass_setup", 0x5A, 0x61, "113-115"),      # PUSH BC .. LD IX,ARRAY
    Block("motor_head", 0x61, 0x70, "116-121"),      # ST6 .. SBC HL,DE
    Block("step_update", 0x72, 0x88, "123-132"),     # LD DE,(MAX) .. LD L,A
    Block("page_carry", 0x8A, 0x8B, "134"),          # INC H
    Block("step_to_out", 0x8B, 0x91, "135-139"),     # ST7 .. LD C,A
    Block("out", 0x91, 0x93, "140"),                 # OUT (C),D
    Block("idle_head", 0x95, 0x98, "142-143"),       # ST8: PUSH BC / LD B,1
    Block("idle_tail", 0x9A, 0x9B, "145"),           # POP BC
    Block("motor_tail", 0x9B, 0xA5, "146-149"),      # ST10 .. INC IX
    Block("delay_entry", 0xA7, 0xAB, "151"),         # LD BC,(CONT)
    Block("delay_body", 0xAB, 0xAE, "152-154"),      # ST11: DEC BC / LD A,B / OR C
    Block("pass_tail", 0xB0, 0xB4, "156-158"),       # POP BC / DEC BC / JR ST5
)}


def _t(name: str) -> int:
    return BLOCKS[name].tstates


def _taken(addr: int) -> int:
    taken = instruction_at(addr).taken
    assert taken is not None, f"{addr:04X}' is not a conditional instruction"
    return taken


def _not_taken(addr: int) -> int:
    return instruction_at(addr).tstates


JR_NC_ST2, JR_NC_ST3, DJNZ_ST1, DJNZ_ST4 = 0x17, 0x31, 0x3C, 0x51
RET_Z, JR_NC_ST8, JR_NC_ST7, JR_ST10 = 0x59, 0x70, 0x88, 0x93
DJNZ_ST9, DJNZ_ST6, JR_NZ_ST11 = 0x98, 0xA5, 0xAE


def stepping_path_tstates(page_crossing: bool = False) -> int:
    """JR NC,ST8 (not taken) up to ST10 for a motor that steps.

    199 T without a page crossing in the TABP look-up (JR NC,ST7 taken,
    12 T), 198 T with one (JR NC,ST7 not taken 7 T + INC H 4 T = 11 T).
    """
    lookup = (_not_taken(JR_NC_ST7) + _t("page_carry") if page_crossing
              else _taken(JR_NC_ST7))
    return (_not_taken(JR_NC_ST8) + _t("step_update") + lookup
            + _t("step_to_out") + _t("out") + instruction_at(JR_ST10).tstates)


def idle_path_tstates() -> int:
    """JR NC,ST8 (taken) up to ST10 for a motor that does not step: 48 T.

    The listing calls it "IDEL FOR EQUAL TIME", but DJNZ with B = 1 falls
    through at once (8 T): 12 + 11 + 7 + 8 + 10 = 48 T against 199 T.
    """
    return (_taken(JR_NC_ST8) + _t("idle_head") + _not_taken(DJNZ_ST9)
            + _t("idle_tail"))


def step_extra_tstates(page_crossing: bool = False) -> int:
    """What one stepping motor adds to a pass over an idle one: 151 T."""
    return stepping_path_tstates(page_crossing) - idle_path_tstates()


def delay_loop_iterations(cont: int) -> int:
    """ST11 runs CONT times; CONT = 0 runs 65536 times (DEC BC before the test)."""
    check_cont(cont)
    return cont if cont else 0x10000


def delay_loop_tstates(cont: int) -> int:
    """LD BC,(CONT) and the ST11 loop: 20 + 26 K - 5 T for K iterations."""
    iterations = delay_loop_iterations(cont)
    per_iteration = _t("delay_body") + _taken(JR_NZ_ST11)          # 26 T
    return (_t("delay_entry") + iterations * per_iteration
            - _taken(JR_NZ_ST11) + _not_taken(JR_NZ_ST11))


def motor_slot_tstates(steps: bool, last: bool, page_crossing: bool = False) -> int:
    """One motor's share of a pass: ST6 up to and including DJNZ ST6."""
    path = stepping_path_tstates(page_crossing) if steps else idle_path_tstates()
    djnz = _not_taken(DJNZ_ST6) if last else _taken(DJNZ_ST6)
    return _t("motor_head") + path + _t("motor_tail") + djnz


def pass_header_tstates() -> int:
    """ST5 to ST6 on a pass that runs: LD A,B / OR C / RET Z / PUSH BC /
    LD B,6 / LD IX,ARRAY = 4 + 4 + 5 + 11 + 7 + 14 = 45 T."""
    return _t("pass_test") + _not_taken(RET_Z) + _t("pass_setup")


def pass_tstates(cont: int, motors_stepping: int, page_crossings: int = 0) -> int:
    """The length of one pass, ST5 to ST5, in T-states.

    = 1367 + 151 s + 26 K - c for s motors stepping in the pass, K delay
    iterations (K = CONT, or 65536 for CONT = 0) and c of those steps whose
    TABP look-up crosses a page.  This is the dominant motor's step period
    when every pass has the same s.
    """
    if not 0 <= motors_stepping <= MOTORS:
        raise UserError(f"motors_stepping: {motors_stepping} is not 0..{MOTORS}")
    if not 0 <= page_crossings <= motors_stepping:
        raise UserError(f"page_crossings: {page_crossings} is not 0..{motors_stepping}")
    slots = sum(motor_slot_tstates(False, last=(m == MOTORS - 1))
                for m in range(MOTORS))
    crossing_saving = stepping_path_tstates(False) - stepping_path_tstates(True)
    return (pass_header_tstates() + slots
            + motors_stepping * step_extra_tstates()
            - page_crossings * crossing_saving
            + delay_loop_tstates(cont) + _t("pass_tail"))


def pass_fixed_tstates() -> int:
    """The part of a pass that depends on neither CONT nor the steps: 1367 T
    (pass_tstates with s = 0, less the 26 T per delay iteration)."""
    return pass_tstates(1, 0) - delay_iteration_tstates()


def delay_iteration_tstates() -> int:
    """One turn of the ST11 delay loop: DEC BC 6 + LD A,B 4 + OR C 4 +
    JR NZ 12 = 26 T."""
    return _t("delay_body") + _taken(JR_NZ_ST11)


def step_period_ms(cont: int, motors_stepping: int = 1) -> float:
    """The pass period in milliseconds at the Model I clock (CLOCK_HZ)."""
    return tstates_to_ms(pass_tstates(cont, motors_stepping))


def manual_delay_ms(delay: float) -> float:
    """VII-A: Delay = 1.2 + 0.03 D milliseconds."""
    return DELAY_BASE_MS + DELAY_PER_D_MS * delay


@functools.lru_cache(maxsize=None)
def max_delay(motors_stepping: int = 1) -> int:
    """The largest D that :func:`cont_for_delay` maps to CONT <= 65535 (a
    constant per ``motors_stepping``, computed once: every @STEP checks D with it)."""
    delay = 0
    step = 1 << 15
    while step:
        if _ideal_cont(delay + step, motors_stepping) <= 0xFFFF:
            delay += step
        step >>= 1
    return delay


def _ideal_cont(delay: int, motors_stepping: int) -> int:
    # Exact rationals: (1.2 + 0.03 D) ms x 10644500/6 Hz = 21289 (40 + D) / 400 T.
    # An exact tie (D = 4360 and 25160 for one motor) goes to the larger CONT,
    # the longer period; asm/armbasic.asm GETCNT computes the same integer.
    target = (Fraction(12, 10) + Fraction(3, 100) * delay) / 1000 * Fraction(CRYSTAL_HZ, 6)
    fixed = pass_tstates(1, motors_stepping) - delay_iteration_tstates()
    value = (target - fixed) / delay_iteration_tstates() + Fraction(1, 2)
    return value.numerator // value.denominator


def cont_for_delay(delay: int, motors_stepping: int = 1) -> int:
    """The D -> CONT rule: the CONT whose pass period is nearest 1.2 + 0.03 D ms.

    CONT = round((T(D) - F_s) / 26), T(D) = (1.2 + 0.03 D) ms x CLOCK_HZ,
    F_s = 1367 + 151 s (s = motors stepping per pass, 1 for the manual's
    single dominant motor).  For s = 1: CONT = round(23.496 + 2.04702 D);
    the period then differs from the manual's by at most 13 T (half a delay
    iteration, 7.3 us).  The manual does not print ARMBASIC's rule; this one
    is derived from the T-states of Table 17 (docs/driver.md).
    """
    if not isinstance(delay, int) or isinstance(delay, bool):
        raise UserError(f"D: not an integer: {delay!r}")
    if not 1 <= motors_stepping <= MOTORS:
        raise UserError(f"motors_stepping: {motors_stepping} is not 1..{MOTORS}")
    cont = _ideal_cont(delay, motors_stepping)
    if not 1 <= cont <= 0xFFFF:
        raise UserError(
            f"D: {delay} needs CONT = {cont}, outside the driver's 1..65535 "
            f"(D must be 0..{max_delay(motors_stepping)})")
    return cont


#: CONT is a 16-bit word counted down by ST11's DEC BC: 0 means 65536 turns.
CONT_MIN, CONT_MAX = 0, 0xFFFF


def check_cont(value, name: str = "CONT") -> int:
    """One CONT word as the driver takes it; ``name`` is what the caller calls it."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise UserError(f"{name}: not an integer: {value!r}")
    value = int(value)
    if not CONT_MIN <= value <= CONT_MAX:
        raise UserError(f"{name}: {value} is outside the driver's {CONT_MIN}..{CONT_MAX} "
                        "(a 16-bit delay count; 0 means 65536 turns)")
    return value


def prepare_tstates(run: Table17Run) -> int:
    """STEP up to ST5 (sections 1 and 2 and LD BC,(MAX)), for one call."""
    total = _t("prep_entry")
    for motor in range(MOTORS):
        total += _t("prep_load")
        if run.negative[motor]:
            total += _not_taken(JR_NC_ST2) + _t("prep_negate")
        else:
            total += _taken(JR_NC_ST2)
        total += _t("prep_store")
        if run.new_max[motor]:
            total += _not_taken(JR_NC_ST3) + _t("prep_new_max")
        else:
            total += _taken(JR_NC_ST3)
        total += _t("prep_next")
        total += _not_taken(DJNZ_ST1) if motor == MOTORS - 1 else _taken(DJNZ_ST1)
    total += _t("halve")
    total += MOTORS * _t("sum_init") + (MOTORS - 1) * _taken(DJNZ_ST4) + _not_taken(DJNZ_ST4)
    total += _t("loop_entry")
    return total


def final_test_tstates() -> int:
    """The last ST5 test, LD A,B / OR C / RET Z taken: 4 + 4 + 11 = 19 T."""
    return _t("pass_test") + _taken(RET_Z)


def out_strobe_offset_in_slot(page_crossing: bool = False) -> int:
    """T-states from ST6 to the write strobe of OUT (C),D for a stepping
    motor: 270 (269 after a page crossing) + 10 = 280 (279)."""
    lookup = (_not_taken(JR_NC_ST7) + _t("page_carry") if page_crossing
              else _taken(JR_NC_ST7))
    return (_t("motor_head") + _not_taken(JR_NC_ST8) + _t("step_update") + lookup
            + _t("step_to_out") + OUT_C_STROBE_OFFSET)


@dataclass
class LatchEvent:
    tstate: int       # from the first T-state of STEP to the write strobe
    motor: int        # 0..5 (base .. hand, VII-A J1..J6)
    port: int         # the port the OUT (C),D addresses (A0-A7)
    value: int        # the Table 16 pattern written
    pass_index: int   # 0-based pass


@dataclass
class Schedule:
    events: list[LatchEvent] = field(default_factory=list)
    #: T-states from the first T-state of STEP to the end of its RET Z
    total_tstates: int = 0
    run: Table17Run | None = None


def latch_schedule(steps: Sequence[int], cont: int, *,
                   phase_bytes: Sequence[int] = (0,) * MOTORS,
                   code_address: int = 0x0000,
                   port: int = PORT_AS_LISTED) -> Schedule:
    """Every motor-latch write of one CALL STEP with its T-state, statically.

    ``code_address`` is where the code is loaded (TABP = code_address + B4H
    decides the page crossings); ``port`` is the assembled PORT value.
    Times count from the first T-state of the instruction at STEP.
    """
    check_cont(cont)
    if not 0 <= code_address <= 0x10000 - CODE_LENGTH:
        raise UserError(f"code_address: {code_address:#x} does not leave room "
                        f"for the {CODE_LENGTH}-byte code")
    run = table17_run(steps, phase_bytes, tabp_address=code_address + TABP_OFFSET)
    crossing = set(run.page_crossings)
    writes = iter(run.latch_writes)
    now = prepare_tstates(run)
    events = []
    # The same few sums on every pass (a 32767-step call has 32767 passes):
    # each worked out once from the instruction spec, by the functions above.
    header = pass_header_tstates()
    tail = delay_loop_tstates(cont) + _t("pass_tail")
    strobe = {crossed: out_strobe_offset_in_slot(crossed) for crossed in (False, True)}
    stepping_slot = {(last, crossed): motor_slot_tstates(True, last, crossed)
                     for last in (False, True) for crossed in (False, True)}
    idle_slot = {last: motor_slot_tstates(False, last) for last in (False, True)}
    for pass_index, this_pass in enumerate(run.passes):
        now += header
        for motor in range(MOTORS):
            last = motor == MOTORS - 1
            if this_pass[motor]:
                crossed = (pass_index, motor) in crossing
                _, written_motor, _, value = next(writes)
                assert written_motor == motor
                events.append(LatchEvent(now + strobe[crossed],
                                         motor, (port + motor) & 0xFF, value,
                                         pass_index))
                now += stepping_slot[last, crossed]
            else:
                now += idle_slot[last]
        now += tail
    now += final_test_tstates()                # the final ST5 test and RET Z
    return Schedule(events, now, run)


# --------------------------------------------------------------------------
# Helpers for `mm5 timing` and docs/timing.md (issue 6, item 8)
# --------------------------------------------------------------------------

def equal_steps_vector(motors_stepping: int, steps: int) -> list[int]:
    """A step vector in which ``motors_stepping`` motors (0, 1, ...) make the
    same number of steps, so exactly that many step on every pass."""
    if not 1 <= motors_stepping <= MOTORS:
        raise UserError(f"motors_stepping: {motors_stepping} is not 1..{MOTORS}")
    return [steps] * motors_stepping + [0] * (MOTORS - motors_stepping)


def step_intervals(tstates) -> list[int]:
    """T-states between consecutive steps of one motor, from their T-states in
    order (the one step-interval function: the static schedule, the @STEP
    runner's latch writes and the arm's step events all go through it)."""
    times = [int(t) for t in tstates]
    return [b - a for a, b in zip(times, times[1:])]


def motor_tstates(events: Sequence[LatchEvent], motor: int) -> list[int]:
    """The T-states of one motor's latch writes in a static schedule."""
    return [e.tstate for e in events if e.motor == motor]


def cont_rule(motors_stepping: int = 1) -> tuple[float, float]:
    """(a, b) of the D -> CONT rule written as CONT = round(a + b D), computed
    from the model: a = (1.2 ms x CLOCK_HZ - F_s) / 26, b = 0.03 ms x
    CLOCK_HZ / 26, F_s = 1367 + 151 s (:func:`cont_for_delay`).  For s = 1:
    a = 23.496, b = 2.04702."""
    per_turn = delay_iteration_tstates()
    fixed = pass_tstates(1, motors_stepping) - per_turn
    return ((DELAY_BASE_MS / 1000.0 * CLOCK_HZ - fixed) / per_turn,
            DELAY_PER_D_MS / 1000.0 * CLOCK_HZ / per_turn)


def cont_rule_text(motors_stepping: int = 1) -> str:
    """'CONT = round(23.496 + 2.04702 D)', from :func:`cont_rule`."""
    a, b = cont_rule(motors_stepping)
    return f"CONT = round({a:.3f} + {b:.5f} D)"


@dataclass(frozen=True)
class PredictedPeriod:
    delay: int | None          # ARMBASIC D (None when CONT was given)
    cont: int
    motors_stepping: int
    tstates: int               # T_pass = 1367 + 151 s + 26 K
    ms: float
    manual_ms: float | None    # 1.2 + 0.03 D (VII-A), None without D
    steps_per_second: float


def predicted_period(cont: int, motors_stepping: int,
                     delay: int | None = None) -> PredictedPeriod:
    """The static model's pass period, beside the manual's claim."""
    tstates = pass_tstates(cont, motors_stepping)
    ms = tstates_to_ms(tstates)
    return PredictedPeriod(delay, cont, motors_stepping, tstates, ms,
                           None if delay is None else manual_delay_ms(delay),
                           1000.0 / ms)


def timing_table(delays: Sequence[int],
                 motor_counts: Sequence[int] = range(1, MOTORS + 1)) -> list[PredictedPeriod]:
    """Predicted periods for a sweep of D (CONT by :func:`cont_for_delay`)."""
    return [predicted_period(cont_for_delay(d), s, d)
            for d in delays for s in motor_counts]


def linear_fit(xs: Sequence[float], ys: Sequence[float]) -> tuple[float, float]:
    """Least-squares line y = intercept + slope x (no numpy needed)."""
    if len(xs) != len(ys) or len(xs) < 2:
        raise ValueError("linear_fit needs two or more (x, y) pairs")
    n = len(xs)
    mean_x = sum(xs) / n
    mean_y = sum(ys) / n
    sxx = sum((x - mean_x) ** 2 for x in xs)
    if sxx == 0:
        raise ValueError("linear_fit needs at least two different x values")
    slope = sum((x - mean_x) * (y - mean_y) for x, y in zip(xs, ys)) / sxx
    return mean_y - slope * mean_x, slope


# The figures of the static model (Figure 29 from the schedule, the period
# against D) are drawn by emu.minimover.step_analysis, beside the measured ones.
