"""The disassembler: emu/z80/isa.py read backwards.

``disassemble_one`` is the per-instruction call for a tracer; ``disassemble``
walks a block; ``listing`` prints a block with addresses and bytes.  Every
text it produces assembles back to the same bytes with tools/assemble.py
(the undocumented duplicates print as ``DEFB`` with a note of what they do).
"""

from __future__ import annotations

from emu.z80.isa import Decoded, decode, defb_text

ADDRESS_SPACE = 0x10000


def disassemble_one(memory, addr: int) -> Decoded:
    """The instruction the CPU executes at ``addr`` of a 64K memory.

    Like :func:`emu.z80.isa.decode`, except that a DD/FD prefix the next
    opcode ignores is taken together with that opcode, as the CPU (and
    SingleStepTests, e.g. ``dd_00`` = 8 T) runs them: ``DEFB 0DDH,00H``,
    4 T more than the opcode alone.  A prefix followed by another DD/FD stays
    on its own (4 T).
    """
    d = decode(memory, addr)
    if d.encoding is not None or memory[(addr + 1) & 0xFFFF] in (0xDD, 0xFD):
        return d
    inner = decode(memory, addr + 1)
    data = d.data + inner.data
    taken = None if inner.tstates_taken is None else d.tstates + inner.tstates_taken
    return Decoded(d.addr, len(data), data, defb_text(data), d.tstates + inner.tstates, taken,
                   None, f"{d.note}: {inner.text}", inner.fields)


def disassemble(data: bytes, org: int = 0, length: int | None = None) -> list[Decoded]:
    """Decode ``data`` loaded at ``org``.  An instruction that would run past
    the end of the block is shown as ``DEFB`` of the bytes that remain."""
    if length is not None:
        data = data[:length]
    memory = bytearray(ADDRESS_SPACE)
    end = org + len(data)
    if end > ADDRESS_SPACE:
        raise ValueError(f"{len(data)} bytes from {org:04X}H pass the 64K address space")
    memory[org:end] = data
    out = []
    addr = org
    while addr < end:
        d = disassemble_one(memory, addr)
        if addr + d.length > end:
            rest = bytes(memory[addr:end])
            d = Decoded(addr, len(rest), rest, defb_text(rest), 0, None, None,
                        "truncated instruction at the end of the block")
        out.append(d)
        addr += d.length
    return out


def format_line(d: Decoded) -> str:
    """``0005  222600    LD (0026H),HL   ; 16 T`` (taken/not-taken as 13/8 T)."""
    t = "" if d.encoding is None and not d.tstates else (
        f"{d.tstates_taken}/{d.tstates} T" if d.tstates_taken is not None else f"{d.tstates} T")
    comment = "; ".join(x for x in (t, d.note) if x)
    text = f"{d.addr:04X}  {d.data.hex().upper():<8}  {d.text}"
    return f"{text:<40}; {comment}" if comment else text


def listing(data: bytes, org: int = 0, length: int | None = None) -> str:
    return "\n".join(format_line(d) for d in disassemble(data, org, length)) + "\n"
