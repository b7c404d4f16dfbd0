"""/CMD load modules: 01 blocks with the len-2 mod 256 rule, 02 transfer (trs80-model1-notes.md section 3)."""

import pytest

from emu.common.errors import UserError
from emu.trs80.cmdfile import parse_cmd


def test_blocks_and_transfer():
    data = (bytes([0x05, 0x03]) + b"ABC"                  # module name
            + bytes([0x01, 0x05, 0x00, 0x42, 0x3E, 0x07, 0x76])   # 3 bytes at 4200H
            + bytes([0x01, 0x03, 0x10, 0x43, 0xAA])               # 1 byte at 4310H
            + bytes([0x02, 0x02, 0x00, 0x42])
            + b"trailing junk is not read")
    image = parse_cmd(data)
    assert image.blocks == [(0x4200, b"\x3E\x07\x76"), (0x4310, b"\xAA")]
    assert image.entry == 0x4200 and image.name == "ABC"


@pytest.mark.parametrize("length_byte, count", [(0x02, 256), (0x00, 254), (0x01, 255), (0xFF, 253)])
def test_block_length_rule(length_byte, count):
    data = bytes([0x01, length_byte, 0x00, 0x50]) + bytes(range(256))[:count] + bytes([0x03, 0x00])
    image = parse_cmd(data)
    assert len(image.blocks[0][1]) == count and image.entry is None


@pytest.mark.parametrize("data, message", [
    (bytes([0x01, 0x10, 0x00, 0x42, 0x00]), "cut short"),
    (bytes([0x01]), "no length byte"),
    (bytes([0x07, 0x02, 0, 0]), "record type 07H"),
    (bytes([0x1F, 0x00]), "no load block"),
    (bytes([0x02, 0x02, 0x00]), "transfer record is cut short"),
])
def test_malformed_files_are_one_clear_error(data, message):
    with pytest.raises(UserError, match=message) as info:
        parse_cmd(data, "prog.cmd")
    assert str(info.value).startswith("prog.cmd: ")
