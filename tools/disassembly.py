"""``mm5 disasm``'s library: a program image's listing (emu/z80/disasm.py
``listing`` over each block of a :class:`tools.objformats.LoadedImage`), with
``--data`` ranges and ``--length``, and the option values it reads.
"""

from __future__ import annotations

from emu.common.errors import UserError
from emu.common.numbers import parse_int
from emu.z80.disasm import listing


def parse_number(option: str, text: str, symbols: dict | None = None) -> int:
    """A number, or a name of ``symbols`` (address -> name), for ``option``."""
    names = {name: addr for addr, name in (symbols or {}).items()}
    if text.strip().upper() in names:
        return names[text.strip().upper()]
    try:
        return parse_int(text)
    except ValueError as exc:
        raise UserError(f"{option}: not a number: {text!r} ({exc}; e.g. 188, 0BCH, 0xBC)") from None


def parse_range(text: str, symbols: dict | None = None) -> tuple[int, int]:
    """``--data FIRST-LAST`` (inclusive; numbers or names of ``symbols``)."""
    first, sep, last = text.partition("-")
    if not sep or not first.strip() or not last.strip():
        raise UserError(f"--data: expected ADDR-ADDR (e.g. 70B4H-70BBH), not {text!r}")
    lo, hi = parse_number("--data", first, symbols), parse_number("--data", last, symbols)
    if not (0 <= lo <= hi <= 0xFFFF):
        raise UserError(f"--data: {text!r} is not a range within 0000H-FFFFH (first <= last)")
    return lo, hi


def image_listing(image, symbols: dict | None = None, data_ranges=(),
                  length: int | None = None) -> str:
    """The listing of ``image``'s blocks in address order (each headed by a
    comment when there are several), at most ``length`` bytes in all, then the
    entry of a HEX or /CMD file."""
    out = []
    remaining = length
    runs = image.merged()
    for addr, data in runs:
        if remaining is not None:
            data = data[:remaining]
            remaining -= len(data)
        if not data:
            break
        if len(runs) > 1:
            out.append(f"; {image.format} block {addr:04X}H-{addr + len(data) - 1:04X}H "
                       f"({len(data)} bytes)\n")
        out.append(listing(data, addr, None, symbols, list(data_ranges)))
    if image.entry is not None and image.format != "raw":
        out.append(f"; entry {image.entry:04X}H\n")
    return "".join(out)
