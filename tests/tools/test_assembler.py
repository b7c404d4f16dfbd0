"""Expressions, directives, segments, errors and the command line of tools/assemble.py."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import asm
from emu.cli import main as mm5_main
from emu.common.errors import UserError
from tools.assemble import assemble_source

ROOT = Path(__file__).resolve().parents[2]


def code(src: str, **kw) -> bytes:
    return assemble_source(src + "\n END\n", **kw).code


def value(expr: str, **kw) -> int:
    return assemble_source(f"X EQU {expr}\n END\n", **kw).symbols["X"]


@pytest.mark.parametrize("expr,expected", [
    ("200", 200), ("0C8H", 0xC8), ("$C8", 0xC8), ("0xC8", 0xC8), ("0c8h", 0xC8),
    ("1010B", 10), ("0b1010", 10), ("17O", 15), ("17Q", 15), ("99D", 99),
    ("'A'", 65), ("'AB'", 0x4142), ("''''", 39), ('"a"', 97),
    ("2+3*4", 14), ("(2+3)*4", 20), ("-5+10", 5), ("7/2", 3), ("-7/2", -3), ("7 MOD 3", 1),
    ("0F0H AND 3CH", 0x30), ("0F0H OR 0FH", 0xFF), ("0FFH XOR 0FH", 0xF0),
    ("1 SHL 4", 16), ("100H SHR 4", 16), ("1 << 3", 8), ("NOT 0 AND 0FFH", 0xFF),
    ("HIGH 1234H", 0x12), ("LOW 1234H", 0x34), ("2*3+4*5-6/2", 23), ("10 - 2 - 3", 5),
])
def test_expressions(expr, expected):
    assert value(expr) == expected & 0xFFFF


def test_relocation_rules():
    with pytest.raises(UserError, match=r"<source>:4:10: cannot subtract a code-relative value from a data-relative one"):
        assemble_source(" REL\nL1: NOP\n DATA\nX EQU $-L1\n END\n".replace("X EQU $-L1", "X EQU   $-L1"))
    with pytest.raises(UserError, match=r"cannot add two relocatable values"):
        assemble_source("L1: NOP\nX EQU L1+L1\n END\n")
    p = assemble_source(" REL\nA1: NOP\nA2: NOP\nX EQU A2-A1\n LD HL,A2+1\n DATA\nD1: DEFS 2\n"
                        " REL\n LD DE,D1\n END\n", org=0x7000)
    assert p.symbols["X"] == 1 and p.symbol_segments["X"] == (1, 0)
    assert p.code == bytes([0, 0, 0x21, 0x02, 0x70, 0x11, 0x08, 0x70])  # D1 right after code
    assert [(line, off, seg) for line, off, seg in p.relocations()] == [(5, 3, 1), (9, 6, 2)]


def test_aseg_labels_are_absolute():
    p = assemble_source(" ASEG\n ORG 100H\nS: LD A,HIGH S\n LD HL,S\n DATA\nV: DEFS 1\n ASEG\n"
                        " LD (V),A\n END S\n", org=0x100)
    assert p.code == bytes([0x3E, 0x01, 0x21, 0x00, 0x01, 0x32, 0x08, 0x01])
    assert p.symbol_segments["S"] == (0x100, 0) and p.entry == 0x100
    rows = [line.render()[0][:16].rstrip() for line in p.listing if line.data]
    assert rows == ["0100  3E01", "0102  210001", '0105  320000"']


def test_data_org_option():
    p = assemble_source(" LD HL,(V)\n DATA\nV: DEFS 2\n END\n", org=0x7000, data_org=0x8000)
    assert p.code == bytes([0x2A, 0x00, 0x80]) and p.data_org == 0x8000 and p.data_size == 2


def test_defb_defw_defs_defm():
    assert code(" DEFB 1,-1,'AB',\"C\",'''',0FFH") == bytes([1, 0xFF, 65, 66, 67, 39, 0xFF])
    assert code(" DB 'a;b'") == b"a;b"  # a ; in a string is not a comment
    assert code(" DEFW 1234H,-1\n DW $") == bytes([0x34, 0x12, 0xFF, 0xFF, 4, 0])
    assert code(" DEFS 3\n DEFB 9") == bytes([0, 0, 0, 9])
    assert code(" DS 2,0AAH\n DEFM 'HI'") == bytes([0xAA, 0xAA, 72, 73])


def test_org_equ_defl_and_labels():
    p = assemble_source(" ORG 7003H\nL1 NOP\nL2: LD A,N\nN EQU 5\nC1 DEFL 1\nC1 DEFL C1+1\n"
                        " DEFB C1\n  Y EQU 9\n END L2\n", org=0x7000)
    assert p.code == bytes([0, 0, 0, 0, 0x3E, 5, 2])
    assert p.symbols["L1"] == 0x7003 and p.symbols["L2"] == 0x7004 and p.symbols["Y"] == 9
    assert p.entry == 0x7004
    assert p.load_segments() == [(0x7003, bytes([0, 0x3E, 5, 2]))]


def test_define_takes_precedence_over_equ():
    src = "PORT EQU 0C8H\n LD A,PORT+6\n END\n"
    assert assemble_source(src).code == bytes([0x3E, 0xCE])
    assert assemble_source(src, defines={"PORT": 0x98}).code == bytes([0x3E, 0x9E])
    assert assemble_source(src, defines={"port": 0xB8}).code == bytes([0x3E, 0xBE])
    # a -D name the source never defines is simply a symbol
    assert assemble_source(" LD A,EXTRA\n END\n", defines={"EXTRA": 7}).code == bytes([0x3E, 7])


@pytest.mark.parametrize("src,expected", [
    (" JP (HL)", "e9"), (" JP HL", "e9"), (" JP (IX)", "dde9"), (" EX AF,AF'", "08"),
    (" EX AF,AF", "08"), (" OUT (C),0", "ed71"), (" IN F,(C)", "ed70"), (" IN (C)", "ed70"),
    (" SUB A,B", "90"), (" ADD B", "80"), (" CP A,5", "fe05"), (" SLI B", "cb30"),
    (" LD B,RLC (IX+5)", "ddcb0500"), (" LD A,SET 1,(IY-1)", "fdcbffcf"),
    (" LD XH,5", "dd2605"), (" LD (IX),A", "dd7700"), (" ld a , ( ix + 2 )", "dd7e02"),
    (" JP P,0", "f20000"), (" RET M", "f8"), (" JR C,$", "38fe"), ("LP: DJNZ LP", "10fe"),
])
def test_variants(src, expected):
    assert code(src).hex() == expected


def test_condition_names_can_be_symbols():
    assert code("Z EQU 3\n LD A,Z\n JP Z,0") == bytes([0x3E, 3, 0xCA, 0, 0])


@pytest.mark.parametrize("src,message", [
    (" FOO A", "t.asm:1:2: unknown mnemonic FOO"),
    ("\tLD (BC),B", "t.asm:1:10: bad operand 'B' for LD"),
    (" LD A,B,C", "t.asm:1:5: LD takes 2 operand(s), not 3"),
    (" LD A,UNDEF", "t.asm:1:7: undefined symbol UNDEF"),
    ("X: NOP\nX: NOP", "t.asm:2:1: duplicate symbol X (first defined on line 1)"),
    ("X EQU 1\nX EQU 2", "t.asm:2:1: duplicate symbol X (first defined on line 1)"),
    (" LD A,300", "t.asm:1:7: value 300 out of range for an 8-bit operand (-128..255)"),
    (" LD (IX+200),A", "t.asm:1:8: value 200 out of range for an index displacement (-128..127)"),
    (" OUT (256),A", "t.asm:1:7: value 256 out of range for a port address (0..255)"),
    (" LD HL,70000", "t.asm:1:8: value 70000 out of range for a 16-bit operand (-32768..65535)"),
    (" IM 3", "t.asm:1:5: bad operand '3' for IM"),
    (" BIT 8,A", "t.asm:1:6: bad operand '8' for BIT"),
    (" JR LP\n DEFS 200\nLP: NOP", "t.asm:1:5: relative jump out of range (+200 bytes; must be -128..+127)"),
    (" DEFB 1,,2", "t.asm:1:9: missing value"),
    (" LD A,(2+3", "t.asm:1:11: missing ')'"),
    (" DEFB 'abc", "t.asm:1:7: unterminated string"),
    (" LD A,5/0", "t.asm:1:8: division by zero"),
    (" ENTRY NOWHERE", "t.asm:1:8: undefined symbol NOWHERE in ENTRY"),
    (" DEFS FWD\nFWD EQU 2", "t.asm:1:7: DEFS size must be defined before it is used"),
    ("LP: NOP\n LD A,L1+LP", "t.asm:2:7: undefined symbol L1"),
    ("D: NOP", "t.asm:1:1: D is a register name, not a symbol"),
    (" DATA\nDD1: DEFS 1\n REL\n LD A,DD1", "t.asm:4:7: an 8-bit operand cannot be data-relative (DD1): only 16-bit operands are relocatable"),
    (" DATA\nD1: DEFS 1\n REL\n JR D1", "t.asm:4:5: relative jump from the code-relative segment to a data-relative address"),
    (" ORG 10H", "t.asm:1:6: ORG 0010H lies below the code origin 7000H (--org)"),
    ("B EQU 1", "t.asm:1:1: B is a register name, not a symbol"),
    (" COMMON", "t.asm:1:2: COMMON is not supported (one module: code and data segments only)"),
])
def test_error_messages(src, message):
    org = 0x7000 if "ORG" in src else 0
    with pytest.raises(UserError) as info:
        assemble_source(src + "\n END\n", filename="t.asm", org=org)
    assert str(info.value) == message
    assert "\n" not in str(info.value)


def test_missing_end_is_a_warning():
    p = assemble_source(" NOP\n NOP\n", filename="t.asm")
    assert p.code == b"\0\0"
    assert p.warnings == ["t.asm:2:1: warning: no END statement; assembled to the end of the file"]


def test_lines_after_end_are_ignored():
    assert assemble_source(" NOP\n END\n this is not Z-80\n").code == b"\0"


def test_code_and_data_overlap_is_an_error():
    with pytest.raises(UserError, match="overlaps the code"):
        assemble_source(" NOP\n NOP\n DATA\n DEFS 4\n END\n", data_org=1)


# -- the command line -------------------------------------------------------

def test_cli_writes_outputs(tmp_path):
    out, lst, sym = tmp_path / "d.bin", tmp_path / "d.lst", tmp_path / "d.sym"
    rc = mm5_main(["asm", str(asm.source_path()), "-o", str(out), "--org", "7000H",
                   "-D", "PORT=098H", "--listing", str(lst), "--symbols", str(sym)])
    assert rc == 0
    data = out.read_bytes()
    assert len(data) == 228 and data[0x8D:0x8F] == bytes([0x3E, 0x9E])
    assert "Program Length 00BC (188)" in lst.read_text()
    symbols = sym.read_text()
    assert "PORT             EQU 0098H" in symbols and "STEP             EQU 7000H" in symbols
    # the symbols file assembles: it is a list of EQUs
    assert assemble_source(symbols + " END\n").symbols["TABP"] == 0x70B4


def test_cli_error_writes_nothing_and_no_traceback(tmp_path):
    src = tmp_path / "bad.asm"
    src.write_text(" NOP\n LD A,NOWHERE\n END\n")
    out = tmp_path / "bad.bin"
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "assemble.py"), str(src),
                           "-o", str(out)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr == f"assemble.py: error: {src}:2:7: undefined symbol NOWHERE\n"
    assert not out.exists()
    assert os.listdir(tmp_path) == ["bad.asm"]  # no temp file left either
    out.write_bytes(b"old")
    assert mm5_main(["asm", str(src), "-o", str(out)]) == 2
    assert out.read_bytes() == b"old"


@pytest.mark.parametrize("argv,message", [
    (["--org", "12ZZ"], "--org: not an address: '12ZZ'"),
    (["--org", "70000"], "--org: address '70000' is outside 0000H-FFFFH"),
    (["-D", "PORT=xyz"], "-D PORT=xyz: bad value 'xyz'"),
])
def test_cli_bad_arguments(tmp_path, capsys, argv, message):
    rc = mm5_main(["asm", str(asm.source_path()), "-o", str(tmp_path / "x.bin")] + argv)
    assert rc == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x.bin").exists()


def test_cached_assembly_is_reused_and_follows_edits(tmp_path, monkeypatch):
    from tools import assemble as assembler

    monkeypatch.setattr(assembler, "_ASSEMBLED", {})
    monkeypatch.setattr(assembler, "ASSEMBLED_CACHE_SIZE", 2)
    src = tmp_path / "p.asm"
    src.write_text(" LD A,PORT\n")
    first = assembler.assemble_file_cached(src, {"PORT": 0x98}, 0x7F00)
    assert assembler.assemble_file_cached(src, {"PORT": 0x98}, 0x7F00) is first
    assert first.flat_image() == bytes([0x3E, 0x98])
    other_port = assembler.assemble_file_cached(src, {"PORT": 0xB8}, 0x7F00)
    assert other_port.flat_image() == bytes([0x3E, 0xB8])
    src.write_text(" LD A,PORT+1\n")                 # an edited source is assembled again
    assert assembler.assemble_file_cached(src, {"PORT": 0x98}, 0x7F00).flat_image() == bytes([0x3E, 0x99])
    assert len(assembler._ASSEMBLED) == 2             # bounded: the oldest went
