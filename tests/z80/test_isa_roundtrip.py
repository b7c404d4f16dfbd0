"""Disassemble, reassemble: the same bytes, for every encoding of isa.py."""

from __future__ import annotations

import pytest
from hypothesis import given, settings, strategies as st

from emu.z80 import isa
from tools.assemble import assemble_source

ORG = 0x4000
ENCODINGS = isa.all_encodings()


def _bytes_for(enc: isa.Encoding, operand_byte: int, word: int) -> bytes:
    """The encoding with every variable field filled from operand_byte/word."""
    fields = {}
    for kind in enc.operands:
        if kind in ("n", "(n)"):
            fields[kind] = operand_byte
        elif kind in ("nn", "(nn)"):
            fields[kind] = word
        elif kind in ("e", "(IX+d)", "(IY+d)"):
            fields[kind] = operand_byte - 256 if operand_byte >= 128 else operand_byte
    return enc.encode(fields)


def _roundtrip(data: bytes) -> tuple[str, bytes]:
    memory = bytearray(65536)
    memory[ORG:ORG + len(data)] = data
    decoded = isa.decode(memory, ORG)
    assert decoded.data == data[:decoded.length]
    again = assemble_source(f"        {decoded.text}\n        END\n", org=ORG).code
    return decoded.text, again


def test_table_size_and_shape():
    assert len([e for e in ENCODINGS if not e.prefix]) == 252  # less CB ED DD FD
    assert len([e for e in ENCODINGS if e.prefix == b"\xcb"]) == 256
    assert len([e for e in ENCODINGS if e.prefix == b"\xed"]) == 256
    assert len([e for e in ENCODINGS if len(e.prefix) == 2]) == 512
    for prefix in (0xDD, 0xFD):
        # the unprefixed opcodes that use HL, H, L or (HL): ADD HL,rp (4),
        # 21-2E (11), 34-36 (3), LD in 40-7F (38), ALU in 80-BF (24),
        # E1 E3 E5 E9 F9 (5)
        assert len(isa.INDEXED[prefix]) == 4 + 11 + 3 + 38 + 24 + 5


def test_assemblable_encodings_are_unique():
    seen = {}
    for enc in ENCODINGS:
        if enc.assemblable:
            key = (enc.mnemonic, enc.operands)
            assert key not in seen, f"{enc.describe()}: {enc.key.hex()} and {seen[key].key.hex()}"
            seen[key] = enc
    assert isa.BY_PATTERN == seen
    assert isa.BY_PATTERN[("LD", ("(IX+d)", "n"))].key == bytes([0xDD, 0x36])


@pytest.mark.parametrize("operand_byte,word", [(0x12, 0x1234), (0x80, 0xFFFF), (0x7F, 0x0000),
                                               (0xFE, 0x8000)])
def test_every_encoding_roundtrips(operand_byte, word):
    failures = []
    for enc in ENCODINGS:
        data = _bytes_for(enc, operand_byte, word)
        text, again = _roundtrip(data)
        if again != data:
            failures.append(f"{data.hex()} -> {text!r} -> {again.hex()}")
    assert not failures, "\n".join(failures[:20])


def test_ignored_prefix_roundtrips():
    for prefix in (0xDD, 0xFD):
        for op in range(256):
            if op in isa.INDEXED[prefix] or op == 0xCB:
                continue
            data = bytes([prefix, op])
            decoded = isa.decode(data + bytes(4), 0)
            assert decoded.length == 1 and decoded.tstates == 4 and decoded.encoding is None
            text, again = _roundtrip(data[:1])
            assert again == data[:1], text


def test_mirrors_say_what_they_duplicate():
    neg = isa.decode(bytes([0xED, 0x4C]), 0)
    assert neg.text == "DEFB 0EDH,4CH" and "NEG" in neg.note and "ED 44" in neg.note
    bit = isa.decode(bytes([0xDD, 0xCB, 0x05, 0x40]), 0)
    assert "BIT 0,(IX+05H)" in bit.note and bit.tstates == 20


@settings(max_examples=400, deadline=None)
@given(st.binary(min_size=4, max_size=4))
def test_random_bytes_roundtrip(data):
    memory = bytearray(65536)
    memory[ORG:ORG + 4] = data
    decoded = isa.decode(memory, ORG)
    text, again = _roundtrip(bytes(decoded.data))
    assert again == decoded.data, f"{decoded.data.hex()} -> {text!r} -> {again.hex()}"


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(ENCODINGS), st.integers(0, 255), st.integers(0, 0xFFFF))
def test_random_operands_roundtrip(enc, operand_byte, word):
    data = _bytes_for(enc, operand_byte, word)
    text, again = _roundtrip(data)
    assert again == data, f"{data.hex()} -> {text!r} -> {again.hex()}"


CANONICAL_TEXT = {
    "dd7712": "LD (IX+12H),A", "fd36fe80": "LD (IY-02H),80H", "ddcb0506": "RLC (IX+05H)",
    "ddcb0500": "RLC (IX+05H),B", "fdcbff8f": "RES 1,(IY-01H),A", "ed70": "IN F,(C)",
    "ed71": "OUT (C),0", "08": "EX AF,AF'", "e9": "JP (HL)", "dde9": "JP (IX)",
    "dd44": "LD B,IXH", "fd6d": "LD IYL,IYL", "cb37": "SLL A", "d3fe": "OUT (0FEH),A",
    "ff": "RST 38H", "ed5e": "IM 2", "2a3412": "LD HL,(1234H)", "ed4b3412": "LD BC,(1234H)",
    "c3cdab": "JP 0ABCDH", "10fe": "DJNZ 0000H",
}


@pytest.mark.parametrize("hexbytes,text", sorted(CANONICAL_TEXT.items()))
def test_canonical_text(hexbytes, text):
    assert isa.decode(bytes.fromhex(hexbytes) + bytes(4), 0).text == text
