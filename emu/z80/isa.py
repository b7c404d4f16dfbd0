"""The Z-80 instruction set: one declarative table, built by pattern.

Every encoding -- documented and undocumented -- is generated once, from the
x/y/z/p/q fields of the opcode byte (Zilog UM0080 opcode map; the field
decomposition is the usual one: x = bits 7-6, y = bits 5-3, z = bits 2-0,
p = y >> 1, q = y & 1).  The assembler (tools/assemble.py) and the
disassembler (emu/z80/disasm.py) are both driven by this table, so the two
cannot disagree.  T-states are checked against the SingleStepTests data in
tests/z80/test_isa_timing.py.

An :class:`Encoding` names its bytes (``prefix`` + ``opcode``, with the index
displacement of a DD CB / FD CB instruction between them), its Zilog mnemonic,
its operand kinds and its T-states.

Operand kinds (strings):
  a register or condition, written as Zilog writes it: ``A``, ``(HL)``, ``NZ``,
  ``AF'``, ``(C)``, ``IXH`` ...    (the register C and the condition C are
  both ``C``; the mnemonic tells them apart)
  ``#v``      a fixed number that is part of the opcode (``BIT 3``, ``IM 1``,
              ``RST 38H``, ``OUT (C),0``)
  ``n``       8-bit immediate            ``nn``   16-bit immediate
  ``(n)``     8-bit port address         ``(nn)`` 16-bit memory address
  ``e``       relative jump target (one signed byte, PC-relative)
  ``(IX+d)`` / ``(IY+d)``  indexed, one signed displacement byte

The canonical text of an instruction is upper case, ``MNEMONIC OP1,OP2`` with
no space after the comma, numbers in hex with an ``H`` suffix (a leading 0
when the first digit is a letter), a relative jump's operand as its target
address, and displacements signed: ``LD (IX+12H),A``, ``JR NZ,0105H``.

Undocumented encodings that duplicate a canonical one (the ED mirrors of NEG,
RETN, IM, ``LD (nn),HL``; the DD CB BIT mirrors) and the encodings that do
nothing special (ED "NOPs"; a DD/FD prefix in front of an opcode that does not
use HL) have no text of their own that would assemble back to them, so their
``text`` is the ``DEFB`` of their bytes, and ``Decoded.note`` names what they
do.
"""

from __future__ import annotations

from dataclasses import dataclass, field

# Register and field tables, indexed by the opcode fields (UM0080 conventions).
R = ("B", "C", "D", "E", "H", "L", "(HL)", "A")
RP = ("BC", "DE", "HL", "SP")
RP2 = ("BC", "DE", "HL", "AF")
CC = ("NZ", "Z", "NC", "C", "PO", "PE", "P", "M")
# (mnemonic, takes an explicit A operand) for the eight ALU operations.
ALU = (("ADD", True), ("ADC", True), ("SUB", False), ("SBC", True),
       ("AND", False), ("XOR", False), ("OR", False), ("CP", False))
ROT = ("RLC", "RRC", "RL", "RR", "SLA", "SRA", "SLL", "SRL")
ACC_OPS = ("RLCA", "RRCA", "RLA", "RRA", "DAA", "CPL", "SCF", "CCF")
BLOCK = {  # (y, z) -> mnemonic, for ED x=2
    (4, 0): "LDI", (4, 1): "CPI", (4, 2): "INI", (4, 3): "OUTI",
    (5, 0): "LDD", (5, 1): "CPD", (5, 2): "IND", (5, 3): "OUTD",
    (6, 0): "LDIR", (6, 1): "CPIR", (6, 2): "INIR", (6, 3): "OTIR",
    (7, 0): "LDDR", (7, 1): "CPDR", (7, 2): "INDR", (7, 3): "OTDR",
}

PREFIX_CB = 0xCB
PREFIX_ED = 0xED
PREFIX_IX = 0xDD
PREFIX_IY = 0xFD
INDEX_PREFIXES = {PREFIX_IX: "IX", PREFIX_IY: "IY"}

# Bytes each variable operand kind occupies.
FIELD_SIZE = {"n": 1, "(n)": 1, "e": 1, "nn": 2, "(nn)": 2, "(IX+d)": 1, "(IY+d)": 1}

# --------------------------------------------------------------------------
# Machine cycles: what an instruction does on the bus, T-state by T-state.
#
# Every encoding carries its list of machine cycles (Zilog UM0080, "Instruction
# set" tables, M-cycles and T-states per M-cycle; the SingleStepTests `cycles`
# arrays, which sample the bus once per T-state, decide where the sources
# differ).  An instruction's T-states are the sum of its cycles: nothing else
# in the project states a T-state count of an instruction.
#
#   kind  what                         T   bus (as the SingleStepTests sample it)
#   M1    opcode fetch                 4   T1 PC; T2 PC /MREQ /RD; T3 I:R refresh,
#                                          opcode on D; T4 I:R.  /M1 in T1-T2,
#                                          /RFSH in T3-T4 (not in the test data)
#   OD    operand read at PC+k         3   T1 addr; T2 addr /MREQ /RD; T3 data on D
#   MR    memory data read             3   as OD, at the address the instruction uses
#   MW    memory write                 3   T1 addr; T2 addr, data, /MREQ /WR; T3
#   IOR   input from a port            4   T1, T2 port; T3 /IORQ /RD; T4 data on D
#   IOW   output to a port             4   T1, T2 port; T3 data, /IORQ /WR; T4
#   INT   internal operation           n   the last address stays on the bus
#   INTA  interrupt acknowledge M1     6   T1-T2 PC with /M1; two wait states, the
#                                          last with /IORQ and the byte the device
#                                          puts on D; T3-T4 refresh (our model: no
#                                          test data covers interrupts)
#
# A cycle longer than its kind's base length ("M1:5", "MR:4") is the base
# cycle followed by internal T-states at the same address (Zilog's 5-T M1 of
# PUSH, the 4-T read of INC (HL)).  `bus` says what the cycle puts on the
# address bus ("PC+1", "HL", "SP-1", "IX+d", "BC" ...), for the reader.

#: Base length of each machine cycle kind, in T-states.
MCYCLE_BASE = {"M1": 4, "OD": 3, "MR": 3, "MW": 3, "IOR": 4, "IOW": 4, "INT": 1, "INTA": 6}
#: T-state of the I/O cycle that carries /IORQ (T3), counted from its T1.
IO_STROBE_T = 2


@dataclass(frozen=True)
class MCycle:
    """One machine cycle: its kind, its length in T-states, its address."""

    kind: str          # M1 OD MR MW IOR IOW INT INTA (table above)
    tstates: int
    bus: str = ""      # what it puts on the address bus (documentation)

    def __str__(self) -> str:
        text = self.kind if self.tstates == MCYCLE_BASE[self.kind] and self.kind != "INT" \
            else f"{self.kind}:{self.tstates}"
        return text + (f"@{self.bus}" if self.bus else "")


def mcycles(text: str) -> tuple:
    """Parse ``"M1 OD MR:4@HL MW@HL"`` into MCycles: KIND[:T][@bus] each,
    T defaulting to the kind's base length (INT must give it)."""
    out = []
    for token in text.split():
        bus = ""
        if "@" in token:
            token, bus = token.split("@", 1)
        kind, _, length = token.partition(":")
        if kind not in MCYCLE_BASE or (kind == "INT" and not length):
            raise ValueError(f"bad machine cycle {token!r}")
        n = int(length) if length else MCYCLE_BASE[kind]
        if n < MCYCLE_BASE[kind]:
            raise ValueError(f"{token!r} is shorter than a {kind} cycle")
        out.append(MCycle(kind, n, bus))
    return tuple(out)


def cycles_tstates(cycles) -> int:
    return sum(c.tstates for c in cycles)


def cycles_text(cycles) -> str:
    """``4,3,5``: the T-states by machine cycle, as Zilog prints them."""
    return ",".join(str(c.tstates) for c in cycles)


def io_offset(cycles) -> int | None:
    """T-state offset, from the instruction's first T-state, of the strobe of
    its I/O cycle (SingleStepTests: the cycle whose pins contain 'i')."""
    t = 0
    for c in cycles:
        if c.kind in ("IOR", "IOW"):
            return t + IO_STROBE_T
        t += c.tstates
    return None


#: Machine cycles of the interrupt responses (Zilog UM0080, "Interrupt
#: Response"): NMI 11 T = 5,3,3 (the opcode fetched is ignored, PC pushed);
#: IM 1 13 T = 7,3,3 (INTA with its two wait states, one internal T, push);
#: IM 2 19 T = 7,3,3,3,3 (push, then the vector read); IM 0 runs the byte on
#: the data bus with its M1 replaced by INTA (2 T longer).  HALT repeats M1s.
INTERRUPT_CYCLES = {
    "nmi": mcycles("M1:5@PC MW@SP-1 MW@SP-2"),
    "im1": mcycles("INTA:7@PC MW@SP-1 MW@SP-2"),
    "im2": mcycles("INTA:7@PC MW@SP-1 MW@SP-2 MR@I:data MR@I:data+1"),
    "halt": mcycles("M1@PC"),
}
#: IM 0: T-states the INTA adds to the M1 of the instruction on the data bus.
IM0_EXTRA_TSTATES = MCYCLE_BASE["INTA"] - MCYCLE_BASE["M1"]


# --------------------------------------------------------------------------
# Control flow: where execution goes after an instruction (Encoding.flow).
#
#   kind                  instructions (UM0080)        goes to
#   next                  everything else              the next instruction
#   jump                  JP nn, JR e                  a literal target
#   jump indirect         JP (HL), JP (IX), JP (IY)    a register's value
#   branch                JP cc,nn, JR cc,e, DJNZ e    a literal target, or next
#   call                  CALL nn, RST p               a literal target, return address pushed
#   conditional call      CALL cc,nn                   as CALL when cc holds, or next
#   return                RET, RETI, RETN              the address popped
#   conditional return    RET cc                       as RET when cc holds, or next
#   repeat                LDIR CPIR INIR OTIR          itself again (PC - 2), or next
#                         LDDR CPDR INDR OTDR
#   halt                  HALT                         itself, M1 after M1, until an interrupt
#
# Derived from the mnemonic and the operand kinds (_flow), so every
# encoding, its DD/FD forms and the mirrors included, carries one.

FLOW_NEXT = "next"
FLOW_JUMP = "jump"
FLOW_JUMP_INDIRECT = "jump indirect"
FLOW_BRANCH = "branch"
FLOW_CALL = "call"
FLOW_CALL_CONDITIONAL = "conditional call"
FLOW_RETURN = "return"
FLOW_RETURN_CONDITIONAL = "conditional return"
FLOW_REPEAT = "repeat"
FLOW_HALT = "halt"
FLOWS = (FLOW_NEXT, FLOW_JUMP, FLOW_JUMP_INDIRECT, FLOW_BRANCH, FLOW_CALL, FLOW_CALL_CONDITIONAL,
         FLOW_RETURN, FLOW_RETURN_CONDITIONAL, FLOW_REPEAT, FLOW_HALT)
#: The flows whose other way is the next instruction (a condition, a repeat).
CONDITIONAL_FLOWS = frozenset((FLOW_BRANCH, FLOW_CALL_CONDITIONAL, FLOW_RETURN_CONDITIONAL, FLOW_REPEAT))
#: The flows that go to a target the instruction's bytes give (nn, e, RST's p).
LITERAL_TARGET_FLOWS = frozenset((FLOW_JUMP, FLOW_BRANCH, FLOW_CALL, FLOW_CALL_CONDITIONAL))


def _flow(mnemonic: str, operands: tuple, repeats: bool) -> str:
    """The control-flow kind of an instruction, from its mnemonic and
    operand kinds (``repeats``: it has a repeating form, cycles_taken)."""
    conditional = bool(operands) and operands[0] in CC
    if mnemonic == "JP":
        if operands[-1] == "nn":
            return FLOW_BRANCH if conditional else FLOW_JUMP
        return FLOW_JUMP_INDIRECT            # (HL), (IX), (IY)
    if mnemonic == "JR":
        return FLOW_BRANCH if conditional else FLOW_JUMP
    if mnemonic == "DJNZ":
        return FLOW_BRANCH
    if mnemonic == "CALL":
        return FLOW_CALL_CONDITIONAL if conditional else FLOW_CALL
    if mnemonic == "RST":
        return FLOW_CALL
    if mnemonic == "RET":
        return FLOW_RETURN_CONDITIONAL if conditional else FLOW_RETURN
    if mnemonic in ("RETI", "RETN"):
        return FLOW_RETURN
    if mnemonic == "HALT":
        return FLOW_HALT
    if mnemonic in BLOCK.values() and repeats:
        return FLOW_REPEAT
    return FLOW_NEXT


@dataclass(frozen=True)
class Encoding:
    """One instruction encoding of the table.

    ``flow`` is its control-flow kind (FLOWS, table above), worked out from
    the mnemonic and operands when the encoding is made."""

    prefix: bytes            # b"", CB, ED, DD, FD, DD CB, FD CB
    opcode: int              # the final opcode byte
    mnemonic: str            # Zilog mnemonic ("" for an ED no-op)
    operands: tuple          # operand kinds (see module docstring)
    cycles: tuple            # machine cycles (MCycle): not taken / repeat finished
    cycles_taken: tuple | None = None  # taken / repeating; None if neither
    undocumented: bool = False
    mirror_of: bytes | None = None    # canonical encoding this one duplicates
    flow: str = field(default="", compare=False)   # control-flow kind (derived: _flow)

    def __post_init__(self) -> None:
        object.__setattr__(self, "flow", _flow(self.mnemonic, self.operands, self.cycles_taken is not None))

    @property
    def tstates(self) -> int:
        """T-states when not taken / when a block instruction finishes: the
        sum of the machine cycles."""
        return cycles_tstates(self.cycles)

    @property
    def tstates_taken(self) -> int | None:
        """T-states when taken / repeating; None for an unconditional one."""
        return None if self.cycles_taken is None else cycles_tstates(self.cycles_taken)

    @property
    def io_at(self) -> int | None:
        """T-state offset of the I/O strobe (the T-state whose pins carry
        /IORQ), or None when the instruction does no port access."""
        return io_offset(self.cycles)

    @property
    def is_ddcb(self) -> bool:
        return len(self.prefix) == 2

    @property
    def length(self) -> int:
        return len(self.prefix) + 1 + sum(FIELD_SIZE.get(k, 0) for k in self.operands)

    @property
    def key(self) -> bytes:
        """The opcode bytes that identify this encoding (no operand bytes)."""
        return self.prefix + bytes([self.opcode])

    @property
    def assemblable(self) -> bool:
        """True when this encoding is the one its text assembles to."""
        return bool(self.mnemonic) and self.mirror_of is None

    def describe(self, fields: dict | None = None) -> str:
        """Zilog text; with ``fields`` (kind -> value, as :func:`decode`
        returns them: ``e`` is the jump's target address) the operands filled in."""
        ops = []
        for kind in self.operands:
            if fields is not None and kind in FIELD_SIZE:
                ops.append(format_operand(kind, fields[kind]))
            elif kind.startswith("#"):
                ops.append(kind[1:])
            else:
                ops.append(kind)
        return self.mnemonic + (" " + ",".join(ops) if ops else "")

    def encode(self, fields: dict) -> bytes:
        """The bytes for this encoding with the variable fields filled in.

        ``fields`` maps an operand kind to its value: for ``e`` the signed
        displacement (-128..127), for ``(IX+d)`` the signed displacement, for
        ``n``/``(n)`` 0..255, for ``nn``/``(nn)`` 0..65535.
        """
        if self.is_ddcb:
            d = fields[self.operands_index_kind()] & 0xFF
            return self.prefix + bytes([d, self.opcode])
        out = bytearray(self.key)
        for kind in self.operands:
            size = FIELD_SIZE.get(kind)
            if size is None:
                continue
            value = fields[kind]
            if size == 1:
                out.append(value & 0xFF)
            else:
                out += bytes([value & 0xFF, (value >> 8) & 0xFF])
        return bytes(out)

    def operands_index_kind(self) -> str:
        for kind in self.operands:
            if kind in ("(IX+d)", "(IY+d)"):
                return kind
        raise KeyError("no indexed operand")


def hex_number(value: int, digits: int) -> str:
    """``0C8H`` style: hex with H suffix, a leading 0 before a letter."""
    text = f"{value:0{digits}X}H"
    return "0" + text if text[0] in "ABCDEF" else text


def format_operand(kind: str, value: int) -> str:
    if kind == "n":
        return hex_number(value, 2)
    if kind == "(n)":
        return "(" + hex_number(value, 2) + ")"
    if kind == "nn" or kind == "e":
        return hex_number(value, 4)
    if kind == "(nn)":
        return "(" + hex_number(value, 4) + ")"
    if kind in ("(IX+d)", "(IY+d)"):
        sign = "-" if value < 0 else "+"
        return f"({kind[1:3]}{sign}{hex_number(abs(value), 2)})"
    raise KeyError(kind)


# --------------------------------------------------------------------------
# Building the table.
#
# Each group below is given as a comment table (encoding, T-states by
# machine cycle, Zilog UM0080 order) and then built by pattern; the cycle
# strings are the spec (see "Machine cycles" above).  rr = BC/DE/HL/SP.

def _fields(op: int):
    x, y, z = op >> 6, (op >> 3) & 7, op & 7
    return x, y, z, y >> 1, y & 1


def _alu(y: int, operand: str) -> tuple[str, tuple]:
    name, explicit_a = ALU[y]
    return name, (("A", operand) if explicit_a else (operand,))


#   instruction          encoding          T   machine cycles
#   NOP, EX AF,AF', EXX  00 / 08 / D9      4   M1
#   DJNZ e               10 ee           13/8  M1:5 OD INT:5 (taken) / M1:5 OD
#   JR e                 18 ee            12   M1 OD INT:5
#   JR cc,e              001cc000 ee     12/7  M1 OD INT:5 / M1 OD
#   LD rr,nn             00rr0001 nn nn   10   M1 OD OD
#   ADD HL,rr            00rr1001         11   M1 INT:4 INT:3
#   LD (BC),A / (DE),A   02 / 12           7   M1 MW@rr
#   LD A,(BC) / A,(DE)   0A / 1A           7   M1 MR@rr
#   LD (nn),HL           22 nn nn         16   M1 OD OD MW@nn MW@nn+1
#   LD HL,(nn)           2A nn nn         16   M1 OD OD MR@nn MR@nn+1
#   LD (nn),A / A,(nn)   32 / 3A nn nn    13   M1 OD OD MW@nn / MR@nn
#   INC rr / DEC rr      00rrx011          6   M1:6
#   INC r / DEC r        00rrr10x          4   M1
#   INC (HL) / DEC (HL)  34 / 35          11   M1 MR:4@HL MW@HL
#   LD r,n               00rrr110 nn       7   M1 OD
#   LD (HL),n            36 nn            10   M1 OD MW@HL
#   RLCA .. CCF          00yyy111          4   M1
#   LD r,r'              01rrrsss          4   M1
#   LD r,(HL) / (HL),r   01rrr110/01110sss 7   M1 MR@HL / M1 MW@HL
#   HALT                 76                4   M1 (then M1s until an interrupt)
#   ALU r / ALU (HL)     10ooosss          4/7 M1 / M1 MR@HL
#   RET cc               11ccc000        11/5  M1:5 MR@SP MR@SP+1 / M1:5
#   POP qq / RET         11qq0001 / C9    10   M1 MR@SP MR@SP+1
#   JP (HL)              E9                4   M1
#   LD SP,HL             F9                6   M1:6
#   JP nn / JP cc,nn     C3 / 11ccc010    10   M1 OD OD (both outcomes)
#   OUT (n),A            D3 nn            11   M1 OD IOW@A:n
#   IN A,(n)             DB nn            11   M1 OD IOR@A:n
#   EX (SP),HL           E3               19   M1 MR@SP MR:4@SP+1 MW@SP+1 MW:5@SP
#   EX DE,HL / DI / EI   EB / F3 / FB      4   M1
#   CALL nn              CD nn nn         17   M1 OD OD:4 MW@SP-1 MW@SP-2
#   CALL cc,nn           11ccc100 nn nn 17/10  as CALL nn / M1 OD OD
#   PUSH qq              11qq0101         11   M1:5 MW@SP-1 MW@SP-2
#   ALU n                11ooo110 nn       7   M1 OD
#   RST p                11ppp111         11   M1:5 MW@SP-1 MW@SP-2
_CALL = "M1 OD OD:4 MW@SP-1 MW@SP-2"
_RET = "MR@SP MR@SP+1"


def _unprefixed(op: int) -> Encoding | None:
    """UM0080 main opcode map; None for the prefixes CB ED DD FD."""
    x, y, z, p, q = _fields(op)

    def E(m, ops, cycles, taken=None):
        return Encoding(b"", op, m, tuple(ops), mcycles(cycles),
                        None if taken is None else mcycles(taken))

    if x == 0:
        if z == 0:
            if y == 0:
                return E("NOP", (), "M1")
            if y == 1:
                return E("EX", ("AF", "AF'"), "M1")
            if y == 2:
                return E("DJNZ", ("e",), "M1:5 OD", "M1:5 OD INT:5")
            if y == 3:
                return E("JR", ("e",), "M1 OD INT:5")
            return E("JR", (CC[y - 4], "e"), "M1 OD", "M1 OD INT:5")
        if z == 1:
            return E("LD", (RP[p], "nn"), "M1 OD OD") if q == 0 else \
                E("ADD", ("HL", RP[p]), "M1 INT:4 INT:3")
        if z == 2:
            return [
                E("LD", ("(BC)", "A"), "M1 MW@BC"), E("LD", ("A", "(BC)"), "M1 MR@BC"),
                E("LD", ("(DE)", "A"), "M1 MW@DE"), E("LD", ("A", "(DE)"), "M1 MR@DE"),
                E("LD", ("(nn)", "HL"), "M1 OD OD MW@nn MW@nn+1"),
                E("LD", ("HL", "(nn)"), "M1 OD OD MR@nn MR@nn+1"),
                E("LD", ("(nn)", "A"), "M1 OD OD MW@nn"), E("LD", ("A", "(nn)"), "M1 OD OD MR@nn"),
            ][y]
        if z == 3:
            return E("INC" if q == 0 else "DEC", (RP[p],), "M1:6")
        if z in (4, 5):
            return E("INC" if z == 4 else "DEC", (R[y],), "M1 MR:4@HL MW@HL" if y == 6 else "M1")
        if z == 6:
            return E("LD", (R[y], "n"), "M1 OD MW@HL" if y == 6 else "M1 OD")
        return E(ACC_OPS[y], (), "M1")
    if x == 1:
        if op == 0x76:
            return E("HALT", (), "M1")
        cycles = "M1 MR@HL" if z == 6 else "M1 MW@HL" if y == 6 else "M1"
        return E("LD", (R[y], R[z]), cycles)
    if x == 2:
        name, ops = _alu(y, R[z])
        return E(name, ops, "M1 MR@HL" if z == 6 else "M1")
    # x == 3
    if z == 0:
        return E("RET", (CC[y],), "M1:5", "M1:5 " + _RET)
    if z == 1:
        if q == 0:
            return E("POP", (RP2[p],), "M1 " + _RET)
        return [E("RET", (), "M1 " + _RET), E("EXX", (), "M1"), E("JP", ("(HL)",), "M1"),
                E("LD", ("SP", "HL"), "M1:6")][p]
    if z == 2:
        return E("JP", (CC[y], "nn"), "M1 OD OD", "M1 OD OD")
    if z == 3:
        return [E("JP", ("nn",), "M1 OD OD"), None, E("OUT", ("(n)", "A"), "M1 OD IOW@A:n"),
                E("IN", ("A", "(n)"), "M1 OD IOR@A:n"),
                E("EX", ("(SP)", "HL"), "M1 MR@SP MR:4@SP+1 MW@SP+1 MW:5@SP"),
                E("EX", ("DE", "HL"), "M1"), E("DI", (), "M1"), E("EI", (), "M1")][y]
    if z == 4:
        return E("CALL", (CC[y], "nn"), "M1 OD OD", _CALL)
    if z == 5:
        if q == 0:
            return E("PUSH", (RP2[p],), "M1:5 MW@SP-1 MW@SP-2")
        return E("CALL", ("nn",), _CALL) if p == 0 else None
    if z == 6:
        name, ops = _alu(y, "n")
        return E(name, ops, "M1 OD")
    return E("RST", ("#" + hex_number(y * 8, 2),), "M1:5 MW@SP-1 MW@SP-2")


#   CB page              encoding          T   machine cycles
#   rot/shift r          CB 00ooorrr       8   M1 M1
#   rot/shift (HL)       CB 00ooo110      15   M1 M1 MR:4@HL MW@HL
#   BIT b,r              CB 01bbbrrr       8   M1 M1
#   BIT b,(HL)           CB 01bbb110      12   M1 M1 MR:4@HL
#   RES/SET b,r          CB 1xbbbrrr       8   M1 M1
#   RES/SET b,(HL)       CB 1xbbb110      15   M1 M1 MR:4@HL MW@HL
def _cb(op: int) -> Encoding:
    x, y, z, _, _ = _fields(op)
    reg = R[z]
    pre = bytes([PREFIX_CB])
    if z != 6:
        cycles = "M1 M1"
    elif x == 1:
        cycles = "M1 M1 MR:4@HL"
    else:
        cycles = "M1 M1 MR:4@HL MW@HL"
    if x == 0:
        return Encoding(pre, op, ROT[y], (reg,), mcycles(cycles), undocumented=(y == 6))
    name = ("BIT", "RES", "SET")[x - 1]
    return Encoding(pre, op, name, ("#" + str(y), reg), mcycles(cycles))


#   ED page              encoding          T   machine cycles
#   IN r,(C) / IN F,(C)  ED 01rrr000      12   M1 M1 IOR@BC
#   OUT (C),r / (C),0    ED 01rrr001      12   M1 M1 IOW@BC
#   SBC/ADC HL,rr        ED 01rrx010      15   M1 M1 INT:4 INT:3
#   LD (nn),rr           ED 01rr0011      20   M1 M1 OD OD MW@nn MW@nn+1
#   LD rr,(nn)           ED 01rr1011      20   M1 M1 OD OD MR@nn MR@nn+1
#   NEG (+ mirrors)      ED 01xxx100       8   M1 M1
#   RETN / RETI          ED 01xxx101      14   M1 M1 MR@SP MR@SP+1
#   IM 0/1/2 (+ mirrors) ED 01xxx110       8   M1 M1
#   LD I,A/R,A/A,I/A,R   ED 47/4F/57/5F    9   M1 M1:5
#   RRD / RLD            ED 67 / 6F       18   M1 M1 MR@HL INT:4 MW@HL
#   LDI/LDD              ED A0 / A8       16   M1 M1 MR@HL MW:5@DE
#   LDIR/LDDR            ED B0 / B8    21/16   + INT:5 while repeating
#   CPI/CPD              ED A1 / A9       16   M1 M1 MR@HL INT:5
#   CPIR/CPDR            ED B1 / B9    21/16   + INT:5 while repeating
#   INI/IND              ED A2 / AA       16   M1 M1:5 IOR@BC MW@HL
#   INIR/INDR            ED B2 / BA    21/16   + INT:5 while repeating
#   OUTI/OUTD            ED A3 / AB       16   M1 M1:5 MR@HL IOW@BC   (B already decremented)
#   OTIR/OTDR            ED B3 / BB    21/16   + INT:5 while repeating
#   other ED xx          ED xx             8   M1 M1 (no operation)
_BLOCK_CYCLES = {0: "M1 M1 MR@HL MW:5@DE", 1: "M1 M1 MR@HL INT:5",
                 2: "M1 M1:5 IOR@BC MW@HL", 3: "M1 M1:5 MR@HL IOW@BC"}


def _ed(op: int) -> Encoding:
    x, y, z, p, q = _fields(op)
    pre = bytes([PREFIX_ED])

    def E(m, ops, cycles, taken=None, undoc=False, mirror=None):
        return Encoding(pre, op, m, tuple(ops), mcycles(cycles),
                        None if taken is None else mcycles(taken), undoc, mirror)

    if x == 1:
        if z == 0:
            if y == 6:  # undocumented: sets flags only (UM0080 lists no IN F)
                return E("IN", ("F", "(C)"), "M1 M1 IOR@BC", undoc=True)
            return E("IN", (R[y], "(C)"), "M1 M1 IOR@BC")
        if z == 1:
            if y == 6:
                return E("OUT", ("(C)", "#0"), "M1 M1 IOW@BC", undoc=True)
            return E("OUT", ("(C)", R[y]), "M1 M1 IOW@BC")
        if z == 2:
            return E("SBC" if q == 0 else "ADC", ("HL", RP[p]), "M1 M1 INT:4 INT:3")
        if z == 3:
            store, load = "M1 M1 OD OD MW@nn MW@nn+1", "M1 M1 OD OD MR@nn MR@nn+1"
            if p == 2:  # ED 63 / ED 6B: slower duplicates of 22 / 2A
                mirror = bytes([0x22 if q == 0 else 0x2A])
                ops = ("(nn)", "HL") if q == 0 else ("HL", "(nn)")
                return E("LD", ops, store if q == 0 else load, undoc=True, mirror=mirror)
            return E("LD", ("(nn)", RP[p]) if q == 0 else (RP[p], "(nn)"), store if q == 0 else load)
        if z == 4:
            return E("NEG", (), "M1 M1", undoc=y != 0,
                     mirror=None if y == 0 else bytes([PREFIX_ED, 0x44]))
        if z == 5:
            if y == 1:
                return E("RETI", (), "M1 M1 " + _RET)
            return E("RETN", (), "M1 M1 " + _RET, undoc=y != 0,
                     mirror=None if y == 0 else bytes([PREFIX_ED, 0x45]))
        if z == 6:
            # IM modes by y & 3: 0, "0/1" (behaves as 0), 1, 2
            mode = (0, 0, 1, 2)[y & 3]
            canonical = {0: 0x46, 1: 0x56, 2: 0x5E}[mode]
            return E("IM", ("#" + str(mode),), "M1 M1", undoc=op != canonical,
                     mirror=None if op == canonical else bytes([PREFIX_ED, canonical]))
        # z == 7
        if y < 6:
            return [E("LD", ("I", "A"), "M1 M1:5"), E("LD", ("R", "A"), "M1 M1:5"),
                    E("LD", ("A", "I"), "M1 M1:5"), E("LD", ("A", "R"), "M1 M1:5"),
                    E("RRD", (), "M1 M1 MR@HL INT:4 MW@HL"),
                    E("RLD", (), "M1 M1 MR@HL INT:4 MW@HL")][y]
    if x == 2 and (y, z) in BLOCK:
        cycles = _BLOCK_CYCLES[z]
        return E(BLOCK[(y, z)], (), cycles, cycles + " INT:5" if y >= 6 else None)
    # Everything else is an ED "NOP": 8 T, two bytes (Sean Young, "The
    # Undocumented Z80 Documented", section 3.3).
    return E("", (), "M1 M1", undoc=True)


#   DD/FD page (IY as IX) encoding          T   machine cycles
#   any op using HL, H, L DD op            +4   M1 + the unprefixed cycles (HL -> IX)
#   op using (HL)        DD op dd          19   M1 M1 OD INT:5 + the rest after the M1,
#                                               at IX+d (INC/DEC (IX+d): 23)
#   LD (IX+d),n          DD 36 dd nn       19   M1 M1 OD OD:5 MW@IX+d (d and n overlap the add)
#   JP (IX)              DD E9              8   M1 M1
#   DD CB dd op          DD CB dd op       23   M1 M1 OD OD:5 MR:4@IX+d MW@IX+d
#   BIT b,(IX+d)         DD CB dd 01bbbrrr 20   M1 M1 OD OD:5 MR:4@IX+d
#   other DD op          DD op           4+op   M1 (the prefix), then op as unprefixed
def _indexed(base: Encoding, prefix: int) -> Encoding | None:
    """The DD/FD form of an unprefixed instruction, or None when the prefix
    does not change it (then the CPU spends 4 T on the prefix and runs the
    instruction as usual)."""
    ix = INDEX_PREFIXES[prefix]
    ops = base.operands
    pre = bytes([prefix])
    m1 = mcycles("M1")
    if base.opcode in (0x76, 0xEB):  # HALT; EX DE,HL is never indexed
        return None
    if base.opcode == 0xE9:  # JP (HL) -> JP (IX): it jumps to IX, no d
        return Encoding(pre, base.opcode, "JP", (f"({ix})",), m1 + base.cycles)

    def at_index(cycles):
        return tuple(MCycle(c.kind, c.tstates, f"{ix}+d") if c.bus == "HL" else c for c in cycles)

    if "(HL)" in ops:
        # (HL) becomes (IX+d); an H or L beside it stays H or L.
        new = tuple(f"({ix}+d)" if k == "(HL)" else k for k in ops)
        if base.opcode == 0x36:   # LD (IX+d),n: the add overlaps the fetch of n
            cycles = mcycles(f"M1 M1 OD OD:5 MW@{ix}+d")
        else:
            cycles = mcycles("M1 M1 OD INT:5") + at_index(base.cycles[1:])
        return Encoding(pre, base.opcode, base.mnemonic, new, cycles)
    if "HL" in ops:
        new = tuple(ix if k == "HL" else k for k in ops)
        return Encoding(pre, base.opcode, base.mnemonic, new, m1 + base.cycles,
                        None if base.cycles_taken is None else m1 + base.cycles_taken)
    if "H" in ops or "L" in ops:
        new = tuple({"H": ix + "H", "L": ix + "L"}.get(k, k) for k in ops)
        return Encoding(pre, base.opcode, base.mnemonic, new, m1 + base.cycles,
                        undocumented=True)
    return None


def _indexed_cb(cb: Encoding, prefix: int) -> Encoding:
    """DD CB d op / FD CB d op.  z = 6 is the documented (IX+d) form; the
    other z store the result in a register too (``RLC (IX+d),B``), or, for
    BIT, are plain duplicates of the z = 6 form."""
    ix = INDEX_PREFIXES[prefix]
    op = cb.opcode
    x, y, z, _, _ = _fields(op)
    pre = bytes([prefix, PREFIX_CB])
    mem = f"({ix}+d)"
    read = f"M1 M1 OD OD:5 MR:4@{ix}+d"
    if x == 1:  # BIT b,(IX+d): 20 T
        canonical = (op & ~7) | 6
        return Encoding(pre, op, "BIT", ("#" + str(y), mem), mcycles(read),
                        undocumented=z != 6,
                        mirror_of=None if z == 6 else pre + bytes([canonical]))
    if x == 0:
        ops = (mem,) if z == 6 else (mem, R[z])
    else:
        ops = ("#" + str(y), mem) if z == 6 else ("#" + str(y), mem, R[z])
    return Encoding(pre, op, cb.mnemonic, ops, mcycles(f"{read} MW@{ix}+d"),
                    undocumented=z != 6 or y == 6 and x == 0)


def _build():
    base = {op: _unprefixed(op) for op in range(256)}
    cb = {op: _cb(op) for op in range(256)}
    ed = {op: _ed(op) for op in range(256)}
    indexed = {}
    indexed_cb = {}
    for prefix in INDEX_PREFIXES:
        indexed[prefix] = {}
        for op, enc in base.items():
            if enc is not None:
                ienc = _indexed(enc, prefix)
                if ienc is not None:
                    indexed[prefix][op] = ienc
        indexed_cb[prefix] = {op: _indexed_cb(cb[op], prefix) for op in range(256)}
    return base, cb, ed, indexed, indexed_cb


BASE, CB, ED, INDEXED, INDEXED_CB = _build()


def all_encodings() -> list[Encoding]:
    """Every encoding of the table (ignored DD/FD prefixes are not encodings)."""
    out = [e for e in BASE.values() if e is not None]
    out += list(CB.values()) + list(ED.values())
    for prefix in INDEX_PREFIXES:
        out += list(INDEXED[prefix].values()) + list(INDEXED_CB[prefix].values())
    return out


def _build_index():
    index: dict[str, list[Encoding]] = {}
    for enc in all_encodings():
        if enc.assemblable:
            index.setdefault(enc.mnemonic, []).append(enc)
    return index


#: mnemonic -> the encodings an assembler may choose from (no mirrors, no
#: ED no-ops), in table order.
BY_MNEMONIC = _build_index()

#: (mnemonic, operand kinds) -> the one encoding that text assembles to.
BY_PATTERN = {(e.mnemonic, e.operands): e for encs in BY_MNEMONIC.values() for e in encs}


def lookup(memory, addr: int) -> Encoding | None:
    """The encoding at ``addr``, or None for an ignored DD/FD prefix."""
    b0 = memory[addr & 0xFFFF]
    b1 = memory[(addr + 1) & 0xFFFF]
    if b0 == PREFIX_CB:
        return CB[b1]
    if b0 == PREFIX_ED:
        return ED[b1]
    if b0 in INDEX_PREFIXES:
        if b1 == PREFIX_CB:
            return INDEXED_CB[b0][memory[(addr + 3) & 0xFFFF]]
        return INDEXED[b0].get(b1)
    return BASE[b0]


# --------------------------------------------------------------------------
# Decoding.

@dataclass(frozen=True)
class Decoded:
    """One decoded instruction: what the disassembler and the tracer print."""

    addr: int
    length: int
    data: bytes
    text: str                     # assembles back to ``data``
    tstates: int                  # not taken / repeat finished
    tstates_taken: int | None     # taken / repeating, else None
    encoding: Encoding | None = None   # None for an ignored DD/FD prefix
    note: str = ""                # what an undocumented DEFB-text form does
    fields: dict = field(default_factory=dict)  # operand kind -> value


def defb_text(data: bytes) -> str:
    return "DEFB " + ",".join(hex_number(b, 2) for b in data)


def decode(memory, addr: int) -> Decoded:
    """Decode the instruction at ``addr`` (addresses wrap at 64K)."""
    addr &= 0xFFFF
    enc = lookup(memory, addr)
    if enc is None:
        # A DD/FD in front of an opcode that does not use HL: 4 T for the
        # prefix's M1 cycle, then the next opcode runs normally.
        data = bytes([memory[addr]])
        return Decoded(addr, 1, data, defb_text(data), 4, None, None,
                       f"{INDEX_PREFIXES[data[0]]} prefix ignored by the next opcode")
    length = enc.length
    data = bytes(memory[(addr + i) & 0xFFFF] for i in range(length))
    fields = {}
    pos = len(enc.prefix) + 1
    if enc.is_ddcb:
        d = data[2]
        fields[enc.operands_index_kind()] = d - 256 if d >= 128 else d
    else:
        for kind in enc.operands:
            size = FIELD_SIZE.get(kind)
            if size is None:
                continue
            if size == 1:
                v = data[pos]
                if kind == "e":
                    v = (addr + length + (v - 256 if v >= 128 else v)) & 0xFFFF
                elif kind in ("(IX+d)", "(IY+d)"):
                    v = v - 256 if v >= 128 else v
            else:
                v = data[pos] | data[pos + 1] << 8
            fields[kind] = v
            pos += size
    if enc.assemblable:
        text, note = enc.describe(fields), ""
    else:
        text = defb_text(data)
        what = enc.describe(fields) if enc.mnemonic else "no operation"
        note = f"undocumented: {what}" + (
            f" (duplicate of {enc.mirror_of.hex(' ').upper()})" if enc.mirror_of else "")
    return Decoded(addr, length, data, text, enc.tstates, enc.tstates_taken, enc, note, fields)


# --------------------------------------------------------------------------
# The CPU's view: the seven dispatch tables of emu/z80/cpu.py.

#: The dispatch tables of the closure engine, by name: the byte that selects
#: the table's entry follows the prefix bytes shown.
TABLES = {"base": b"", "cb": b"\xcb", "ed": b"\xed", "ix": b"\xdd", "iy": b"\xfd",
          "ixcb": b"\xdd\xcb", "iycb": b"\xfd\xcb"}
_TABLE_PAGES = {"base": BASE, "cb": CB, "ed": ED,
                "ix": INDEXED[PREFIX_IX], "iy": INDEXED[PREFIX_IY],
                "ixcb": INDEXED_CB[PREFIX_IX], "iycb": INDEXED_CB[PREFIX_IY]}
#: The machine cycle of a prefix byte (an M1 of its own).
PREFIX_CYCLES = mcycles("M1")


@dataclass(frozen=True)
class TableEntry:
    """What entry ``opcode`` of dispatch table ``table`` costs on the bus.

    ``encoding`` is the instruction (None for a prefix that dispatches to
    another table, and for a DD/FD prefix the next opcode ignores).
    ``cycles`` / ``cycles_taken`` include every prefix M1 before the entry;
    ``cycles`` is None for a dispatching prefix (its T-states are those of
    the entry it dispatches to).
    """

    table: str
    opcode: int
    encoding: Encoding | None
    cycles: tuple | None
    cycles_taken: tuple | None = None
    passthrough: bool = False          # DD/FD in front of an unprefixed opcode

    @property
    def tstates(self) -> int | None:
        return None if self.cycles is None else cycles_tstates(self.cycles)

    @property
    def tstates_taken(self) -> int | None:
        return None if self.cycles_taken is None else cycles_tstates(self.cycles_taken)

    @property
    def io_at(self) -> int | None:
        return None if self.cycles is None else io_offset(self.cycles)

    @property
    def flow(self) -> str | None:
        """The control-flow kind of what the slot runs (an ignored DD/FD:
        the unprefixed instruction's, or "next" for DD DD); None for a
        prefix that dispatches to another table."""
        if self.encoding is not None:
            return self.encoding.flow
        if self.passthrough:
            inner = BASE[self.opcode]
            return None if inner is None else inner.flow
        return None if self.cycles is None else FLOW_NEXT


def _table_entry(table: str, opcode: int) -> TableEntry:
    enc = _TABLE_PAGES[table].get(opcode) if isinstance(_TABLE_PAGES[table], dict) else None
    if enc is not None:
        return TableEntry(table, opcode, enc, enc.cycles, enc.cycles_taken)
    if table == "base" or (table in ("ix", "iy") and opcode in (PREFIX_CB, PREFIX_ED)):
        # CB/ED/DD/FD prefix; DD CB and DD ED dispatch on (DD ED: the ED
        # instruction runs with the DD's M1 in front, see the passthrough).
        if table == "base":
            return TableEntry(table, opcode, None, None)
        if opcode == PREFIX_CB:
            return TableEntry(table, opcode, None, None)
    if table in ("ix", "iy"):
        if opcode in INDEX_PREFIXES:
            # DD DD / DD FD: the first prefix is a 4-T no-operation
            return TableEntry(table, opcode, None, PREFIX_CYCLES)
        inner = BASE[opcode]
        if inner is None:    # DD ED: the prefix, then the ED page
            return TableEntry(table, opcode, None, None, passthrough=True)
        return TableEntry(table, opcode, None, PREFIX_CYCLES + inner.cycles,
                          None if inner.cycles_taken is None else PREFIX_CYCLES + inner.cycles_taken,
                          passthrough=True)
    raise KeyError(f"no entry {table} {opcode:02X}")


#: TABLE_ENTRIES[table][opcode]: the bus cost of every slot of the closure
#: engine's seven tables (emu/z80/cpu.py takes its T-states from here).
TABLE_ENTRIES = {table: tuple(_table_entry(table, op) for op in range(256)) for table in TABLES}
