"""/CMD, CAS and Intel HEX output, read back by parsers written from the format
descriptions in ../shared/reference/trs80-model1-notes.md section 3."""

from __future__ import annotations

import pytest

import asm
from emu.cli import main as mm5_main
from tools.assemble import assemble_file, assemble_source, output_bytes


def parse_cmd(data: bytes):
    """LDOS /CMD: 01 len lo hi data (count = len - 2, <= 0 -> += 256); 02 02 lo hi."""
    memory, records, i = {}, [], 0
    while True:
        rtype, length = data[i], data[i + 1]
        if rtype == 0x02:
            assert length == 2
            entry = data[i + 2] | data[i + 3] << 8
            assert i + 4 == len(data), "the transfer record ends the file"
            return memory, records, entry
        assert rtype == 0x01, f"unexpected record type {rtype:02X}"
        count = length - 2
        if count <= 0:
            count += 256
        addr = data[i + 2] | data[i + 3] << 8
        payload = data[i + 4:i + 4 + count]
        assert len(payload) == count
        records.append((length, addr, count))
        for k, b in enumerate(payload):
            memory[addr + k] = b
        i += 4 + count


def parse_cas(data: bytes):
    """SYSTEM tape: 256 x 00, A5, 55 + 6-char name, 3C len lo hi data checksum ..., 78 lo hi."""
    assert data[:256] == bytes(256)
    assert data[256] == 0xA5 and data[257] == 0x55
    name = data[258:264].decode("ascii")
    memory, i = {}, 264
    while data[i] == 0x3C:
        count = data[i + 1] or 256
        lo, hi = data[i + 2], data[i + 3]
        payload = data[i + 4:i + 4 + count]
        checksum = data[i + 4 + count]
        assert checksum == (lo + hi + sum(payload)) & 0xFF, "block checksum"
        for k, b in enumerate(payload):
            memory[(hi << 8 | lo) + k] = b
        i += 5 + count
    assert data[i] == 0x78
    entry = data[i + 1] | data[i + 2] << 8
    assert i + 3 == len(data)
    return name, memory, entry


def parse_hex(text: str):
    memory, start = {}, None
    lines = text.strip().splitlines()
    for line in lines:
        assert line[0] == ":"
        raw = bytes.fromhex(line[1:])
        assert sum(raw) & 0xFF == 0, f"checksum of {line}"
        count, addr, rtype = raw[0], raw[1] << 8 | raw[2], raw[3]
        payload = raw[4:4 + count]
        assert len(payload) == count
        if rtype == 0:
            for k, b in enumerate(payload):
                memory[addr + k] = b
        elif rtype == 5:
            start = int.from_bytes(payload, "big")
    assert lines[-1] == ":00000001FF"
    return memory, start


def _driver(org=0x7000):
    return assemble_file(asm.source_path(), org=org)


def test_cmd_of_the_driver():
    p = _driver()
    data = output_bytes(p, "cmd", "driver")
    assert data[:4] == bytes([0x01, 188 + 2, 0x00, 0x70])
    memory, records, entry = parse_cmd(data)
    assert records == [(190, 0x7000, 188)]
    assert bytes(memory[0x7000 + k] for k in range(188)) == p.code
    assert entry == 0x7000  # ENTRY STEP
    assert data[-4:] == bytes([0x02, 0x02, 0x00, 0x70])


@pytest.mark.parametrize("size,lengths", [
    (254, [0x00]), (255, [0x01]), (256, [0x02]), (257, [0x02, 0x03]), (600, [0x02, 0x02, 0x5A]),
])
def test_cmd_length_byte_rule(size, lengths):
    lines = "".join(f" DEFB {i & 0xFF}\n" for i in range(size))
    p = assemble_source("S:\n" + lines + " END S+5\n", org=0x5200)
    memory, records, entry = parse_cmd(output_bytes(p, "cmd", "t"))
    assert [r[0] for r in records] == lengths
    assert [memory[0x5200 + i] for i in range(size)] == [i & 0xFF for i in range(size)]
    assert entry == 0x5205


def test_cmd_skips_defs_gaps():
    p = assemble_source(" NOP\n DEFS 10\n DEFB 7\n END\n", org=0x6000)
    memory, records, entry = parse_cmd(output_bytes(p, "cmd", "t"))
    assert records == [(3, 0x6000, 1), (3, 0x600B, 1)]
    assert entry == 0x6000  # no END address, no ENTRY: the origin


def test_cas_of_the_driver():
    p = _driver()
    name, memory, entry = parse_cas(output_bytes(p, "cas", "driver"))
    assert name == "DRIVER"
    assert bytes(memory[0x7000 + k] for k in range(188)) == p.code
    assert entry == 0x7000


def test_cas_long_block_and_name_padding():
    p = assemble_source(" DEFS 300,0E5H\n END 1234H\n", org=0x4000)
    data = output_bytes(p, "cas", "ab")
    name, memory, entry = parse_cas(data)
    assert name == "AB    " and entry == 0x1234
    assert data[264:268] == bytes([0x3C, 0x00, 0x00, 0x40])  # 00 = 256 bytes
    assert len(memory) == 300 and set(memory.values()) == {0xE5}


def test_intel_hex_of_the_driver():
    p = _driver()
    memory, start = parse_hex(output_bytes(p, "hex", "driver").decode("ascii"))
    assert bytes(memory[0x7000 + k] for k in range(188)) == p.code
    assert len(memory) == 188 and start == 0x7000


def test_cli_formats(tmp_path):
    for fmt in ("bin", "hex", "cmd", "cas"):
        out = tmp_path / f"d.{fmt}"
        assert mm5_main(["asm", str(asm.source_path()), "-o", str(out), "--format", fmt,
                         "--org", "7000H"]) == 0
        assert out.read_bytes() == output_bytes(_driver(), fmt, "driver")
