"""emu/z80/disasm.py and mm5 disasm."""

from __future__ import annotations

import asm
from emu.cli import main as mm5_main
from emu.z80.disasm import disassemble, disassemble_one, format_line, listing
from tools.assemble import assemble_file, assemble_source


def test_disassemble_block_of_the_driver():
    p = assemble_file(asm.source_path(), org=0x7000)
    decoded = disassemble(p.code, 0x7000)
    assert sum(d.length for d in decoded) == 188
    assert [d.addr for d in decoded][:3] == [0x7000, 0x7002, 0x7005]
    assert decoded[0].text == "LD B,06H" and decoded[2].text == "LD (70E2H),HL"
    # the text of the whole block reassembles to the code
    source = "".join(f" {d.text}\n" for d in decoded) + " END\n"
    assert assemble_source(source, org=0x7000).code == p.code


def test_format_line_and_tstates():
    d = disassemble(bytes([0x10, 0xFE]), 0x100)[0]
    assert format_line(d) == "0100  10FE      DJNZ 0100H              ; 13/8 T"
    ed = disassemble(bytes([0xED, 0x4C]), 0)[0]
    assert format_line(ed).endswith("; 8 T; undocumented: NEG (duplicate of ED 44)")


def test_truncated_instruction_at_block_end():
    d = disassemble(bytes([0x00, 0x21, 0x34]), 0)
    assert [x.text for x in d] == ["NOP", "DEFB 21H,34H"]


def test_disassemble_one_reads_memory_directly():
    memory = bytearray(65536)
    memory[0xFFFF] = 0xC3  # JP nn wrapping round to 0000
    memory[0:2] = b"\x34\x12"
    d = disassemble_one(memory, 0xFFFF)
    assert d.text == "JP 1234H" and d.length == 3 and d.tstates == 10


def test_mm5_disasm(tmp_path, capsys):
    p = assemble_file(asm.source_path(), org=0x7000)
    path = tmp_path / "d.bin"
    path.write_bytes(p.flat_image())
    assert mm5_main(["disasm", str(path), "--org", "7000H", "--length", "188"]) == 0
    out = capsys.readouterr().out
    assert out == listing(p.code, 0x7000)
    lines = out.splitlines()
    # TABP (1,5,4,6,2,0AH,8,9) read as code
    assert [line[:36].rstrip() for line in lines[-5:]] == [
        "70B4  010504    LD BC,0405H", "70B7  0602      LD B,02H", "70B9  0A        LD A,(BC)",
        "70BA  08        EX AF,AF'", "70BB  09        ADD HL,BC"]
    assert mm5_main(["disasm", str(tmp_path / "missing.bin")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_ignored_prefix_goes_with_its_opcode():
    memory = bytearray(65536)
    memory[0:3] = bytes([0xDD, 0x20, 0xFE])  # DD + JR NZ: 4 T more, both counts
    d = disassemble_one(memory, 0)
    assert (d.length, d.tstates, d.tstates_taken) == (3, 4 + 7, 4 + 12)
    assert d.text == "DEFB 0DDH,20H,0FEH" and d.note == "IX prefix ignored by the next opcode: JR NZ,0001H"
    assert assemble_source(f" {d.text}\n END\n").code == bytes(memory[0:3])
    memory[0:3] = bytes([0xFD, 0xDD, 0x09])  # a prefix before a prefix stays alone
    assert [x.text for x in disassemble(bytes(memory[0:3]))] == ["DEFB 0FDH", "ADD IX,BC"]
