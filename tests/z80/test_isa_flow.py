"""isa.Encoding.flow against the Zilog manual's lists, written out by hand.

The expected kinds below come from Zilog UM0080's "Jump Group", "Call and
Return Group", "Block Transfer and Search Group", "Input and Output Group"
and HALT, by opcode bytes, not from isa.py's own tables: every encoding
not listed must fall through to the next instruction.
"""

from __future__ import annotations

from emu.z80 import isa

_CC8 = range(8)      # NZ Z NC C PO PE P M: ccc in bits 5-3
_CC4 = range(4)      # NZ Z NC C (JR cc)

EXPECTED: dict[bytes, str] = {}
EXPECTED[b"\xc3"] = "jump"                                      # JP nn
EXPECTED[b"\x18"] = "jump"                                      # JR e
for c in _CC8:
    EXPECTED[bytes([0xC2 | c << 3])] = "branch"                 # JP cc,nn
    EXPECTED[bytes([0xC4 | c << 3])] = "conditional call"       # CALL cc,nn
    EXPECTED[bytes([0xC0 | c << 3])] = "conditional return"     # RET cc
    EXPECTED[bytes([0xC7 | c << 3])] = "call"                   # RST p (00H ... 38H)
for c in _CC4:
    EXPECTED[bytes([0x20 | c << 3])] = "branch"                 # JR cc,e
EXPECTED[b"\x10"] = "branch"                                    # DJNZ e
EXPECTED[b"\xcd"] = "call"                                      # CALL nn
EXPECTED[b"\xc9"] = "return"                                    # RET
EXPECTED[b"\xed\x4d"] = "return"                                # RETI
EXPECTED[b"\xed\x45"] = "return"                                # RETN
for op in (0x55, 0x5D, 0x65, 0x6D, 0x75, 0x7D):                 # RETN's undocumented mirrors
    EXPECTED[bytes([0xED, op])] = "return"
EXPECTED[b"\xe9"] = "jump indirect"                             # JP (HL)
EXPECTED[b"\xdd\xe9"] = "jump indirect"                         # JP (IX)
EXPECTED[b"\xfd\xe9"] = "jump indirect"                         # JP (IY)
EXPECTED[b"\x76"] = "halt"                                      # HALT
for op in (0xB0, 0xB1, 0xB2, 0xB3, 0xB8, 0xB9, 0xBA, 0xBB):    # LDIR CPIR INIR OTIR LDDR CPDR INDR OTDR
    EXPECTED[bytes([0xED, op])] = "repeat"


def test_every_encoding_has_the_manuals_flow():
    seen = set()
    for enc in isa.all_encodings():
        assert enc.flow == EXPECTED.get(enc.key, "next"), (enc.key.hex(" "), enc.describe())
        seen.add(enc.key)
    assert set(EXPECTED) <= seen       # every listed instruction is in the table


def test_the_single_steps_ldi_family_do_not_repeat():
    for op in (0xA0, 0xA1, 0xA2, 0xA3, 0xA8, 0xA9, 0xAA, 0xAB):   # LDI CPI INI OUTI LDD CPD IND OUTD
        assert isa.ED[op].flow == "next"


def test_an_ignored_prefix_has_the_flow_of_what_it_runs():
    entries = isa.TABLE_ENTRIES
    assert entries["ix"][0xC3].flow == "jump"        # DD C3: JP nn after a 4-T prefix
    assert entries["iy"][0x10].flow == "branch"      # FD 10: DJNZ
    assert entries["ix"][0xC9].flow == "return"
    assert entries["ix"][0xDD].flow == "next"        # DD DD: the first prefix is a NOP
    assert entries["base"][0xCB].flow is None        # a prefix that dispatches
    assert entries["ix"][0xE9].flow == "jump indirect"
    assert entries["ixcb"][0x06].flow == "next"      # RLC (IX+d)


def test_the_kinds_are_the_documented_set():
    assert {e.flow for e in isa.all_encodings()} == set(isa.FLOWS)
    assert isa.CONDITIONAL_FLOWS < set(isa.FLOWS)
    assert isa.LITERAL_TARGET_FLOWS < set(isa.FLOWS)
