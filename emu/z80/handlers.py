"""The Z-80 handlers: generated from templates, exact to the T-state (the closure engine's core).

The CPU knows nothing of the machine around it: it sees a ``Bus`` (see
emu/z80/bus.py) and two interrupt inputs, ``int_line`` (level-triggered /INT)
and ``nmi()`` (edge-triggered /NMI).

How it is built (and why it is fast)
------------------------------------
The instruction handlers are generated from the readable templates below
(at import, or read from the disk cache of emu/common/cache.py when this
package's sources have not changed since they were generated): each group of instructions has a generator that writes the
Python source of one handler per opcode, with the registers under their own
names (``a``, ``f``, ``b`` ... ``ix``, ``sp``, ``pc``, ``wz``).  The source of
all handlers is compiled once into a factory ``build(bus)``; every Z80 object
calls it and gets its own closures, so the registers are closure cells, the
hot loop is

    for r in itertools.count(r + 1):      # r: instruction counter
        if t >= stop:
            break
        t += ops[memory[pc]]()

and each handler returns its own T-state count.  The templates never spell a
T-state count: they say ``return TSTATES`` (``TSTATES_TAKEN`` on a taken
branch or a repeating block instruction), ``IO_AT`` for the offset of a
port access and ``PREFIX_TSTATES`` for an ignored DD/FD, and the generator
fills in the instruction spec's numbers (emu/z80/isa.py: every encoding's
machine cycles; ``TABLE_ENTRIES`` per table slot), so the engine's timing is
the spec's by construction.

For other engines built from the same templates: ``HANDLERS[(table,
opcode)]`` is a :class:`Handler` with the slot's mnemonic, ``template``,
``body`` (the expanded Python statements, timing filled in), ``tstates``,
``tstates_taken`` and ``entry`` (the spec record with the machine cycles).
One table (a list of 256 closures) per prefix: unprefixed, CB, ED, DD, FD,
DDCB, FDCB.  The DD/FD tables are generated from the same templates as the
unprefixed one with HL replaced by IX/IY (H/L by IXH/IXL; (HL) by (IX+d)).
``python -m emu.z80.cpu`` prints the generated source, each table entry
commented with its opcode and mnemonic (also in ``MNEMONICS``).

Interrupts are looked at only between instructions.  Whatever may make one
acceptable (EI, RETN/RETI, HALT, raising ``int_line``, ``nmi()``) sets the
single cell ``stop`` to -1, which ends the loop above at the next boundary;
run() then decides (accept, honour the EI delay, or carry on).

Hidden state modelled (and checked by SingleStepTests, the per-opcode JSON in
../shared/conformance/singlestep): WZ (MEMPTR); Q, the latch of "flags were
written by the last instruction" that SCF/CCF read; P, "the last instruction
was LD A,I or LD A,R" (an interrupt accepted right after it clears P/V, the
NMOS bug); EI, the one-instruction delay after EI.  Those three are kept as
markers: the value of the instruction counter ``r`` when the event happened,
so an instruction that does not write flags costs nothing for Q.  ``r``
counts instructions (and interrupt responses and HALT NOP cycles), one M1
each; ``r_extra`` counts the further M1 cycles of prefixed instructions and
absorbs LD R,A, so R = r7 | ((r + r_extra) & 0x7F) (R counts M1 cycles in 7
bits; bit 7 is kept from the last LD R,A: Zilog manual, "LD R,A").

References: Zilog Z80 CPU User Manual UM0080 (instruction tables, T-states by
M-cycle, interrupt response); Sean Young, "The Undocumented Z80 Documented"
v0.91 (undocumented opcodes, bits 3/5, MEMPTR, block instruction flags, Q);
the SingleStepTests z80 data (T-states = len(cycles); port access offsets;
repeating block-instruction flag quirks).
"""

from __future__ import annotations

import inspect
import itertools
import re
from dataclasses import dataclass
from typing import Callable

from emu.z80 import core as _core
from emu.z80 import flags as _flags
from emu.z80 import isa
from emu.z80 import lookups as _lookups
from emu.z80 import sources
from emu.z80.bus import Bus

# ---------------------------------------------------------------------------
# Generator infrastructure
# ---------------------------------------------------------------------------

# Every closure cell the handlers may read or assign.
_CELLS = (
    "a f b c d e h l af_ bc_ de_ hl_ ix iy sp pc wz ireg r r_extra r7 im iff1 iff2 "
    "q_at p_at ei_at prefix_at halted halt_count t t_base stop int_line int_data nmi_pending "
    "write_floor write_ceiling hook_lo hook_hi"
).split()
_CELL_RES = [(name, re.compile(r"(?<![\w.])" + name + r"\b")) for name in _CELLS]

_TABLES = ("base", "cb", "ed", "ix", "iy", "ixcb", "iycb")


def _expand(body: str, lookups: bool = True) -> str:
    """Expand the template macros into plain Python (``lookups``: WRAP and
    WORD, an operand word and a popped one as table lookups, for a
    per-instruction handler; else as the arithmetic).

    Line macros (must stand alone on a line):
      WRITE(addr, value)  memory write honouring bus.write_floor/write_ceiling (addr: a name)
      PUSH(expr)          push a 16-bit value: SP-1 <- high byte, SP-2 <- low byte
      PUSH2(high, low)    the same from two byte expressions
      POP(name)           pop a 16-bit value into name
      POP2(high, low)     pop into two byte names
    Expression macros:
      READ(addr)    data read honouring the bus read hooks (addr: a name)
      ARG(n)        the byte at PC+n (operand fetch, never hooked)
      ARG16(n)      the little-endian word at PC+n
      DISP(n)       the signed displacement byte at PC+n
      WRAP(x + n)   x + n (or x - n) mod 10000h, x a name (lookups.WRAP_TABLES)
      WORD(hi, lo)  hi << 8 | lo, two names of bytes (lookups.WORDS)
      NEXT(n)       statement: PC += n
      FLAGS_WRITTEN statement: this instruction wrote F (the Q latch)
    """
    out = []
    above_sp = "memory[WRAP(sp + 1)]" if lookups else "memory[sp + 1]"    # (SP < FFFFh there)
    for line in body.strip("\n").split("\n"):
        indent = line[: len(line) - len(line.lstrip())]
        stripped = line.strip()
        m = re.fullmatch(r"WRITE\((\w+), (.+)\)", stripped)
        if m:
            addr, value = m.groups()
            out.append(f"{indent}if write_floor <= {addr} < write_ceiling: memory[{addr}] = {value}")
            out.append(f"{indent}else: bus_write({addr}, {value})")
            continue
        m = re.fullmatch(r"PUSH\((.+)\)", stripped)
        if m:
            out.append(f"{indent}pushed = {m.group(1)}")
            stripped = "PUSH2(pushed >> 8, pushed & 0xFF)"
        m = re.fullmatch(r"PUSH2\((.+), (.+)\)", stripped)
        if m:
            # fast path: both bytes in the direct window, no wrap at FFFFh (ceiling <= 10000h)
            high, low = m.groups()
            out.append(f"{indent}sp = WRAP(sp - 2)")
            out.append(f"{indent}if write_floor <= sp < write_ceiling - 1:")
            out.append(f"{indent}    {above_sp} = {high}")
            out.append(f"{indent}    memory[sp] = {low}")
            out.append(f"{indent}else:")
            out.append(f"{indent}    s1 = WRAP(sp + 1)")
            out.append(f"{indent}    if write_floor <= s1 < write_ceiling: memory[s1] = {high}")
            out.append(f"{indent}    else: bus_write(s1, {high})")
            out.append(f"{indent}    if write_floor <= sp < write_ceiling: memory[sp] = {low}")
            out.append(f"{indent}    else: bus_write(sp, {low})")
            continue
        m = re.fullmatch(r"POP\((\w+)\)", stripped)
        m2 = re.fullmatch(r"POP2\((\w+), (\w+)\)", stripped)
        if m or m2:
            # fast path: neither byte in the hooked range, no wrap at FFFFh
            out.append(f"{indent}if sp < 0xFFFF and (sp >= hook_hi or sp + 1 < hook_lo):")
            if m and lookups:
                out.append(f"{indent}    {m.group(1)} = WORD({above_sp}, memory[sp])")
            elif m:
                out.append(f"{indent}    {m.group(1)} = memory[sp] | memory[sp + 1] << 8")
            else:
                out.append(f"{indent}    {m2.group(2)} = memory[sp]")
                out.append(f"{indent}    {m2.group(1)} = {above_sp}")
            out.append(f"{indent}else:")
            out.append(f"{indent}    s1 = WRAP(sp + 1)")
            if m:
                out.append(f"{indent}    {m.group(1)} = READ(sp) | READ(s1) << 8")
            else:
                out.append(f"{indent}    {m2.group(2)} = READ(sp)")
                out.append(f"{indent}    {m2.group(1)} = READ(s1)")
            out.append(f"{indent}sp = WRAP(sp + 2)")
            continue
        out.append(line)
    text = "\n".join(out)
    text = re.sub(r"READ\((\w+)\)", r"(bus_read(\1) if \1 < hook_hi and \1 >= hook_lo else memory[\1])", text)
    text = re.sub(r"ARG16\((\d+)\)",
                  (lambda m: f"WORD(memory[WRAP(pc + {int(m[1]) + 1})], memory[WRAP(pc + {m[1]})])") if lookups else
                  (lambda m: f"(memory[WRAP(pc + {m[1]})] | memory[WRAP(pc + {int(m[1]) + 1})] << 8)"),
                  text)
    text = re.sub(r"ARG\((\d+)\)", r"memory[WRAP(pc + \1)]", text)
    text = re.sub(r"DISP\((\d+)\)", r"((memory[WRAP(pc + \1)] ^ 0x80) - 0x80)", text)
    text = re.sub(r"NEXT\((\d+)\)", r"pc = WRAP(pc + \1)", text)
    text = text.replace("FLAGS_WRITTEN", "q_at = r")
    text = _WRAP.sub(_wrap_lookup if lookups else r"(\1 \2 \3) & 0xFFFF", text)
    if "WRAP(" in text:
        raise AssertionError(f"a WRAP that is not WRAP(name + n) or WRAP(name - n): {text!r}")
    text = _WORD.sub(rf"{_lookups.WORDS_NAME}[\1][\2]" if lookups else r"(\1 << 8 | \2)", text)
    if "WORD(" in text:
        raise AssertionError(f"a WORD that is not WORD(high, low) of two names: {text!r}")
    return text


# The WRAP and WORD macros' lookups (emu/z80/lookups.py: the tables, their
# names, why): the per-instruction handlers (the closure engine, and the
# block engine's cold tier) run them.  A block's instructions keep the
# arithmetic (blocks.expand_checked(lookups=False)): with PC a literal
# there it folds to a constant, and the passes read it; ir.lookup_forms
# turns what is left into these lookups after them.
_WRAP = re.compile(r"WRAP\((\w+) ([+-]) (\d+)\)")
# WORD(high, low): two names, or an operand or stack byte (memory[...])
_WORD = re.compile(r"WORD\(([\w\[\]]+), ([\w\[\]]+)\)")


def _wrap_lookup(m: re.Match) -> str:
    table = _lookups.wrap_name(m[2], int(m[3]))
    if table not in _lookups.WRAP_TABLES:
        raise AssertionError(f"no wrap table for {m[0]}: add {table} to lookups.WRAP_TABLES")
    return f"{table}[{m[1]}]"


@dataclass(frozen=True)
class Handler:
    """One generated handler: table slot, mnemonic, template and its expansion.

    ``template`` is the semantics as the generator wrote it (macros READ,
    WRITE, PUSH, ... and the timing names TSTATES, TSTATES_TAKEN, IO_AT,
    PREFIX_TSTATES); ``body`` is the plain Python the engine runs (the
    statements of the handler, unindented, timing names replaced by the
    spec's numbers); ``entry`` is the spec's record of the slot
    (emu/z80/isa.py ``TABLE_ENTRIES``: machine cycles, T-states, I/O offset).
    ``params`` is "" or "ea" (the DD CB / FD CB handlers get IX+d).
    """

    table: str
    opcode: int
    name: str          # the Python function name, e.g. "base_3E"
    mnemonic: str
    template: str
    body: str
    params: str
    entry: "isa.TableEntry"

    @property
    def tstates(self) -> int | None:
        return self.entry.tstates

    @property
    def tstates_taken(self) -> int | None:
        return self.entry.tstates_taken


_TIMING_NAMES = re.compile(r"\b(TSTATES_TAKEN|TSTATES|IO_AT|PREFIX_TSTATES)\b")


def _timing(table: str, opcode: int, mnemonic: str, body: str) -> str:
    """Replace the timing names of a template by the spec's numbers."""
    entry = isa.TABLE_ENTRIES[table][opcode]
    values = {"TSTATES": entry.tstates, "TSTATES_TAKEN": entry.tstates_taken,
              "IO_AT": entry.io_at, "PREFIX_TSTATES": isa.cycles_tstates(isa.PREFIX_CYCLES)}

    def substitute(match):
        value = values[match.group(1)]
        if value is None:
            raise AssertionError(f"{table} {opcode:02X} {mnemonic}: the spec gives no {match.group(1)}")
        return str(value)

    if re.search(r"\breturn \d", body):
        raise AssertionError(f"{table} {opcode:02X} {mnemonic}: T-states as a literal; use TSTATES")
    if entry.tstates_taken is not None and entry.tstates_taken != entry.tstates \
            and "TSTATES_TAKEN" not in body and not entry.passthrough:
        raise AssertionError(f"{table} {opcode:02X} {mnemonic}: two outcomes in the spec, one in the template")
    return _TIMING_NAMES.sub(substitute, body)


def handler_def(name: str, mnemonic: str, params: str, code: str) -> str:
    """``def name(params):`` in the core's frame running ``code`` (expanded),
    commented with its mnemonic, declaring the cells it uses nonlocal: one
    handler of the closure core, or of the block core (emu/z80/blocks.py)."""
    cells = [cell for cell, pattern in _CELL_RES if pattern.search(code)]
    lines = [f"    def {name}({params}):", f"        # {mnemonic}"]
    if cells:
        lines.append("        nonlocal " + ", ".join(cells))
    lines.extend("        " + line for line in code.split("\n"))
    return "\n".join(lines)


class _Source:
    """Collects the generated handlers and the seven dispatch tables."""

    def __init__(self) -> None:
        self.defs: list[str] = []
        self.tables: dict[str, list] = {name: [None] * 256 for name in _TABLES}
        self.handlers: dict[tuple[str, int], Handler] = {}

    def handler(self, table: str, opcode: int, mnemonic: str, body: str, params: str = "") -> None:
        if self.tables[table][opcode] is not None:
            raise AssertionError(f"{table} {opcode:02X} generated twice ({mnemonic})")
        name = f"{table}_{opcode:02X}"
        code = _expand(_timing(table, opcode, mnemonic, body))
        self.defs.append(handler_def(name, mnemonic, params, code))
        self.tables[table][opcode] = (name, mnemonic)
        self.handlers[(table, opcode)] = Handler(table, opcode, name, mnemonic, body, code, params,
                                                 isa.TABLE_ENTRIES[table][opcode])


# ---------------------------------------------------------------------------
# Operand descriptors
# ---------------------------------------------------------------------------

class _R8:
    """An 8-bit register operand: its name, how to read it, how to assign it."""

    def __init__(self, name: str, get: str, put: str) -> None:
        self.name, self.get, self._put = name, get, put

    def put(self, expr: str) -> str:
        return self._put.format(expr)


class _R16:
    """A 16-bit register: read expression, assignment from a NAME, and for a
    pair of 8-bit registers (BC, DE, HL, AF) the names of its two halves."""

    def __init__(self, name: str, get: str, put: str, hi: str | None = None, lo: str | None = None) -> None:
        self.name, self.get, self._put = name, get, put
        self.hi, self.lo = hi, lo

    def put(self, value_name: str) -> str:
        return self._put.format(v=value_name)


def _pair(hi: str, lo: str) -> _R16:
    return _R16((hi + lo).upper(), f"WORD({hi}, {lo})", f"{hi} = {{v}} >> 8; {lo} = {{v}} & 0xFF", hi, lo)


def _store_word(reg: _R16) -> str:
    """Store reg at ea (low byte first), WZ = ea+1: LD (nn),rr."""
    if reg.hi:
        low, high = reg.lo, reg.hi
        prologue = ""
    else:
        low, high = "v & 0xFF", "v >> 8"
        prologue = f"v = {reg.get}\n"
    return f"{prologue}WRITE(ea, {low})\nwz = WRAP(ea + 1)\nWRITE(wz, {high})"


def _load_word(reg: _R16) -> str:
    """Load reg from ea, WZ = ea+1: LD rr,(nn)."""
    if reg.hi:
        return f"{reg.lo} = READ(ea)\nwz = WRAP(ea + 1)\n{reg.hi} = READ(wz)"
    return f"v = READ(ea)\nwz = WRAP(ea + 1)\nv |= READ(wz) << 8\n{reg.put('v')}"


_A = _R8("A", "a", "a = {}")
_REG8 = [_R8(n.upper(), n, n + " = {}") for n in "bcdehl"] + [None, _A]   # rrr field; 6 = (HL)
_BC, _DE, _HL = _pair("b", "c"), _pair("d", "e"), _pair("h", "l")
_SP = _R16("SP", "sp", "sp = {v}")
_AF = _pair("a", "f")

# Condition codes by the ccc field: (mnemonic, python test true when taken)
_CONDITIONS = [("NZ", "not f & 0x40"), ("Z", "f & 0x40"), ("NC", "not f & 0x01"), ("C", "f & 0x01"),
               ("PO", "not f & 0x04"), ("PE", "f & 0x04"), ("P", "not f & 0x80"), ("M", "f & 0x80")]


class _Ctx:
    """Unprefixed (HL) or DD/FD (IX/IY) flavour of the base table."""

    def __init__(self, xy: str | None) -> None:
        self.xy = xy
        self.table = "base" if xy is None else xy
        self.plen = 0 if xy is None else 1       # prefix bytes before the opcode
        if xy is None:
            self.hl = _HL
            self.reg8 = _REG8
        else:
            self.hl = _R16(xy.upper(), xy, xy + " = {v}")
            self.reg8 = list(_REG8)
            self.reg8[4] = _R8(xy.upper() + "H", f"({xy} >> 8)", xy + " = (" + xy + " & 0xFF) | ({}) << 8")
            self.reg8[5] = _R8(xy.upper() + "L", f"({xy} & 0xFF)", xy + " = (" + xy + " & 0xFF00) | ({})")
        self.rp = [_BC, _DE, self.hl, _SP]       # pp field of LD rr,nn / INC rr / ADD HL,rr
        self.rp2 = [_BC, _DE, self.hl, _AF]      # qq field of PUSH/POP

    @property
    def prefix(self) -> str:
        return "" if self.xy is None else ("DD " if self.xy == "ix" else "FD ")

    def mem_operand(self, disp_at: int) -> tuple[str, str]:
        """(mnemonic, statement computing `ea`) for (HL), or for (IX+d) with
        the displacement at PC+disp_at.  (IX+d) also sets WZ = IX+d
        (Undocumented Z80 Documented, "MEMPTR"; conformance data)."""
        if self.xy is None:
            return "(HL)", "ea = WORD(h, l)"
        return f"({self.xy.upper()}+d)", f"ea = wz = ({self.xy} + DISP({disp_at})) & 0xFFFF"


# ---------------------------------------------------------------------------
# Unprefixed table and its DD/FD forms
# ---------------------------------------------------------------------------

def _gen_loads(src: _Source, ctx: _Ctx) -> None:
    # 8-bit loads                     encoding              SZ5H3PNC  T (M-cycles)
    # LD r,r'                         01rrrsss              ........   4 = 4
    # LD r,(HL)                       01rrr110              ........   7 = 4,3
    # LD (HL),r                       01110rrr              ........   7 = 4,3
    # LD r,n                          00rrr110 nn           ........   7 = 4,3
    # LD (HL),n                       00110110 nn           ........  10 = 4,3,3
    # LD r',r'' (r = IXH/IXL)         DD 01rrrsss           ........   8 = 4,4
    # LD r,(IX+d)                     DD 01rrr110 dd        ........  19 = 4,4,3,5,3
    # LD (IX+d),r                     DD 01110rrr dd        ........  19 = 4,4,3,5,3
    # LD r,n (r = IXH/IXL)            DD 00rrr110 nn        ........  11 = 4,4,3
    # LD (IX+d),n                     DD 00110110 dd nn     ........  19 = 4,4,3,5,3
    # LD A,(BC) / LD A,(DE)           000x1010              ........   7 = 4,3   WZ = rr+1
    # LD (BC),A / LD (DE),A           000x0010              ........   7 = 4,3   WZ = A:(rr+1)low
    # LD A,(nn)                       00111010 nn nn        ........  13 = 4,3,3,3  WZ = nn+1
    # LD (nn),A                       00110010 nn nn        ........  13 = 4,3,3,3  WZ = A:(nn+1)low
    p = ctx.plen
    for dst_code in range(8):
        for src_code in range(8):
            opcode = 0x40 | dst_code << 3 | src_code
            if opcode == 0x76:
                continue                                   # HALT
            if dst_code == 6 or src_code == 6:
                mem, ea_stmt = ctx.mem_operand(p + 1)
                # with (IX+d) the other operand is the real H/L (Undocumented Z80 Documented, "DD prefix")
                if src_code == 6:
                    dst = _REG8[dst_code]
                    body = f"{ea_stmt}\n{dst.put('READ(ea)')}\nNEXT({p + 2 if ctx.xy else 1})\nreturn TSTATES"
                    mnem = f"LD {dst.name},{mem}"
                else:
                    reg = _REG8[src_code]
                    body = f"{ea_stmt}\nWRITE(ea, {reg.get})\nNEXT({p + 2 if ctx.xy else 1})\nreturn TSTATES"
                    mnem = f"LD {mem},{reg.name}"
            else:
                dst, srcr = ctx.reg8[dst_code], ctx.reg8[src_code]
                if ctx.xy and dst is _REG8[dst_code] and srcr is _REG8[src_code]:
                    continue                               # unaffected by the prefix
                body = f"{dst.put(srcr.get)}\nNEXT({p + 1})\nreturn TSTATES"
                mnem = f"LD {dst.name},{srcr.name}"
            src.handler(ctx.table, opcode, ctx.prefix + mnem, body)
    for code in range(8):
        opcode = 0x06 | code << 3
        if code == 6:
            mem, ea_stmt = ctx.mem_operand(p + 1)
            n_at = p + 2 if ctx.xy else 1
            body = f"{ea_stmt}\nWRITE(ea, ARG({n_at}))\nNEXT({n_at + 1})\nreturn TSTATES"
            src.handler(ctx.table, opcode, ctx.prefix + f"LD {mem},n", body)
            continue
        reg = ctx.reg8[code]
        if ctx.xy and reg is _REG8[code]:
            continue
        src.handler(ctx.table, opcode, ctx.prefix + f"LD {reg.name},n",
                    f"{reg.put(f'ARG({p + 1})')}\nNEXT({p + 2})\nreturn TSTATES")
    if ctx.xy:
        return
    for opcode, pair in ((0x0A, _BC), (0x1A, _DE)):
        src.handler("base", opcode, f"LD A,({pair.name})",
                    f"ea = {pair.get}\na = READ(ea)\nwz = WRAP(ea + 1)\nNEXT(1)\nreturn TSTATES")
    for opcode, pair in ((0x02, _BC), (0x12, _DE)):
        src.handler("base", opcode, f"LD ({pair.name}),A",
                    f"ea = {pair.get}\nWRITE(ea, a)\nwz = a << 8 | ((ea + 1) & 0xFF)\nNEXT(1)\nreturn TSTATES")
    src.handler("base", 0x3A, "LD A,(nn)",
                "ea = ARG16(1)\na = READ(ea)\nwz = WRAP(ea + 1)\nNEXT(3)\nreturn TSTATES")
    src.handler("base", 0x32, "LD (nn),A",
                "ea = ARG16(1)\nWRITE(ea, a)\nwz = a << 8 | ((ea + 1) & 0xFF)\nNEXT(3)\nreturn TSTATES")


def _gen_loads16(src: _Source, ctx: _Ctx) -> None:
    # 16-bit loads                    encoding              SZ5H3PNC  T (M-cycles)
    # LD rr,nn                        00pp0001 nn nn        ........  10 = 4,3,3
    # LD IX,nn                        DD 00100001 nn nn     ........  14 = 4,4,3,3
    # LD (nn),HL                      00100010 nn nn        ........  16 = 4,3,3,3,3   WZ = nn+1
    # LD HL,(nn)                      00101010 nn nn        ........  16 = 4,3,3,3,3   WZ = nn+1
    # LD (nn),IX / LD IX,(nn)         DD 22/2A nn nn        ........  20 = 4,4,3,3,3,3
    # LD SP,HL                        11111001              ........   6 = 6
    # LD SP,IX                        DD F9                 ........  10 = 4,6
    # PUSH qq                         11qq0101              ........  11 = 5,3,3
    # POP qq                          11qq0001              ........  10 = 4,3,3
    # PUSH IX / POP IX                DD E5 / DD E1         ........  15 = 4,5,3,3 / 14 = 4,4,3,3
    # EX (SP),HL                      11100011              ........  19 = 4,3,4,3,5   WZ = new HL
    # EX (SP),IX                      DD E3                 ........  23 = 4,4,3,4,3,5
    # (EX (SP),HL writes the high byte, at SP+1, first: SingleStepTests e3 cycles)
    p = ctx.plen
    for pp, pair in enumerate(ctx.rp):
        if ctx.xy and pair is not ctx.hl:
            continue
        if pair.hi:
            load = f"{pair.lo} = ARG({p + 1})\n{pair.hi} = ARG({p + 2})"
        else:
            load = f"v = ARG16({p + 1})\n{pair.put('v')}"
        src.handler(ctx.table, 0x01 | pp << 4, ctx.prefix + f"LD {pair.name},nn",
                    f"{load}\nNEXT({p + 3})\nreturn TSTATES")
    hl = ctx.hl
    src.handler(ctx.table, 0x22, ctx.prefix + f"LD (nn),{hl.name}",
                f"ea = ARG16({p + 1})\n{_store_word(hl)}\nNEXT({p + 3})\nreturn TSTATES")
    src.handler(ctx.table, 0x2A, ctx.prefix + f"LD {hl.name},(nn)",
                f"ea = ARG16({p + 1})\n{_load_word(hl)}\nNEXT({p + 3})\nreturn TSTATES")
    src.handler(ctx.table, 0xF9, ctx.prefix + f"LD SP,{hl.name}",
                f"sp = {hl.get}\nNEXT({p + 1})\nreturn TSTATES")
    for qq, pair in enumerate(ctx.rp2):
        if ctx.xy and pair is not ctx.hl:
            continue
        if pair.hi:
            push, pop = f"PUSH2({pair.hi}, {pair.lo})", f"POP2({pair.hi}, {pair.lo})"
        else:
            push, pop = f"PUSH({pair.get})", f"POP(v)\n{pair.put('v')}"
        src.handler(ctx.table, 0xC5 | qq << 4, ctx.prefix + f"PUSH {pair.name}",
                    f"{push}\nNEXT({p + 1})\nreturn TSTATES")
        src.handler(ctx.table, 0xC1 | qq << 4, ctx.prefix + f"POP {pair.name}",
                    f"{pop}\nNEXT({p + 1})\nreturn TSTATES")
    src.handler(ctx.table, 0xE3, ctx.prefix + f"EX (SP),{hl.name}",
                f"s1 = WRAP(sp + 1)\nv = READ(sp) | READ(s1) << 8\nold = {hl.get}\n"
                f"WRITE(s1, old >> 8)\nWRITE(sp, old & 0xFF)\nwz = v\n{hl.put('v')}\nNEXT({p + 1})\nreturn TSTATES")


def _gen_exchanges(src: _Source) -> None:
    # Exchanges                       encoding              SZ5H3PNC  T
    # EX DE,HL                        11101011              ........   4   (not affected by DD/FD)
    # EX AF,AF'                       00001000              ........   4
    # EXX                             11011001              ........   4
    src.handler("base", 0xEB, "EX DE,HL", "d, e, h, l = h, l, d, e\nNEXT(1)\nreturn TSTATES")
    src.handler("base", 0x08, "EX AF,AF'", "a, f, af_ = af_ >> 8, af_ & 0xFF, a << 8 | f\nNEXT(1)\nreturn TSTATES")
    src.handler("base", 0xD9, "EXX",
                "b, c, bc_ = bc_ >> 8, bc_ & 0xFF, WORD(b, c)\n"
                "d, e, de_ = de_ >> 8, de_ & 0xFF, WORD(d, e)\n"
                "h, l, hl_ = hl_ >> 8, hl_ & 0xFF, WORD(h, l)\nNEXT(1)\nreturn TSTATES")


_ALU = [  # (mnemonic, statements computing a and f from operand name `v`)
    ("ADD A,", "f = ADD_FLAGS[a << 8 | v]\na = (a + v) & 0xFF"),
    ("ADC A,", "carry = f & 1\nf = ADD_FLAGS[carry << 16 | a << 8 | v]\na = (a + v + carry) & 0xFF"),
    ("SUB ", "f = SUB_FLAGS[a << 8 | v]\na = (a - v) & 0xFF"),
    ("SBC A,", "carry = f & 1\nf = SUB_FLAGS[carry << 16 | a << 8 | v]\na = (a - v - carry) & 0xFF"),
    ("AND ", "a &= v\nf = SZ53P[a] | 0x10"),                      # H set (Zilog manual, AND)
    ("XOR ", "a ^= v\nf = SZ53P[a]"),
    ("OR ", "a |= v\nf = SZ53P[a]"),
    ("CP ", "f = CP_FLAGS[a << 8 | v]"),                          # 5,3 from the operand
]


def _gen_alu(src: _Source, ctx: _Ctx) -> None:
    # 8-bit arithmetic/logic          encoding              SZ5H3PNC  T (M-cycles)
    # ADD/ADC/SUB/SBC A,r             10ooosss              SZ5H3VNC   4 = 4
    # AND/XOR/OR r                    10ooosss              SZ513P00 / SZ503P00  4
    # CP r                            10111sss              SZ*H*VNC   4  (5,3 from r)
    # ALU (HL)                        10ooo110              as above   7 = 4,3
    # ALU n                           11ooo110 nn           as above   7 = 4,3
    # ALU IXH/IXL                     DD 10ooo10x           as above   8 = 4,4
    # ALU (IX+d)                      DD 10ooo110 dd        as above  19 = 4,4,3,5,3
    p = ctx.plen
    for op_code, (mnem, code) in enumerate(_ALU):
        for s in range(8):
            opcode = 0x80 | op_code << 3 | s
            if s == 6:
                mem, ea_stmt = ctx.mem_operand(p + 1)
                body = f"{ea_stmt}\nv = READ(ea)\n{code}\nFLAGS_WRITTEN\nNEXT({p + 2 if ctx.xy else 1})\nreturn TSTATES"
                src.handler(ctx.table, opcode, ctx.prefix + mnem + mem, body)
                continue
            reg = ctx.reg8[s]
            if ctx.xy and reg is _REG8[s]:
                continue
            if reg.get.isidentifier():
                operand = re.sub(r"\bv\b", reg.get, code)
            else:
                operand = f"v = {reg.get}\n{code}"
            src.handler(ctx.table, opcode, ctx.prefix + mnem + reg.name,
                        f"{operand}\nFLAGS_WRITTEN\nNEXT({p + 1})\nreturn TSTATES")
        if not ctx.xy:
            src.handler("base", 0xC6 | op_code << 3, mnem + "n",
                        f"v = ARG(1)\n{code}\nFLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")


def _gen_incdec(src: _Source, ctx: _Ctx) -> None:
    # INC/DEC                         encoding              SZ5H3PNC  T (M-cycles)
    # INC r / DEC r                   00rrr100 / 00rrr101   SZ5H3V0- / SZ5H3V1-  4
    # INC (HL) / DEC (HL)             0011010x              as above  11 = 4,4,3
    # INC/DEC IXH/IXL                 DD 0010x10x           as above   8 = 4,4
    # INC/DEC (IX+d)                  DD 0011010x dd        as above  23 = 4,4,3,5,4,3
    # INC rr / DEC rr                 00pp0011 / 00pp1011   ........   6 = 6
    # INC IX / DEC IX                 DD 23 / DD 2B         ........  10 = 4,6
    p = ctx.plen
    for name, delta, table, opbase in (("INC", "+ 1", "INC_FLAGS", 0x04), ("DEC", "- 1", "DEC_FLAGS", 0x05)):
        for code in range(8):
            opcode = opbase | code << 3
            if code == 6:
                mem, ea_stmt = ctx.mem_operand(p + 1)
                body = (f"{ea_stmt}\nv = (READ(ea) {delta}) & 0xFF\nWRITE(ea, v)\nf = (f & 0x01) | {table}[v]\n"
                        f"FLAGS_WRITTEN\nNEXT({p + 2 if ctx.xy else 1})\nreturn TSTATES")
                src.handler(ctx.table, opcode, ctx.prefix + f"{name} {mem}", body)
                continue
            reg = ctx.reg8[code]
            if ctx.xy and reg is _REG8[code]:
                continue
            if reg.get.isidentifier():
                body = f"{reg.put(f'({reg.get} {delta}) & 0xFF')}\nf = (f & 0x01) | {table}[{reg.get}]"
            else:
                body = f"v = ({reg.get} {delta}) & 0xFF\n{reg.put('v')}\nf = (f & 0x01) | {table}[v]"
            src.handler(ctx.table, opcode, ctx.prefix + f"{name} {reg.name}",
                        f"{body}\nFLAGS_WRITTEN\nNEXT({p + 1})\nreturn TSTATES")
    for pp, pair in enumerate(ctx.rp):
        if ctx.xy and pair is not ctx.hl:
            continue
        if pair.hi:
            hi, lo = pair.hi, pair.lo
            inc = f"if {lo} != 0xFF: {lo} += 1\nelse:\n    {lo} = 0\n    {hi} = ({hi} + 1) & 0xFF"
            dec = f"if {lo}: {lo} -= 1\nelse:\n    {lo} = 0xFF\n    {hi} = ({hi} - 1) & 0xFF"
        else:
            reg = pair.get
            inc, dec = f"{reg} = WRAP({reg} + 1)", f"{reg} = WRAP({reg} - 1)"
        src.handler(ctx.table, 0x03 | pp << 4, ctx.prefix + f"INC {pair.name}",
                    f"{inc}\nNEXT({p + 1})\nreturn TSTATES")
        src.handler(ctx.table, 0x0B | pp << 4, ctx.prefix + f"DEC {pair.name}",
                    f"{dec}\nNEXT({p + 1})\nreturn TSTATES")


def _gen_add16(src: _Source, ctx: _Ctx) -> None:
    # ADD HL,rr                       00pp1001              --5H3-0C  11 = 4,4,3   WZ = HL+1
    # ADD IX,rr                       DD 00pp1001           --5H3-0C  15 = 4,4,4,3
    # H = carry out of bit 11; 5,3 from the high byte of the result (Undocumented Z80 Documented, "Undocumented flags")
    p = ctx.plen
    hl = ctx.hl
    store = f"{hl.hi} = (v >> 8) & 0xFF\n{hl.lo} = v & 0xFF" if hl.hi else f"{hl.get} = v & 0xFFFF"
    for pp, pair in enumerate(ctx.rp):
        body = (f"x = {hl.get}\ny = {pair.get}\nv = x + y\nwz = WRAP(x + 1)\n"
                f"f = (f & 0xC4) | ((v >> 8) & 0x28) | (((x ^ y ^ v) >> 8) & 0x10) | (v >> 16)\n"
                f"{store}\nFLAGS_WRITTEN\nNEXT({p + 1})\nreturn TSTATES")
        src.handler(ctx.table, 0x09 | pp << 4, ctx.prefix + f"ADD {hl.name},{pair.name}", body)


def _gen_rotate_acc_misc(src: _Source) -> None:
    # Accumulator rotates and flag ops  encoding            SZ5H3PNC  T
    # RLCA / RRCA / RLA / RRA         000xx111              --503-0C   4   (5,3 from A)
    # DAA                             00100111              SZ5*3P-*   4
    # CPL                             00101111              --513-1-   4
    # SCF                             00110111              --*0*-01   4   5,3 = (A | (F ^ Q))
    # CCF                             00111111              --***-0*   4   H = old C
    # NOP                             00000000              ........   4
    # HALT                            01110110              ........   4   then NOP M1s of 4 T
    # DI / EI                         11110011 / 11111011   ........   4
    src.handler("base", 0x00, "NOP", "NEXT(1)\nreturn TSTATES")
    # RLC_A / RRC_A: A rotated (flags.py); C and 5, 3 are bits of the result
    src.handler("base", 0x07, "RLCA",
                "a = RLC_A[a]\nf = (f & 0xC4) | (a & 0x29)\nFLAGS_WRITTEN\nNEXT(1)\nreturn TSTATES")
    src.handler("base", 0x0F, "RRCA",
                "a = RRC_A[a]\nf = (f & 0xC4) | (a & 0x28) | (a >> 7)\nFLAGS_WRITTEN\nNEXT(1)\nreturn TSTATES")
    src.handler("base", 0x17, "RLA",
                "v = (a << 1) | (f & 0x01)\na = v & 0xFF\nf = (f & 0xC4) | (a & 0x28) | (v >> 8)\nFLAGS_WRITTEN\nNEXT(1)\nreturn TSTATES")
    src.handler("base", 0x1F, "RRA",
                "v = a & 0x01\na = (a >> 1) | ((f & 0x01) << 7)\nf = (f & 0xC4) | (a & 0x28) | v\nFLAGS_WRITTEN\nNEXT(1)\nreturn TSTATES")
    # DAA: the correction of "The Undocumented Z80 Documented", "DAA"
    src.handler("base", 0x27, "DAA",
                "low = a & 0x0F\ncarry = f & 0x01\nadjust = 0x06 if (f & 0x10 or low > 9) else 0\n"
                "if carry or a > 0x99:\n    adjust |= 0x60\n    carry = 1\n"
                "if f & 0x02:\n    half = 0x10 if (f & 0x10 and low < 6) else 0\n    a = (a - adjust) & 0xFF\n"
                "else:\n    half = 0x10 if low > 9 else 0\n    a = (a + adjust) & 0xFF\n"
                "f = SZ53P[a] | half | (f & 0x02) | carry\nFLAGS_WRITTEN\nNEXT(1)\nreturn TSTATES")
    src.handler("base", 0x2F, "CPL",
                "a ^= 0xFF\nf = (f & 0xC5) | 0x12 | (a & 0x28)\nFLAGS_WRITTEN\nNEXT(1)\nreturn TSTATES")
    # Q is F when the previous instruction wrote the flags, else 0 (q_at != r - 1)
    src.handler("base", 0x37, "SCF",
                "q = f if q_at == r - 1 else 0\nf = (f & 0xC4) | (((q ^ f) | a) & 0x28) | 0x01\n"
                "FLAGS_WRITTEN\nNEXT(1)\nreturn TSTATES")
    src.handler("base", 0x3F, "CCF",
                "q = f if q_at == r - 1 else 0\n"
                "f = ((f & 0xC5) | (((q ^ f) | a) & 0x28) | ((f & 0x01) << 4)) ^ 0x01\n"
                "FLAGS_WRITTEN\nNEXT(1)\nreturn TSTATES")
    # HALT leaves PC after itself (as the conformance data shows); the NOP M1
    # cycles while halted are counted by run()/step().
    src.handler("base", 0x76, "HALT",
                "halted = True\nhalt_count += 1\nstop = -1\nNEXT(1)\nreturn TSTATES")
    src.handler("base", 0xF3, "DI", "iff1 = iff2 = 0\nNEXT(1)\nreturn TSTATES")
    # EI: no maskable interrupt is accepted directly after it (Zilog manual, EI)
    src.handler("base", 0xFB, "EI", "iff1 = iff2 = 1\nei_at = r\nstop = -1\nNEXT(1)\nreturn TSTATES")


def _gen_jumps(src: _Source, ctx: _Ctx) -> None:
    # Jumps, calls, returns           encoding              SZ5H3PNC  T (M-cycles)
    # JP nn / JP cc,nn                11000011 / 11ccc010   ........  10 = 4,3,3      WZ = nn
    # JR e                            00011000 ee           ........  12 = 4,3,5      WZ = target
    # JR cc,e (cc = NZ Z NC C)        001cc000 ee           ........  12 = 4,3,5 taken / 7 = 4,3
    # DJNZ e                          00010000 ee           ........  13 = 5,3,5 taken / 8 = 5,3
    # JP (HL) / JP (IX)               11101001 / DD E9      ........   4 / 8
    # CALL nn                         11001101 nn nn        ........  17 = 4,3,4,3,3  WZ = nn
    # CALL cc,nn                      11ccc100 nn nn        ........  17 taken / 10 = 4,3,3
    # RET                             11001001              ........  10 = 4,3,3      WZ = address
    # RET cc                          11ccc000              ........  11 = 5,3,3 taken / 5
    # RST p                           11ppp111              ........  11 = 5,3,3      WZ = p
    if ctx.xy:
        src.handler(ctx.table, 0xE9, ctx.prefix + f"JP ({ctx.hl.name})", f"pc = {ctx.xy}\nreturn TSTATES")
        return
    src.handler("base", 0xE9, "JP (HL)", "pc = WORD(h, l)\nreturn TSTATES")
    src.handler("base", 0xC3, "JP nn", "pc = wz = ARG16(1)\nreturn TSTATES")
    src.handler("base", 0x18, "JR e", "pc = wz = (pc + 2 + DISP(1)) & 0xFFFF\nreturn TSTATES")
    src.handler("base", 0x10, "DJNZ e",
                "b = (b - 1) & 0xFF\nif b:\n    pc = wz = (pc + 2 + DISP(1)) & 0xFFFF\n    return TSTATES_TAKEN\nNEXT(2)\nreturn TSTATES")
    src.handler("base", 0xCD, "CALL nn", "wz = ARG16(1)\nPUSH(WRAP(pc + 3))\npc = wz\nreturn TSTATES")
    src.handler("base", 0xC9, "RET", "POP(v)\npc = wz = v\nreturn TSTATES")
    for ccc, (cname, test) in enumerate(_CONDITIONS):
        src.handler("base", 0xC2 | ccc << 3, f"JP {cname},nn",
                    f"wz = ARG16(1)\nif {test}: pc = wz\nelse: NEXT(3)\nreturn TSTATES")
        if ccc < 4:
            src.handler("base", 0x20 | ccc << 3, f"JR {cname},e",
                        f"if {test}:\n    pc = wz = (pc + 2 + DISP(1)) & 0xFFFF\n    return TSTATES_TAKEN\nNEXT(2)\nreturn TSTATES")
        src.handler("base", 0xC4 | ccc << 3, f"CALL {cname},nn",
                    f"wz = ARG16(1)\nif {test}:\n    PUSH(WRAP(pc + 3))\n    pc = wz\n    return TSTATES_TAKEN\nNEXT(3)\nreturn TSTATES")
        src.handler("base", 0xC0 | ccc << 3, f"RET {cname}",
                    f"if {test}:\n    POP(v)\n    pc = wz = v\n    return TSTATES_TAKEN\nNEXT(1)\nreturn TSTATES")
    for ppp in range(8):
        src.handler("base", 0xC7 | ppp << 3, f"RST {ppp * 8:02X}H",
                    f"PUSH(WRAP(pc + 1))\npc = wz = {ppp * 8}\nreturn TSTATES")


def _gen_io_base(src: _Source) -> None:
    # Port I/O                        encoding              SZ5H3PNC  T (M-cycles)  I/O at
    # OUT (n),A                       11010011 nn           ........  11 = 4,3,4    T 9, port A:n
    # IN A,(n)                        11011011 nn           ........  11 = 4,3,4    T 9, port A:n
    # WZ: OUT -> A:(n+1)low, IN -> (A:n)+1 (conformance data d3/db)
    src.handler("base", 0xD3, "OUT (n),A",
                "n = ARG(1)\nio_write(a << 8 | n, a, t_base + t + IO_AT)\nwz = a << 8 | ((n + 1) & 0xFF)\nNEXT(2)\nreturn TSTATES")
    src.handler("base", 0xDB, "IN A,(n)",
                "port = a << 8 | ARG(1)\na = io_read(port, t_base + t + IO_AT) & 0xFF\nwz = WRAP(port + 1)\nNEXT(2)\nreturn TSTATES")


def _gen_prefixes(src: _Source) -> None:
    # Prefix bytes: each is an M1 cycle of 4 T that increments R; the handler of
    # the second byte, in the prefix's own table, does the rest.
    # CB / ED / DD / FD               xx op                 see their tables
    # DD CB dd op / FD CB dd op: dd and op are read as operands (no M1, R += 2 in all)
    src.handler("base", 0xCB, "CB prefix", "r_extra += 1\nreturn cb_ops[ARG(1)]()")
    src.handler("base", 0xED, "ED prefix", "r_extra += 1\nreturn ed_ops[ARG(1)]()")
    src.handler("base", 0xDD, "DD prefix", "r_extra += 1\nreturn ix_ops[ARG(1)]()")
    src.handler("base", 0xFD, "FD prefix", "r_extra += 1\nreturn iy_ops[ARG(1)]()")
    for xy in ("ix", "iy"):
        pre = "DD" if xy == "ix" else "FD"
        src.handler(xy, 0xCB, f"{pre} CB prefix",
                    f"ea = wz = ({xy} + DISP(2)) & 0xFFFF\nreturn {xy}cb_ops[ARG(3)](ea)")
        # A DD/FD prefix followed by another DD/FD acts as a 4 T NOP and the
        # next prefix begins a new instruction (Undocumented Z80 Documented,
        # "DD prefix"): the look-ahead M1 count is given back.  No interrupt
        # is accepted directly after a prefix (z80.info "decoding": NONI),
        # and a prefix leaves the Q latch as it was (see _fill_passthrough).
        for opcode in (0xDD, 0xFD):
            src.handler(xy, opcode, f"{pre} {opcode:02X} (prefix ignored)",
                        "r_extra -= 1\nprefix_at = r\nif q_at == r - 1: q_at = r\nNEXT(1)\nreturn TSTATES")


def _fill_passthrough(src: _Source) -> None:
    """DD/FD followed by an opcode that does not involve HL: the prefix costs
    4 T and the unprefixed instruction runs (Undocumented Z80 Documented,
    "DD prefix").  The prefix's 4 T are added to t around the call so that a port access inside
    gets its absolute T-state right.  The prefix is no instruction of its own
    for the Q latch (conformance data: DD 37 / DD 3F see the Q of the
    instruction before), so it does not step the instruction counter."""
    for xy in ("ix", "iy"):
        pre = "DD" if xy == "ix" else "FD"
        for opcode in range(256):
            if src.tables[xy][opcode] is None:
                name, mnem = src.tables["base"][opcode]
                src.handler(xy, opcode, f"{pre} {mnem} (prefix ignored)",
                            "NEXT(1)\nt += PREFIX_TSTATES\nn = " + name + "()\nt -= PREFIX_TSTATES\nreturn n + PREFIX_TSTATES")


# ---------------------------------------------------------------------------
# CB table and DDCB/FDCB
# ---------------------------------------------------------------------------

_SHIFTS = [  # (mnemonic, statements computing `v` (result) and `f` from `v` (operand))
    ("RLC", "v = ((v << 1) | (v >> 7)) & 0xFF\nf = SZ53P[v] | (v & 0x01)"),
    ("RRC", "carry = v & 0x01\nv = (v >> 1) | (carry << 7)\nf = SZ53P[v] | carry"),
    ("RL", "v = (v << 1) | (f & 0x01)\nf = SZ53P[v & 0xFF] | (v >> 8)\nv &= 0xFF"),
    ("RR", "carry = v & 0x01\nv = (v >> 1) | ((f & 0x01) << 7)\nf = SZ53P[v] | carry"),
    ("SLA", "v <<= 1\nf = SZ53P[v & 0xFF] | (v >> 8)\nv &= 0xFF"),
    ("SRA", "carry = v & 0x01\nv = (v >> 1) | (v & 0x80)\nf = SZ53P[v] | carry"),
    ("SLL", "v = (v << 1) | 0x01\nf = SZ53P[v & 0xFF] | (v >> 8)\nv &= 0xFF"),   # undocumented: bit 0 = 1
    ("SRL", "carry = v & 0x01\nv >>= 1\nf = SZ53P[v] | carry"),
]


def _gen_cb(src: _Source) -> None:
    # CB table                        encoding              SZ5H3PNC  T (M-cycles)
    # rot/shift r                     CB 00ooorrr           SZ503P0C   8 = 4,4
    # rot/shift (HL)                  CB 00ooo110           SZ503P0C  15 = 4,4,4,3
    # BIT b,r                         CB 01bbbrrr           *Z*1*Z0-   8 = 4,4   5,3 from r
    # BIT b,(HL)                      CB 01bbb110           *Z*1*Z0-  12 = 4,4,4  5,3 from WZ high
    # RES/SET b,r                     CB 1xbbbrrr           ........   8 = 4,4
    # RES/SET b,(HL)                  CB 1xbbb110           ........  15 = 4,4,4,3
    # BIT: S = bit 7 tested and set; P/V = Z (Undocumented Z80 Documented, "BIT n,r")
    for op_code, (mnem, code) in enumerate(_SHIFTS):
        for s in range(8):
            opcode = op_code << 3 | s
            if s == 6:
                src.handler("cb", opcode, f"{mnem} (HL)",
                            f"ea = WORD(h, l)\nv = READ(ea)\n{code}\nWRITE(ea, v)\nFLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
            else:
                reg = _REG8[s]
                src.handler("cb", opcode, f"{mnem} {reg.name}",
                            f"v = {reg.get}\n{code}\n{reg.put('v')}\nFLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
    for bit in range(8):
        mask = 1 << bit
        sign = "0x80" if bit == 7 else "0"
        for s in range(8):
            if s == 6:
                src.handler("cb", 0x40 | bit << 3 | s, f"BIT {bit},(HL)",
                            f"ea = WORD(h, l)\nv = READ(ea) & {mask}\n"
                            f"f = (f & 0x01) | 0x10 | ((wz >> 8) & 0x28) | ((v and {sign}) if v else 0x44)\n"
                            f"FLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
                src.handler("cb", 0x80 | bit << 3 | s, f"RES {bit},(HL)",
                            f"ea = WORD(h, l)\nv = READ(ea) & {0xFF ^ mask}\nWRITE(ea, v)\nNEXT(2)\nreturn TSTATES")
                src.handler("cb", 0xC0 | bit << 3 | s, f"SET {bit},(HL)",
                            f"ea = WORD(h, l)\nv = READ(ea) | {mask}\nWRITE(ea, v)\nNEXT(2)\nreturn TSTATES")
            else:
                reg = _REG8[s]
                src.handler("cb", 0x40 | bit << 3 | s, f"BIT {bit},{reg.name}",
                            f"v = {reg.get} & {mask}\n"
                            f"f = (f & 0x01) | 0x10 | ({reg.get} & 0x28) | ((v and {sign}) if v else 0x44)\n"
                            f"FLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
                src.handler("cb", 0x80 | bit << 3 | s, f"RES {bit},{reg.name}",
                            f"{reg.put(f'{reg.get} & {0xFF ^ mask}')}\nNEXT(2)\nreturn TSTATES")
                src.handler("cb", 0xC0 | bit << 3 | s, f"SET {bit},{reg.name}",
                            f"{reg.put(f'{reg.get} | {mask}')}\nNEXT(2)\nreturn TSTATES")


def _gen_xycb(src: _Source) -> None:
    # DDCB/FDCB table (ea = IX+d, WZ = ea, computed by the DD CB prefix handler)
    #                                 encoding              SZ5H3PNC  T (M-cycles)
    # rot/shift (IX+d)                DD CB dd 00ooo110     SZ503P0C  23 = 4,4,3,5,4,3
    # rot/shift (IX+d),r  (undoc.)    DD CB dd 00ooorrr     SZ503P0C  23   result also into r
    # BIT b,(IX+d)  (all rrr)         DD CB dd 01bbbrrr     *Z*1*Z0-  20 = 4,4,3,5,4  5,3 from ea high
    # RES/SET b,(IX+d)[,r]            DD CB dd 1xbbbrrr     ........  23   result also into r
    # (Undocumented Z80 Documented, "DDCB prefix": the result is copied to r unless rrr = 110)
    for xy in ("ix", "iy"):
        table = xy + "cb"
        pre = "DD CB" if xy == "ix" else "FD CB"
        idx = f"({xy.upper()}+d)"
        for s in range(8):
            copy = "" if s == 6 else "\n" + _REG8[s].put("v")
            suffix = "" if s == 6 else "," + _REG8[s].name
            for op_code, (mnem, code) in enumerate(_SHIFTS):
                src.handler(table, op_code << 3 | s, f"{pre} {mnem} {idx}{suffix}",
                            f"v = READ(ea)\n{code}\nWRITE(ea, v){copy}\nFLAGS_WRITTEN\nNEXT(4)\nreturn TSTATES",
                            params="ea")
            for bit in range(8):
                mask = 1 << bit
                sign = "0x80" if bit == 7 else "0"
                src.handler(table, 0x40 | bit << 3 | s, f"{pre} BIT {bit},{idx}",
                            f"v = READ(ea) & {mask}\n"
                            f"f = (f & 0x01) | 0x10 | ((ea >> 8) & 0x28) | ((v and {sign}) if v else 0x44)\n"
                            f"FLAGS_WRITTEN\nNEXT(4)\nreturn TSTATES", params="ea")
                src.handler(table, 0x80 | bit << 3 | s, f"{pre} RES {bit},{idx}{suffix}",
                            f"v = READ(ea) & {0xFF ^ mask}\nWRITE(ea, v){copy}\nNEXT(4)\nreturn TSTATES", params="ea")
                src.handler(table, 0xC0 | bit << 3 | s, f"{pre} SET {bit},{idx}{suffix}",
                            f"v = READ(ea) | {mask}\nWRITE(ea, v){copy}\nNEXT(4)\nreturn TSTATES", params="ea")


# ---------------------------------------------------------------------------
# ED table
# ---------------------------------------------------------------------------

def _gen_ed(src: _Source) -> None:
    # ED table                        encoding              SZ5H3PNC  T (M-cycles)   I/O at
    # IN r,(C) / IN F,(C) (r=110)     ED 01rrr000           SZ503P0-  12 = 4,4,4    T 10  WZ = BC+1
    # OUT (C),r / OUT (C),0 (r=110)   ED 01rrr001           ........  12 = 4,4,4    T 10  WZ = BC+1
    # SBC HL,rr                       ED 01pp0010           SZ5H3V1C  15 = 4,4,4,3  WZ = HL+1
    # ADC HL,rr                       ED 01pp1010           SZ5H3V0C  15 = 4,4,4,3  WZ = HL+1
    # LD (nn),rr                      ED 01pp0011 nn nn     ........  20 = 4,4,3,3,3,3  WZ = nn+1
    # LD rr,(nn)                      ED 01pp1011 nn nn     ........  20 = 4,4,3,3,3,3  WZ = nn+1
    # NEG (and 7 mirrors)             ED 01xxx100           SZ5H3V1C   8 = 4,4
    # RETN (and mirrors) / RETI       ED 01xxx101           ........  14 = 4,4,3,3  IFF1 = IFF2
    # IM 0/1/2 (and mirrors)          ED 01xxx110           ........   8 = 4,4
    # LD I,A / LD R,A                 ED 47 / ED 4F         ........   9 = 4,5
    # LD A,I / LD A,R                 ED 57 / ED 5F         SZ503*0-   9 = 4,5   P/V = IFF2
    # RRD / RLD                       ED 67 / ED 6F         SZ503P0-  18 = 4,4,3,4,3  WZ = HL+1
    # other ED xx: NOP                ED xx                 ........   8 = 4,4
    for rrr in range(8):
        reg = _REG8[rrr]
        store = "" if rrr == 6 else reg.put("v") + "\n"
        name = "F" if rrr == 6 else reg.name
        src.handler("ed", 0x40 | rrr << 3, f"IN {name},(C)",
                    f"port = WORD(b, c)\nv = io_read(port, t_base + t + IO_AT) & 0xFF\n{store}"
                    f"f = (f & 0x01) | SZ53P[v]\nwz = WRAP(port + 1)\nFLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
        value = "0" if rrr == 6 else reg.get   # OUT (C),0 on NMOS (Undocumented Z80 Documented, "ED prefix")
        src.handler("ed", 0x41 | rrr << 3, f"OUT (C),{'0' if rrr == 6 else reg.name}",
                    f"port = WORD(b, c)\nio_write(port, {value}, t_base + t + IO_AT)\nwz = WRAP(port + 1)\nNEXT(2)\nreturn TSTATES")
    rp = [_BC, _DE, _HL, _SP]
    for pp, pair in enumerate(rp):
        src.handler("ed", 0x42 | pp << 4, f"SBC HL,{pair.name}",
                    f"x = WORD(h, l)\ny = {pair.get}\nv = x - y - (f & 0x01)\nwz = WRAP(x + 1)\n"
                    f"res = v & 0xFFFF\n"
                    f"f = ((res >> 8) & 0xA8) | (0 if res else 0x40) | (((x ^ y ^ v) >> 8) & 0x10) "
                    f"| ((((x ^ y) & (x ^ res)) >> 13) & 0x04) | 0x02 | (1 if v < 0 else 0)\n"
                    f"h = res >> 8\nl = res & 0xFF\nFLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
        src.handler("ed", 0x4A | pp << 4, f"ADC HL,{pair.name}",
                    f"x = WORD(h, l)\ny = {pair.get}\nv = x + y + (f & 0x01)\nwz = WRAP(x + 1)\n"
                    f"res = v & 0xFFFF\n"
                    f"f = ((res >> 8) & 0xA8) | (0 if res else 0x40) | (((x ^ y ^ v) >> 8) & 0x10) "
                    f"| (((~(x ^ y) & (x ^ res)) >> 13) & 0x04) | (v >> 16)\n"
                    f"h = res >> 8\nl = res & 0xFF\nFLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
        src.handler("ed", 0x43 | pp << 4, f"LD (nn),{pair.name}",
                    f"ea = ARG16(2)\n{_store_word(pair)}\nNEXT(4)\nreturn TSTATES")
        src.handler("ed", 0x4B | pp << 4, f"LD {pair.name},(nn)",
                    f"ea = ARG16(2)\n{_load_word(pair)}\nNEXT(4)\nreturn TSTATES")
    for yyy in range(8):
        src.handler("ed", 0x44 | yyy << 3, "NEG" if yyy == 0 else "NEG (mirror)",
                    "f = SUB_FLAGS[a]\na = (-a) & 0xFF\nFLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
        mnem = "RETI" if yyy == 1 else ("RETN" if yyy == 0 else "RETN (mirror)")
        src.handler("ed", 0x45 | yyy << 3, mnem,
                    "iff1 = iff2\nstop = -1\nPOP(v)\npc = wz = v\nreturn TSTATES")
        mode = (0, 0, 1, 2)[yyy & 3]
        src.handler("ed", 0x46 | yyy << 3, f"IM {mode}" + (" (mirror)" if yyy not in (0, 2, 3) else ""),
                    f"im = {mode}\nNEXT(2)\nreturn TSTATES")
    src.handler("ed", 0x47, "LD I,A", "ireg = a\nNEXT(2)\nreturn TSTATES")
    # LD R,A: the instruction counter r runs on (the markers compare against
    # it); r_extra is set so that the low 7 bits of R become A's.
    src.handler("ed", 0x4F, "LD R,A", "r7 = a & 0x80\nr_extra = a - r\nNEXT(2)\nreturn TSTATES")
    src.handler("ed", 0x57, "LD A,I",
                "a = ireg\nf = (f & 0x01) | SZ53[a] | (0x04 if iff2 else 0)\np_at = r\nFLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
    src.handler("ed", 0x5F, "LD A,R",
                "a = r7 | ((r + r_extra) & 0x7F)\nf = (f & 0x01) | SZ53[a] | (0x04 if iff2 else 0)\np_at = r\nFLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
    src.handler("ed", 0x67, "RRD",
                "ea = WORD(h, l)\nv = READ(ea)\nWRITE(ea, ((a << 4) | (v >> 4)) & 0xFF)\na = (a & 0xF0) | (v & 0x0F)\n"
                "f = (f & 0x01) | SZ53P[a]\nwz = WRAP(ea + 1)\nFLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
    src.handler("ed", 0x6F, "RLD",
                "ea = WORD(h, l)\nv = READ(ea)\nWRITE(ea, ((v << 4) | (a & 0x0F)) & 0xFF)\na = (a & 0xF0) | (v >> 4)\n"
                "f = (f & 0x01) | SZ53P[a]\nwz = WRAP(ea + 1)\nFLAGS_WRITTEN\nNEXT(2)\nreturn TSTATES")
    _gen_block(src)
    for opcode in range(256):
        if src.tables["ed"][opcode] is None:
            src.handler("ed", opcode, f"ED {opcode:02X} (NOP)", "NEXT(2)\nreturn TSTATES")


def _gen_block(src: _Source) -> None:
    # Block transfer/search/I/O       encoding              SZ5H3PNC  T (M-cycles)       I/O at
    # LDI / LDD                       ED 101x0000           --*0**0-  16 = 4,4,3,5
    # LDIR / LDDR                     ED 101x1000           --*0*00-  21 = 4,4,3,5,5 repeat / 16
    # CPI / CPD                       ED 101x0001           SZ*H**1-  16 = 4,4,3,5
    # CPIR / CPDR                     ED 101x1001           SZ*H**1-  21 repeat / 16
    # INI / IND                       ED 101x0010           SZ5*3*** 16 = 4,5,3,4        T 11
    # INIR / INDR                     ED 101x1010           SZ5*3***  21 repeat / 16      T 11
    # OUTI / OUTD                     ED 101x0011           SZ5*3***  16 = 4,5,3,4        T 14
    # OTIR / OTDR                     ED 101x1011           SZ5*3***  21 repeat / 16      T 14
    # Flags: "The Undocumented Z80 Documented", "Block instructions".  While a repeating
    # instruction repeats, 5 and 3 come from bits 13 and 11 of PC (pointing at
    # the ED again) and, for the I/O group, P/V and H are adjusted as the
    # conformance data shows (the repeat's extra cycles run the B decrement
    # again through the ALU).
    for repeat in (False, True):
        for step, sign, suffix in ((1, "+", "I"), (-1, "-", "D")):
            base = 0xA0 | (0x10 if repeat else 0) | (0x08 if step < 0 else 0)
            tail = suffix + "R" if repeat else suffix      # LDI, LDIR, LDD, LDDR ...
            # --- LDI/LDD/LDIR/LDDR
            hl_step = f"v = (h << 8 | l) {sign} 1\nh = (v >> 8) & 0xFF\nl = v & 0xFF"
            de_step = f"v = (d << 8 | e) {sign} 1\nd = (v >> 8) & 0xFF\ne = v & 0xFF"
            body = (f"src_addr = WORD(h, l)\ndst_addr = WORD(d, e)\nn = READ(src_addr)\nWRITE(dst_addr, n)\n"
                    f"{hl_step}\n{de_step}\n"
                    f"bc = ((b << 8 | c) - 1) & 0xFFFF\nb = bc >> 8\nc = bc & 0xFF\n"
                    f"n += a\nf = (f & 0xC1) | (0x04 if bc else 0) | (n & 0x08) | ((n << 4) & 0x20)\nFLAGS_WRITTEN\n")
            if repeat:
                body += ("if bc:\n    wz = WRAP(pc + 1)\n    f = (f & 0xD7) | ((pc >> 8) & 0x28)\n    return TSTATES_TAKEN\n"
                         "NEXT(2)\nreturn TSTATES")
            else:
                body += "NEXT(2)\nreturn TSTATES"
            src.handler("ed", base, "LD" + tail, body)
            # --- CPI/CPD/CPIR/CPDR
            body = (f"ea = WORD(h, l)\nn = READ(ea)\nres = (a - n) & 0xFF\n"
                    f"{hl_step}\nwz = WRAP(wz {sign} 1)\n"
                    f"bc = ((b << 8 | c) - 1) & 0xFFFF\nb = bc >> 8\nc = bc & 0xFF\n"
                    f"half = (a ^ n ^ res) & 0x10\nm = res - (half >> 4)\n"
                    f"f = (f & 0x01) | 0x02 | (res & 0x80) | (0 if res else 0x40) | half | (0x04 if bc else 0) "
                    f"| (m & 0x08) | ((m << 4) & 0x20)\nFLAGS_WRITTEN\n")
            if repeat:
                body += ("if bc and res:\n    wz = WRAP(pc + 1)\n    f = (f & 0xD7) | ((pc >> 8) & 0x28)\n"
                         "    return TSTATES_TAKEN\nNEXT(2)\nreturn TSTATES")
            else:
                body += "NEXT(2)\nreturn TSTATES"
            src.handler("ed", base | 0x01, "CP" + tail, body)
            # --- INI/IND/INIR/INDR: k = value + (C +/- 1) (Undocumented Z80 Documented, "I/O block instructions")
            repeat_io = ("if b:\n    wz = WRAP(pc + 1)\n    f = (f & 0xD7) | ((pc >> 8) & 0x28)\n"
                         "    if f & 0x01:\n"
                         "        if n & 0x80:\n"
                         "            f ^= PARITY[(b - 1) & 0x07] ^ 0x04\n"
                         "            f = (f & 0xEF) | (0x10 if (b & 0x0F) == 0x00 else 0)\n"
                         "        else:\n"
                         "            f ^= PARITY[(b + 1) & 0x07] ^ 0x04\n"
                         "            f = (f & 0xEF) | (0x10 if (b & 0x0F) == 0x0F else 0)\n"
                         "    else:\n"
                         "        f ^= PARITY[b & 0x07] ^ 0x04\n"
                         "    return TSTATES_TAKEN\n")
            body = (f"port = WORD(b, c)\nn = io_read(port, t_base + t + IO_AT) & 0xFF\nwz = WRAP(port {sign} 1)\n"
                    f"ea = WORD(h, l)\nWRITE(ea, n)\n{hl_step}\nb = (b - 1) & 0xFF\n"
                    f"k = n + ((c {sign} 1) & 0xFF)\n"
                    f"f = SZ53[b] | ((n >> 6) & 0x02) | (0x11 if k > 0xFF else 0) | PARITY[(k & 0x07) ^ b]\n"
                    f"FLAGS_WRITTEN\n")
            body += (repeat_io if repeat else "") + "NEXT(2)\nreturn TSTATES"
            src.handler("ed", base | 0x02, "IN" + tail, body)
            # --- OUTI/OUTD/OTIR/OTDR: B is decremented before the port write; k = value + L (after the step)
            body = (f"ea = WORD(h, l)\nn = READ(ea)\nb = (b - 1) & 0xFF\nport = WORD(b, c)\n"
                    f"io_write(port, n, t_base + t + IO_AT)\nwz = WRAP(port {sign} 1)\n{hl_step}\n"
                    f"k = n + l\n"
                    f"f = SZ53[b] | ((n >> 6) & 0x02) | (0x11 if k > 0xFF else 0) | PARITY[(k & 0x07) ^ b]\n"
                    f"FLAGS_WRITTEN\n")
            body += (repeat_io if repeat else "") + "NEXT(2)\nreturn TSTATES"
            src.handler("ed", base | 0x03, ("OT" if repeat else "OUT") + tail, body)


# ---------------------------------------------------------------------------
# The factory: cells, tables, run/step/state
# ---------------------------------------------------------------------------

# The core's frame (emu/z80/core.py, real Python): its source cut at the
# "#@ handlers" line into the head (the cells) and the tail (run, step,
# interrupts, state), between which the handlers and tables go.
_FRAME = inspect.getsource(_core.build)
_CORE_HEAD, _, _CORE_TAIL = _FRAME.partition("    #@ handlers\n")
_CORE_HEAD = "\n" + _CORE_HEAD


# The closure engine's parts of the core tail's instruction-boundary logic
# (run() and step() are written once, in _CORE_TAIL; the block engine fills
# the same slots with its own: emu/z80/blocks.py, _TAIL_SLOTS).
_TAIL_SLOTS = {
    "engine parts": "",
    "bus refreshed": "",
    "results": "",
    "run entry": "ops = base_ops\nmem = memory",
    "run to stop": ("for r in count(r + 1):\n    if t >= stop:\n        break\n    t += ops[mem[pc]]()\n"
                    "r -= 1          # the count drawn for the instruction not run"),
    "step entry": "",
    "step one instruction": "r += 1\nt += base_ops[memory[pc]]()",
}
_SLOT = re.compile(r"^(?P<indent> *)#@ (?P<name>[a-z ]+)\n", re.M)


def fill_tail(tail: str, slots: dict[str, str]) -> str:
    """The core tail with every ``#@ name`` line replaced by ``slots[name]``
    (indented as the marker; an empty slot leaves nothing)."""
    def fill(m):
        code = slots[m["name"]]
        return "".join((m["indent"] + line if line else "") + "\n" for line in code.split("\n")) if code else ""
    names = {m["name"] for m in _SLOT.finditer(tail)}
    if names != set(slots):
        raise AssertionError(f"core tail slots {sorted(names)} != {sorted(slots)}")
    return _SLOT.sub(fill, tail)


_TAIL_TIMING = re.compile(r"\b(NMI|IM1|IM2|HALT_M1)_TSTATES\b|\bIM0_EXTRA_TSTATES\b")


def _tail_timing() -> dict[str, int]:
    """The interrupt responses' and the HALT M1's T-states, from the spec."""
    cycles = isa.INTERRUPT_CYCLES
    return {"NMI_TSTATES": isa.cycles_tstates(cycles["nmi"]),
            "IM1_TSTATES": isa.cycles_tstates(cycles["im1"]),
            "IM2_TSTATES": isa.cycles_tstates(cycles["im2"]),
            "HALT_M1_TSTATES": isa.cycles_tstates(cycles["halt"]),
            "IM0_EXTRA_TSTATES": isa.IM0_EXTRA_TSTATES}


def _generate_handlers() -> _Source:
    """Run every generator: the handlers of the seven tables."""
    src = _Source()
    for ctx in (_Ctx(None), _Ctx("ix"), _Ctx("iy")):
        _gen_loads(src, ctx)
        _gen_loads16(src, ctx)
        _gen_alu(src, ctx)
        _gen_incdec(src, ctx)
        _gen_add16(src, ctx)
        _gen_jumps(src, ctx)
    _gen_exchanges(src)
    _gen_rotate_acc_misc(src)
    _gen_io_base(src)
    _gen_prefixes(src)
    missing = [f"{op:02X}" for op in range(256) if src.tables["base"][op] is None]
    if missing:
        raise AssertionError("unprefixed opcodes not generated: " + " ".join(missing))
    _fill_passthrough(src)
    _gen_cb(src)
    _gen_xycb(src)
    _gen_ed(src)
    return src


def _generate(src: _Source | None = None) -> tuple[str, dict[str, list[str]]]:
    """The factory's source and the tables' mnemonics."""
    if src is None:
        src = _generate_handlers()
    parts = [_CORE_HEAD]
    parts.extend(src.defs)
    mnemonics = {}
    for table in _TABLES:
        entries = src.tables[table]
        lines = [f"    {table}_ops = ["]
        for opcode, entry in enumerate(entries):
            if entry is None:
                raise AssertionError(f"table {table} opcode {opcode:02X} not generated")
            lines.append(f"        {entry[0]},  # {opcode:02X} {entry[1]}")
        lines.append("    ]")
        parts.append("\n".join(lines))
        mnemonics[table] = [entry[1] for entry in entries]
    parts.append(_TAIL_TIMING.sub(lambda m: str(_tail_timing()[m.group(0)]),
                                  _expand(fill_tail(_CORE_TAIL, _TAIL_SLOTS))))
    return "\n".join(parts) + "\n", mnemonics


def _product() -> dict:
    """What this module makes at import, as marshal data: the handlers'
    records, the factory's source, the mnemonics and the compiled factory.
    Kept in the disk cache (emu/common/cache.py, keyed by this package's
    sources), so a process generates and compiles the core only once per
    edit of the sources, not at every start (a second of CPU saved)."""
    src = _generate_handlers()
    source, mnemonics = _generate(src)
    return {"handlers": tuple((h.table, h.opcode, h.name, h.mnemonic, h.template, h.body, h.params)
                              for h in src.handlers.values()),
            "source": source, "mnemonics": mnemonics,
            "code": compile(source, "<emu.z80.cpu generated handlers>", "exec")}


_PRODUCT = sources.cached("z80-handlers", _product)
#: HANDLERS[(table, opcode)] -> Handler: for every slot of the seven tables
#: ("base", "cb", "ed", "ix", "iy", "ixcb", "iycb"), the mnemonic, the
#: template, the expanded Python body and the spec entry (T-states, machine
#: cycles).  This is the interface for other engines built from the same
#: templates (a block translator concatenates ``body`` texts).
HANDLERS: dict[tuple[str, int], Handler] = {
    (table, opcode): Handler(table, opcode, name, mnemonic, template, body, params,
                             isa.TABLE_ENTRIES[table][opcode])
    for table, opcode, name, mnemonic, template, body, params in _PRODUCT["handlers"]}
GENERATED_SOURCE: str = _PRODUCT["source"]
MNEMONICS: dict[str, list[str]] = _PRODUCT["mnemonics"]
_namespace: dict = {
    "itertools": itertools,
    "SZ53": _flags.SZ53, "SZ53P": _flags.SZ53P, "PARITY": _flags.PARITY,
    "ADD_FLAGS": _flags.ADD_FLAGS, "SUB_FLAGS": _flags.SUB_FLAGS, "CP_FLAGS": _flags.CP_FLAGS,
    "INC_FLAGS": _flags.INC_FLAGS, "DEC_FLAGS": _flags.DEC_FLAGS,
    "RLC_A": _flags.RLC_A, "RRC_A": _flags.RRC_A,
    **_lookups.TABLES,
}
exec(_PRODUCT["code"], _namespace)
_build: Callable = _namespace["build"]


if __name__ == "__main__":
    # The generated handlers and tables, each table entry commented with its
    # opcode and mnemonic: python -m emu.z80.handlers | less
    print(GENERATED_SOURCE)
