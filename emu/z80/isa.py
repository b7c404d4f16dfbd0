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


@dataclass(frozen=True)
class Encoding:
    """One instruction encoding of the table."""

    prefix: bytes            # b"", CB, ED, DD, FD, DD CB, FD CB
    opcode: int              # the final opcode byte
    mnemonic: str            # Zilog mnemonic ("" for an ED no-op)
    operands: tuple          # operand kinds (see module docstring)
    tstates: int             # not taken / repeat finished
    tstates_taken: int | None = None  # taken / repeating; None if neither
    undocumented: bool = False
    mirror_of: bytes | None = None    # canonical encoding this one duplicates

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

def _fields(op: int):
    x, y, z = op >> 6, (op >> 3) & 7, op & 7
    return x, y, z, y >> 1, y & 1


def _alu(y: int, operand: str) -> tuple[str, tuple]:
    name, explicit_a = ALU[y]
    return name, (("A", operand) if explicit_a else (operand,))


def _unprefixed(op: int) -> Encoding | None:
    """UM0080 main opcode map; None for the prefixes CB ED DD FD."""
    x, y, z, p, q = _fields(op)
    E = lambda m, ops, t, taken=None: Encoding(b"", op, m, tuple(ops), t, taken)
    if x == 0:
        if z == 0:
            if y == 0:
                return E("NOP", (), 4)
            if y == 1:
                return E("EX", ("AF", "AF'"), 4)
            if y == 2:
                return E("DJNZ", ("e",), 8, 13)
            if y == 3:
                return E("JR", ("e",), 12)
            return E("JR", (CC[y - 4], "e"), 7, 12)
        if z == 1:
            return E("LD", (RP[p], "nn"), 10) if q == 0 else E("ADD", ("HL", RP[p]), 11)
        if z == 2:
            return [
                E("LD", ("(BC)", "A"), 7), E("LD", ("A", "(BC)"), 7),
                E("LD", ("(DE)", "A"), 7), E("LD", ("A", "(DE)"), 7),
                E("LD", ("(nn)", "HL"), 16), E("LD", ("HL", "(nn)"), 16),
                E("LD", ("(nn)", "A"), 13), E("LD", ("A", "(nn)"), 13),
            ][y]
        if z == 3:
            return E("INC" if q == 0 else "DEC", (RP[p],), 6)
        if z in (4, 5):
            return E("INC" if z == 4 else "DEC", (R[y],), 11 if y == 6 else 4)
        if z == 6:
            return E("LD", (R[y], "n"), 10 if y == 6 else 7)
        return E(ACC_OPS[y], (), 4)
    if x == 1:
        if op == 0x76:
            return E("HALT", (), 4)
        return E("LD", (R[y], R[z]), 7 if 6 in (y, z) else 4)
    if x == 2:
        name, ops = _alu(y, R[z])
        return E(name, ops, 7 if z == 6 else 4)
    # x == 3
    if z == 0:
        return E("RET", (CC[y],), 5, 11)
    if z == 1:
        if q == 0:
            return E("POP", (RP2[p],), 10)
        return [E("RET", (), 10), E("EXX", (), 4), E("JP", ("(HL)",), 4),
                E("LD", ("SP", "HL"), 6)][p]
    if z == 2:
        return E("JP", (CC[y], "nn"), 10, 10)
    if z == 3:
        return [E("JP", ("nn",), 10), None, E("OUT", ("(n)", "A"), 11),
                E("IN", ("A", "(n)"), 11), E("EX", ("(SP)", "HL"), 19),
                E("EX", ("DE", "HL"), 4), E("DI", (), 4), E("EI", (), 4)][y]
    if z == 4:
        return E("CALL", (CC[y], "nn"), 10, 17)
    if z == 5:
        if q == 0:
            return E("PUSH", (RP2[p],), 11)
        return E("CALL", ("nn",), 17) if p == 0 else None
    if z == 6:
        name, ops = _alu(y, "n")
        return E(name, ops, 7)
    return E("RST", ("#" + hex_number(y * 8, 2),), 11)


def _cb(op: int) -> Encoding:
    x, y, z, _, _ = _fields(op)
    reg = R[z]
    pre = bytes([PREFIX_CB])
    if x == 0:
        return Encoding(pre, op, ROT[y], (reg,), 15 if z == 6 else 8,
                        undocumented=(y == 6))
    name = ("BIT", "RES", "SET")[x - 1]
    t = (12 if x == 1 else 15) if z == 6 else 8
    return Encoding(pre, op, name, ("#" + str(y), reg), t)


def _ed(op: int) -> Encoding:
    x, y, z, p, q = _fields(op)
    pre = bytes([PREFIX_ED])
    E = lambda m, ops, t, taken=None, undoc=False, mirror=None: Encoding(
        pre, op, m, tuple(ops), t, taken, undoc, mirror)
    if x == 1:
        if z == 0:
            if y == 6:  # undocumented: sets flags only (UM0080 lists no IN F)
                return E("IN", ("F", "(C)"), 12, undoc=True)
            return E("IN", (R[y], "(C)"), 12)
        if z == 1:
            if y == 6:
                return E("OUT", ("(C)", "#0"), 12, undoc=True)
            return E("OUT", ("(C)", R[y]), 12)
        if z == 2:
            return E("SBC" if q == 0 else "ADC", ("HL", RP[p]), 15)
        if z == 3:
            if p == 2:  # ED 63 / ED 6B: slower duplicates of 22 / 2A
                mirror = bytes([0x22 if q == 0 else 0x2A])
                ops = ("(nn)", "HL") if q == 0 else ("HL", "(nn)")
                return E("LD", ops, 20, undoc=True, mirror=mirror)
            return E("LD", ("(nn)", RP[p]) if q == 0 else (RP[p], "(nn)"), 20)
        if z == 4:
            return E("NEG", (), 8, undoc=y != 0,
                     mirror=None if y == 0 else bytes([PREFIX_ED, 0x44]))
        if z == 5:
            if y == 1:
                return E("RETI", (), 14)
            return E("RETN", (), 14, undoc=y != 0,
                     mirror=None if y == 0 else bytes([PREFIX_ED, 0x45]))
        if z == 6:
            # IM modes by y & 3: 0, "0/1" (behaves as 0), 1, 2
            mode = (0, 0, 1, 2)[y & 3]
            canonical = {0: 0x46, 1: 0x56, 2: 0x5E}[mode]
            return E("IM", ("#" + str(mode),), 8, undoc=op != canonical,
                     mirror=None if op == canonical else bytes([PREFIX_ED, canonical]))
        # z == 7
        if y < 6:
            return [E("LD", ("I", "A"), 9), E("LD", ("R", "A"), 9),
                    E("LD", ("A", "I"), 9), E("LD", ("A", "R"), 9),
                    E("RRD", (), 18), E("RLD", (), 18)][y]
    if x == 2 and (y, z) in BLOCK:
        repeats = y >= 6
        return E(BLOCK[(y, z)], (), 16, 21 if repeats else None)
    # Everything else is an ED "NOP": 8 T, two bytes (Sean Young, "The
    # Undocumented Z80 Documented", section 3.3).
    return E("", (), 8, undoc=True)


def _indexed(base: Encoding, prefix: int) -> Encoding | None:
    """The DD/FD form of an unprefixed instruction, or None when the prefix
    does not change it (then the CPU spends 4 T on the prefix and runs the
    instruction as usual)."""
    ix = INDEX_PREFIXES[prefix]
    ops = base.operands
    pre = bytes([prefix])
    if base.opcode in (0x76, 0xEB):  # HALT; EX DE,HL is never indexed
        return None
    if base.opcode == 0xE9:  # JP (HL) -> JP (IX): it jumps to IX, no d
        return Encoding(pre, base.opcode, "JP", (f"({ix})",), 8)
    if "(HL)" in ops:
        # (HL) becomes (IX+d); an H or L beside it stays H or L.
        new = tuple(f"({ix}+d)" if k == "(HL)" else k for k in ops)
        extra = 9 if base.opcode == 0x36 else 12  # LD (IX+d),n overlaps d and n
        return Encoding(pre, base.opcode, base.mnemonic, new, base.tstates + extra)
    if "HL" in ops:
        new = tuple(ix if k == "HL" else k for k in ops)
        return Encoding(pre, base.opcode, base.mnemonic, new, base.tstates + 4,
                        None if base.tstates_taken is None else base.tstates_taken + 4)
    if "H" in ops or "L" in ops:
        new = tuple({"H": ix + "H", "L": ix + "L"}.get(k, k) for k in ops)
        return Encoding(pre, base.opcode, base.mnemonic, new, base.tstates + 4,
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
    if x == 1:  # BIT b,(IX+d): 20 T
        canonical = (op & ~7) | 6
        return Encoding(pre, op, "BIT", ("#" + str(y), mem), 20,
                        undocumented=z != 6,
                        mirror_of=None if z == 6 else pre + bytes([canonical]))
    if x == 0:
        ops = (mem,) if z == 6 else (mem, R[z])
    else:
        ops = ("#" + str(y), mem) if z == 6 else ("#" + str(y), mem, R[z])
    return Encoding(pre, op, cb.mnemonic, ops, 23, undocumented=z != 6 or y == 6 and x == 0)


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
