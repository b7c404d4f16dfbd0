"""TRS-80 /CMD load modules (LDOS Quarterly, April 1982; xtrs load_cmd.c; MAME trs80_quik.cpp).

A /CMD file is a sequence of records ``type, length, payload``:

* 01 load block: ``01 len lo hi data...``; the data length is len - 2 taken
  mod 256, so len 02 means 256 data bytes, 00 means 254 and 01 means 255;
* 02 transfer address: ``02 02 lo hi``; it ends the load;
* 03 end of file without a transfer address;
* 05 module name and 1F copyright: skipped;
* any other type is not a load module record we can honour: an error.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from emu.common.errors import UserError

LOAD_BLOCK = 0x01
TRANSFER = 0x02
END_NO_TRANSFER = 0x03
SKIPPED_RECORDS = {0x05: "module name", 0x1F: "copyright"}


@dataclass
class CmdImage:
    blocks: list[tuple[int, bytes]] = field(default_factory=list)   # (address, data)
    entry: int | None = None
    name: str | None = None


def parse_cmd(data: bytes, where: str = "/CMD file") -> CmdImage:
    """Parse a /CMD image; any malformed record is one clear error naming ``where`` and the offset."""
    image = CmdImage()
    offset = 0
    while offset < len(data):
        kind = data[offset]
        if offset + 1 >= len(data):
            raise UserError(f"{where}: offset {offset}: record type {kind:02X}H has no length byte")
        length = data[offset + 1]
        body = offset + 2
        if kind == LOAD_BLOCK:
            count = length - 2 if length > 2 else length + 254   # 02 -> 256, 00 -> 254, 01 -> 255
            end = body + 2 + count
            if end > len(data):
                raise UserError(f"{where}: offset {offset}: load block of {count} bytes "
                                f"is cut short at the end of the file")
            addr = data[body] | data[body + 1] << 8
            if addr + count > 0x10000:
                # refused on every machine (a loader that wrapped to 0000H would
                # write over the ROM's place on the Model I)
                raise UserError(f"{where}: offset {offset}: load block of {count} bytes at "
                                f"{addr:04X}H runs past FFFFH")
            image.blocks.append((addr, bytes(data[body + 2:end])))
            offset = end
        elif kind == TRANSFER:
            if body + 2 > len(data):
                raise UserError(f"{where}: offset {offset}: transfer record is cut short")
            image.entry = data[body] | data[body + 1] << 8
            return image
        elif kind == END_NO_TRANSFER:
            return image
        elif kind in SKIPPED_RECORDS:
            if body + length > len(data):
                raise UserError(f"{where}: offset {offset}: {SKIPPED_RECORDS[kind]} record is cut short")
            if kind == 0x05:
                image.name = bytes(data[body:body + length]).decode("ascii", "replace")
            offset = body + length
        else:
            raise UserError(f"{where}: offset {offset}: record type {kind:02X}H is not a load "
                            "block (01H), transfer (02H) or end (03H) record")
    if not image.blocks:
        raise UserError(f"{where}: no load block (01H) records: not a /CMD file")
    return image
