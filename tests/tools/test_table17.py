"""asm/driver.asm must reproduce Table 17's object-code column exactly.

The expected columns are our own transcription of the printed listing
(tests/tools/data/table17_object_code.txt), not the assembler's output.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import asm
from emu.z80 import isa
from tools.assemble import assemble_file, assemble_source
from tools.expressions import SEGMENT_MARK

DATA_FILE = Path(__file__).parent / "data" / "table17_object_code.txt"
DRIVER = Path(str(asm.source_path()))
MARK_BASE = {"'": "code", '"': "data"}


def _transcription():
    lines, lengths = {}, {}
    for raw in DATA_FILE.read_text(encoding="utf-8").splitlines():
        text = raw.split("#", 1)[0].split()
        if not text:
            continue
        if text[0].endswith("-LENGTH"):
            lengths[text[0]] = (int(text[1], 16), int(text[2]))
            continue
        line_no, addr, objects = int(text[0]), text[1], text[2:]
        lines[line_no] = ("" if addr == "-" else addr, " ".join(objects))
    return lines, lengths


TRANSCRIBED, LENGTHS = _transcription()


@pytest.fixture(scope="module")
def driver():
    return assemble_file(DRIVER)


def _columns(line):
    """(address field, object rows) of one assembled listing line."""
    addr = "" if line.addr is None else f"{line.addr:04X}{SEGMENT_MARK[line.segment]}"
    return addr, " ".join(r for r in line.object_rows() if r)


def test_every_listing_line_matches_table17(driver):
    assert len(driver.listing) == 163, "Table 17 has lines 0001..0163"
    differences = []
    for line in driver.listing:
        want = TRANSCRIBED.get(line.line_no, ("", ""))
        got = _columns(line)
        if got != want:
            differences.append(f"line {line.line_no:04d}: Table 17 {want}, assembled {got}")
    assert not differences, "\n".join(differences)


def test_transcription_is_complete():
    # PORT, 10 data-area lines, 90 instructions, DEFB, END
    assert len(TRANSCRIBED) == 1 + 10 + 90 + 1 + 1
    assert sorted(TRANSCRIBED)[-1] == 163


def test_lengths_match_footer(driver):
    assert (len(driver.code), len(driver.code)) == LENGTHS["PROGRAM-LENGTH"]
    assert (driver.data_size, driver.data_size) == LENGTHS["DATA-LENGTH"]
    assert len(driver.code) == 0xBC and driver.data_size == 0x28
    text = driver.listing_text()
    assert "Program Length 00BC (188)" in text
    assert "Data length 0028 (40)" in text


def _expected_code(org: int, data_org: int) -> bytes:
    """The code segment from the transcription, relocated like a linker would."""
    out = bytearray()
    for _, (addr, objects) in sorted(TRANSCRIBED.items()):
        if not addr.endswith("'") or objects.startswith("("):
            continue
        for token in re.findall(r"[0-9A-F]+['\"]?", objects.replace(" ", "")):
            mark = token[-1] if token[-1] in "'\"" else ""
            digits = token.rstrip("'\"")
            raw = bytes.fromhex(digits)
            if mark:  # the word before the mark is a segment offset
                head, word = raw[:-2], int.from_bytes(raw[-2:], "little")
                word += org if mark == "'" else data_org
                raw = head + (word & 0xFFFF).to_bytes(2, "little")
            out += raw
    return bytes(out)


@pytest.mark.parametrize("org,data_org", [(0, None), (0x7000, None), (0x7000, 0x4000)])
def test_code_bytes_relocated(org, data_org):
    program = assemble_file(DRIVER, org=org, data_org=data_org)
    effective_data = org + 0xBC if data_org is None else data_org
    assert program.data_org == effective_data
    expected = _expected_code(org, effective_data)
    assert len(expected) == 188
    for i, (a, b) in enumerate(zip(program.code, expected)):
        assert a == b, f"code byte {i:04X}H: assembled {a:02X}, Table 17 {b:02X}"
    assert program.code == expected


def test_relocation_marks_exactly_where_listed(driver):
    marked = []
    for line_no, (addr, objects) in sorted(TRANSCRIBED.items()):
        if addr.endswith("'") and not objects.startswith("("):
            nbytes = 0
            for token in re.findall(r"[0-9A-F]+['\"]?", objects.replace(" ", "")):
                nbytes += len(token.rstrip("'\"")) // 2
                if token[-1] in "'\"":
                    marked.append((line_no, int(addr[:4], 16) + nbytes - 2, token[-1]))
    got = [(line_no, offset, "'" if seg == 1 else '"') for line_no, offset, seg in driver.relocations()]
    assert got == marked
    assert len(marked) == 10  # nine data-relative words and LD HL,TABP


def test_flat_binary_with_org_0_is_228_bytes():
    program = assemble_file(DRIVER, org=0)
    image = program.flat_image()
    assert len(image) == 228
    assert image[:188] == program.code
    assert image[188:] == bytes(40)


def test_symbols(driver):
    s = driver.symbols
    assert s["PORT"] == 0xC8 and s["STEP"] == 0 and s["TABP"] == 0xB4
    assert (s["DEL"], s["SUM"], s["DIRC"], s["PHASE"]) == (0, 0x0C, 0x18, 0x19)
    assert s["ARRAY"] == 0xBC + 2 and s["MAX"] == 0xBC + 0x26 and s["CONT"] == 0xBC
    assert driver.entry == 0  # ENTRY STEP


def test_define_overrides_port_equ():
    base = assemble_file(DRIVER, org=0x7000)
    other = assemble_file(DRIVER, org=0x7000, defines={"PORT": 0x98})
    assert other.symbols["PORT"] == 0x98
    diff = [i for i in range(len(base.code)) if base.code[i] != other.code[i]]
    assert diff == [0x8E], "only the operand of LD A,PORT+6 (line 0137) changes"
    assert other.code[0x8D:0x8F] == bytes([0x3E, 0x98 + 6])


def test_disassembling_the_driver_gives_back_its_instructions(driver):
    image = driver.flat_image()
    checked = 0
    for line in driver.listing:
        if line.segment != 1 or not line.data or "DEFB" in line.source:
            continue
        d = isa.decode(image, line.addr)
        fields = line.source.split(";")[0].split()
        mnemonic = fields[1] if line.source[0] not in " \t" else fields[0]
        assert d.length == len(line.data), f"line {line.line_no}: {d.text}"
        assert d.text.split()[0] == mnemonic.upper(), f"line {line.line_no}: {d.text} vs {line.source}"
        # register operands come back unchanged
        src_ops = line.source.split(";")[0].split(mnemonic, 1)[1].strip().upper().split(",")
        dis_ops = d.text.split(None, 1)[1].split(",") if " " in d.text else []
        for s, t in zip(src_ops, dis_ops):
            if s in ("A", "B", "C", "D", "E", "H", "L", "BC", "DE", "HL", "IX", "(HL)", "(C)", "NC", "NZ", "Z"):
                assert s == t, f"line {line.line_no}: {line.source.strip()} vs {d.text}"
        # and the text assembles back to the same bytes at the same place
        again = assemble_source(f" ORG {line.addr}\n {d.text}\n END\n")
        assert again.code[line.addr:] == image[line.addr:line.addr + d.length], d.text
        checked += 1
    assert checked == 90
