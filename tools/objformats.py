"""Object file formats: flat binary, Intel HEX, TRS-80 /CMD, TRS-80 SYSTEM tape.

The /CMD and CAS layouts follow ../shared/reference/trs80-model1-notes.md
section 3 (xtrs load_cmd.c / LDOS Quarterly; trs-80.com "Tape and File
Formats").  Every function takes ``segments``: a list of ``(address, bytes)``
runs to load, in address order.
"""

from __future__ import annotations

CMD_LOAD = 0x01       # 01 len addrLo addrHi data...  (len = data length + 2, mod 256)
CMD_TRANSFER = 0x02   # 02 02 lo hi: the entry address; ends the load
CMD_MAX_DATA = 256

CAS_LEADER_ZEROS = 256  # "256 zeroes followed by a A5 (sync byte)"
CAS_SYNC = 0xA5
CAS_NAME = 0x55       # 55 + 6-character name
CAS_BLOCK = 0x3C      # 3C len addrLo addrHi data checksum (len 00 = 256)
CAS_ENTRY = 0x78      # 78 lo hi
CAS_MAX_DATA = 256

HEX_RECORD_DATA = 16


def _chunks(segments, size):
    for addr, data in segments:
        for i in range(0, len(data), size):
            yield addr + i, data[i:i + size]


def intel_hex(segments, entry: int | None = None) -> bytes:
    """Intel HEX: 00 data records of up to 16 bytes, an optional 05 start
    linear address record (the entry), and the 01 end record."""
    lines = []

    def record(rtype, addr, payload):
        body = bytes([len(payload), (addr >> 8) & 0xFF, addr & 0xFF, rtype]) + payload
        check = (-sum(body)) & 0xFF
        lines.append(":" + body.hex().upper() + f"{check:02X}")

    for addr, chunk in _chunks(segments, HEX_RECORD_DATA):
        record(0x00, addr, bytes(chunk))
    if entry is not None:
        record(0x05, 0, entry.to_bytes(4, "big"))
    record(0x01, 0, b"")
    return ("\n".join(lines) + "\n").encode("ascii")


def trs80_cmd(segments, entry: int) -> bytes:
    """A /CMD load module: 01 load records of up to 256 bytes, then 02 02 lo hi."""
    out = bytearray()
    for addr, chunk in _chunks(segments, CMD_MAX_DATA):
        out += bytes([CMD_LOAD, (len(chunk) + 2) & 0xFF, addr & 0xFF, (addr >> 8) & 0xFF])
        out += chunk
    out += bytes([CMD_TRANSFER, 0x02, entry & 0xFF, (entry >> 8) & 0xFF])
    return bytes(out)


def cas_name(name: str) -> bytes:
    """Six upper-case ASCII characters, space padded (zmac ``casname``)."""
    clean = "".join(c for c in name.upper() if c.isascii() and c.isalnum())[:6]
    return clean.ljust(6).encode("ascii")


def trs80_system_tape(segments, entry: int, name: str) -> bytes:
    """A Level II SYSTEM tape image (.CAS, 500 baud byte stream)."""
    out = bytearray(CAS_LEADER_ZEROS)
    out.append(CAS_SYNC)
    out.append(CAS_NAME)
    out += cas_name(name)
    for addr, chunk in _chunks(segments, CAS_MAX_DATA):
        lo, hi = addr & 0xFF, (addr >> 8) & 0xFF
        out += bytes([CAS_BLOCK, len(chunk) & 0xFF, lo, hi])
        out += chunk
        # checksum: low 8 bits of the sum of the address bytes and the data
        out.append((lo + hi + sum(chunk)) & 0xFF)
    out += bytes([CAS_ENTRY, entry & 0xFF, (entry >> 8) & 0xFF])
    return bytes(out)
