"""One symbol-file reader (emu/common/symbols.py) behind mm5 run, trace and disasm --symbols.

The drift test runs every file below through ``mm5 run --symbols`` and
``mm5 disasm --symbols``: both must accept it, or both refuse it with the same
message.  A second reader creeping back into either command fails it."""

from __future__ import annotations

import pytest

from emu.cli import main
from emu.common.errors import UserError
from emu.common.symbols import MAX_SYMBOL_FILE_BYTES, parse_symbols, read_symbol_file
from emu.debugger import SourceMap

PROGRAM = bytes([0x3E, 0x05, 0x3C, 0x76])      # LD A,5 / INC A / HALT at 7000H

#: (file text, None if accepted else the message's distinctive part)
CASES = [
    ("", None),                                                        # empty: no symbols
    ("\n\n   \n", None),
    ("; only a comment\n", None),
    ("START            EQU 7000H   ; code-relative 7000'\n", None),   # mm5 asm --symbols
    ("START: EQU 7000H\n", None),
    ("START = 7000H\n", None),
    ("START=7000H\n", None),
    ("start defl 0x7000\n", None),
    ("START SET 28672\n", None),
    ("START 7000H\n", None),                                           # NAME value
    ("7000H START\n", None),                                           # value NAME
    ("$7002 HALTS\n", None),
    ("TOP EQU 0FFFFH\n", None),
    ("ZERO EQU 0\n", None),
    ("A EQU 1\nA EQU 1\n", None),                                      # the same twice: harmless
    ("TOP EQU 10000H\n", "s.sym:1: TOP = 10000H is outside 0000H-FFFFH"),
    ("A EQU 1\nA EQU 2\n", "s.sym:2: A = 0002H, but line 1 gave it 0001H"),
    ("START EQU 7000H\nthis is not a symbol\n", "s.sym:2: not a symbol line"),
    ("START EQU 70G0H\n", "s.sym:1: '70G0H' is not a number (for START)"),
    ("9START EQU 7000H\n", "s.sym:1: '9START' is not a symbol name"),
    ("EQU 7000H\n", "s.sym:1: not a symbol line"),
    ("START\n", "s.sym:1: not a symbol line"),
    ("START EQU\n", "s.sym:1: not a symbol line"),
    ("START EQU 7000H 1\n", "s.sym:1: not a symbol line"),
    ("START EQU -1\n", "s.sym:1: '-1' is not a number (for START)"),
    ("STÄRT EQU 7000H\n", "is not a symbol name"),
]


def _outcome(argv, capsys):
    status = main(argv)
    captured = capsys.readouterr()
    return status, captured.err


@pytest.mark.parametrize("text,problem", CASES)
def test_run_and_disasm_accept_and_refuse_the_same_files(tmp_path, capsys, monkeypatch, text,
                                                         problem):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.bin").write_bytes(PROGRAM)
    (tmp_path / "s.sym").write_text(text, encoding="latin-1")
    run_status, run_err = _outcome(["run", "p.bin", "--org", "7000H", "--symbols", "s.sym"],
                                   capsys)
    disasm_status, disasm_err = _outcome(["disasm", "p.bin", "--org", "7000H",
                                          "--symbols", "s.sym"], capsys)
    trace_status, trace_err = _outcome(["trace", "p.bin", "--org", "7000H",
                                        "--symbols", "s.sym"], capsys)
    if problem is None:
        assert (run_status, disasm_status, trace_status) == (0, 0, 0), (run_err, disasm_err)
    else:
        assert run_status == disasm_status == trace_status == 2
        assert problem in run_err
        assert run_err.split("error: ", 1)[1] == disasm_err.split("error: ", 1)[1] \
            == trace_err.split("error: ", 1)[1]


def test_both_commands_see_the_same_names(tmp_path, capsys, monkeypatch):
    """A name read from a variant line labels the disassembly and stops the run."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.bin").write_bytes(PROGRAM)
    (tmp_path / "s.sym").write_text("7002H BUMP\nLAST: EQU 7003H ; code-relative\n")
    assert main(["disasm", "p.bin", "--org", "7000H", "--symbols", "s.sym"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "BUMP:" in lines and "LAST:" in lines
    assert main(["run", "p.bin", "--org", "7000H", "--symbols", "s.sym", "--until", "BUMP"]) == 0
    assert "--until reached: PC=7002H (BUMP)" in capsys.readouterr().out


def test_the_assemblers_symbol_file_reads_back(tmp_path):
    src = tmp_path / "p.asm"
    src.write_text(" ORG 7000H\nSTART: LD A,5\nTOP EQU 0FFFFH\nZ EQU 0\nLOOP: JR LOOP\n END\n")
    assert main(["asm", str(src), "-o", str(tmp_path / "p.bin"),
                 "--symbols", str(tmp_path / "p.sym")]) == 0
    table = read_symbol_file(tmp_path / "p.sym")
    assert table.by_name() == {"START": 0x7000, "TOP": 0xFFFF, "Z": 0, "LOOP": 0x7002}
    assert [s.constant for s in table.symbols] == [False, False, True, True]   # sorted by name
    assert SourceMap.from_symbol_file(tmp_path / "p.sym").symbols == table.by_name()


def test_empty_file_is_an_empty_table():
    table = parse_symbols("", "e.sym")
    assert len(table) == 0 and table.by_name() == {} and table.by_address() == {}


def test_by_address_prefers_a_label_to_a_constant_and_the_first_label():
    table = parse_symbols("DEL EQU 0 ; absolute 0000\nZERO EQU 0 ; code-relative 0000'\n"
                          "ALSO EQU 0\nK EQU 5 ; absolute\n")
    assert table.by_address() == {0: "ZERO", 5: "K"}
    assert table.by_name() == {"DEL": 0, "ZERO": 0, "ALSO": 0, "K": 5}


def test_value_edges():
    assert parse_symbols("TOP EQU 0FFFFH\n").by_name() == {"TOP": 0xFFFF}
    assert parse_symbols("TOP EQU 65535\n").by_name() == {"TOP": 0xFFFF}
    with pytest.raises(UserError, match="outside 0000H-FFFFH"):
        parse_symbols("TOP EQU 65536\n")


def test_a_name_that_also_reads_as_a_number_is_the_name_in_name_value_order():
    # ABH is a hex number too; "ABH 0CDH": the second word is no name, so ABH is the name
    assert parse_symbols("ABH 0CDH\n").by_name() == {"ABH": 0xCD}
    assert parse_symbols("0CDH ABH\n").by_name() == {"ABH": 0xCD}
    assert parse_symbols("ABH CDH\n").by_name() == {"ABH": 0xCD}


def test_too_large_a_file_is_refused_unread(tmp_path):
    big = tmp_path / "big.sym"
    big.write_bytes(b";" * (MAX_SYMBOL_FILE_BYTES + 1))
    with pytest.raises(UserError, match="larger than"):
        read_symbol_file(big)
    exact = tmp_path / "exact.sym"
    exact.write_bytes(b";" * MAX_SYMBOL_FILE_BYTES)
    assert len(read_symbol_file(exact)) == 0


def test_unreadable_file(tmp_path):
    with pytest.raises(UserError, match="--symbols .*: cannot read it"):
        read_symbol_file(tmp_path / "missing.sym")
