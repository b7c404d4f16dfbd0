"""The block engine: runs of Z-80 code translated into one Python function each.

``Z80(bus, engine="blocks")`` runs on this engine; ``engine="closures"`` on
the per-instruction closures of emu/z80/handlers.py.  Both are generated from
the same handler templates (``handlers.HANDLERS``): this module writes no
instruction semantics of its own.  Where an instruction sends control comes
from the spec (isa ``TableEntry.flow``), what it touches from its handlers'
effects (emu/z80/effects.py); a block's code is parsed into statement
objects (emu/z80/ir.py) and goes through the passes BlockOptions turns on
(emu/z80/passes/), then is compiled from that form.  The design is
described in docs/z80-core.md, "The block engine"; in short:

* A *block* starts at an address and follows the code: straight-line
  instructions, jumps and calls to literal targets (JP nn, JR e, CALL nn,
  RST), and conditional branches, calls, returns and DJNZ, whose taken path
  it follows too as a nested path (a tree: block_instructions, Step) while
  the tree has room, else it is a *side exit* (the block returns with PC,
  T-states and R for that path) while the untaken path goes on in the block;
  a RET whose return address a CALL on the path pushed goes on there,
  guarded on the popped address.
  It ends at an instruction whose next PC is known only at run time (RET,
  JP (HL)...), one that may end the run (HALT, EI, RETN/RETI), a branch back
  to its own start (then it loops), an address already in it, or
  ``BlockOptions.max_block_instructions``.  Its source is the instructions' templates one
  after another, with the operand bytes, the displacement and PC as literals
  (they were read from memory when the block was compiled), the T-state
  count and the instruction counter ``r`` kept as offsets from the block's
  start and written back once at each exit, and the prefix chain (CB, ED,
  DD, FD, DD CB, an ignored DD/FD) resolved at compile time.  It is compiled
  once, cached by start address, and bound to the CPU's closure cells, so it
  reads and writes the same registers as the closure handlers.
* A block whose last instruction can branch back to the block's own start
  (a delay loop, DJNZ, LDIR) loops inside the function while the next pass
  fits before the run's stop T-state.
* Exactness: a block only runs when its last instruction starts before the
  stop T-state (a run budget, the next scheduled event, or "one instruction
  only" while an interrupt waits), otherwise the instructions run one by one
  as *single-instruction blocks*, exactly at the boundaries the closure
  engine uses.  After every instruction that calls out of the CPU (a port,
  a hooked read or write, a write into code) the block looks at ``stop``:
  a device that raised /INT or /NMI, or a write into compiled code, ends the
  block there, after that instruction.  Port accesses get
  ``t_base + t + offset``, the offset of the I/O cycle within the block, so
  every device sees the same absolute T-state as on the closure engine.
* Self-modifying code: ``code_map`` marks every byte some compiled block was
  built from; every memory write the CPU makes on this engine checks it and
  invalidates the blocks built from that byte (and ends the running block
  after the writing instruction).  A byte written into code twice is
  *volatile*: blocks end before an instruction that covers it, and that
  instruction runs on the per-instruction handlers, which read their bytes
  from memory every time (ZEXALL rewrites its instruction under test each
  pass).  Writes made around the CPU (a loader poking bus.memory) are found
  when run() begins: the code bytes are compared with what they were when
  compiled.
* The cache is bounded: at most ``MAX_LIVE_BLOCKS`` compiled blocks per CPU;
  reaching the cap flushes them all (they recompile on demand, from a
  module-wide cache of compiled code objects, itself capped at
  ``MAX_CODE_OBJECTS`` with oldest-first eviction).
"""

from __future__ import annotations

import dataclasses
import re
import textwrap
import time
import types
from dataclasses import dataclass

import numpy

from emu.common import cache
from emu.z80 import effects as _effects
from emu.z80 import handlers as _handlers
from emu.z80 import isa
from emu.z80 import lookups as _lookups
from emu.z80 import sources

#: The passes a block's code goes through, in the order they run (each can
#: be switched off in BlockOptions.passes):
#:   summarise_loops  counted loops fast-forwarded exactly (_loop_summary);
#:   unroll_loops     an inner loop's back edge followed as the next pass,
#:                    up to max_unrolls times on a path (block_instructions);
#:   q_marker         Q's marker stored only where it is seen (_drop_unseen_q);
#:   dead_stores      stores to Q's marker, WZ and F the block overwrites
#:                    unread dropped (_drop_dead_stores);
#:   virtual_sp       SP as the cell plus an offset known on the path (_virtual_sp);
#:   known_pairs      pairs set to literals folded, EA not recomputed (_known_pairs);
#:   sink_wz          WZ stored only where it can be seen (_sink_wz).
PASSES = ("summarise_loops", "unroll_loops", "q_marker", "dead_stores", "virtual_sp", "known_pairs",
          "sink_wz")


@dataclass(frozen=True)
class BlockOptions:
    """How blocks are built: the passes that are on and the limits of a block.

    Given to each CPU (``Z80(bus, engine="blocks", block_options=...)``) and
    part of the code cache's key, so two option sets never share a compiled
    code object.

    ``passes``: the names (of PASSES) that are on.  ``max_block_instructions``:
    a path ends after this many instructions (longer straight-line code is
    split into consecutive blocks).  ``max_tree_instructions``: a block's tree
    holds at most this many in all (a tail both arms of a branch share counts
    once per arm); past it, taken branches are side exits.  ``max_forks``:
    taken branches followed on one path.  ``max_unrolls``: taken branches
    back into a path (an inner loop's back edge, as the CRC routine's JP
    NZ,CRCLP in ZEXDOC) followed on one path, each counting as a fork too.

    ``hot_after``: tiered execution.  A block start (and a single-instruction
    block, near a stop or in ``step()``) is compiled on its ``hot_after``-th
    entry; before that its code runs instruction by instruction on the
    per-instruction handlers (the closure engine's), which are exact at every
    boundary.  1 compiles every start the first time it is reached (the
    engine before tiering); at most 65535 (HOT, 0xFFFF, marks a start that is not cold).
    ``known_after``: a start this process has compiled a block for before
    (another CPU's, ``_KNOWN_STARTS``) is tried on this entry instead: if
    the process holds the code object for its bytes now, it is installed;
    if not, it counts on to ``hot_after``.  At or above ``hot_after`` it
    changes nothing.

    ``hot_tstates`` and ``weigh_after``: a start is also hot when the cold
    code run from it takes long.  Once the CPU's T-state count is past
    ``weigh_after``, each stretch the handlers run from a start (cold() to
    the next compiled or due start, or to the run's stop) counts, besides
    its entry, one entry per ``tstates_per_entry`` T-states it took
    (``hot_tstates // hot_after``), up to ``hot_after - 1``: the next entry
    compiles it.  Before ``weigh_after`` only entries count, so a short
    program (ZEXDOC's first 2 M T-states, the fresh-program benchmark)
    compiles only what it enters ``hot_after`` times; a long one stops
    paying the handlers for the code between its hot loops (ZEXDOC's
    harness, whose starts are entered once per test vector).  The figures
    are chosen by measurement (docs/z80-core.md, "Tiered execution")."""

    passes: tuple = PASSES
    max_block_instructions: int = 64
    max_tree_instructions: int = 96
    max_forks: int = 4
    max_unrolls: int = 3
    hot_after: int = 8192
    known_after: int = 16
    hot_tstates: int = 20_000
    weigh_after: int = 4_000_000

    @property
    def tstates_per_entry(self) -> int:
        """A cold stretch's T-states that count as one entry of its start."""
        return max(1, self.hot_tstates // self.hot_after)

    def __post_init__(self) -> None:
        for name in ("hot_after", "known_after"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_HOT_AFTER:
                raise ValueError(f"block option {name}: {value!r} is not an entry count 1..{MAX_HOT_AFTER}")
        for name, least in (("hot_tstates", 1), ("weigh_after", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise ValueError(f"block option {name}: {value!r} is not a T-state count of at least {least}")
        unknown = set(self.passes) - set(PASSES)
        if unknown:
            raise ValueError(f"unknown block passes {sorted(unknown)}: choose from {', '.join(PASSES)}")
        # one spelling per set of passes: PASSES order, no repeats
        object.__setattr__(self, "passes", tuple(p for p in PASSES if p in self.passes))

    def on(self, name: str) -> bool:
        """Whether pass ``name`` is on."""
        if name not in PASSES:
            raise KeyError(name)
        return name in self.passes

    def without(self, *names: str) -> "BlockOptions":
        """These options with the passes ``names`` off."""
        for name in names:
            if name not in PASSES:
                raise KeyError(name)
        return dataclasses.replace(self, passes=tuple(p for p in self.passes if p not in names))


#: The largest BlockOptions.hot_after (one less than HOT, which marks a start that is not cold).
MAX_HOT_AFTER = 0xFFFF
#: heat[start] of a start whose blocks[start] is not cold (compiled, or an
#: instruction that runs on its handler: BlockCache.compile_block): the cold
#: loop counting an entry there finds it past every threshold without
#: looking at blocks[] on each jump.  A cold start's count never holds it
#: (it compiles on reaching hot_after <= MAX_HOT_AFTER).
HOT = 0xFFFF


def _no_heat() -> list:
    """One entry counter per address, all 0 (tiering: BlockOptions.hot_after).
    A list, not an array("H"): the cold handlers read and write it on every
    jump, and a list's item is an int already made (an array makes one per
    read past 256) with CPython's specialised list subscripts."""
    return [0] * 0x10000


# Kept once for every CPU: a CPU copies from them (memcpy) rather than
# building its arrays (SingleStepTests make a CPU per instruction).
_ONES = memoryview(b"\x01" * 0x10001)
#: A CPU's code map before its first compile (BlockCache._own), and its write
#: window's direct arrays then (_window_arrays): shared, read-only.
NO_CODE = bytes(0x10000)
_WINDOWS: dict[tuple[int, int], tuple[bytes, bytes]] = {}


def _window_arrays(floor: int, ceiling: int) -> tuple[bytes, bytes]:
    """direct and direct2 of a CPU with no code for the bus's write window
    floor..ceiling-1 (clipped to memory), read-only and shared (the few
    windows a process uses are kept)."""
    lo, hi = max(0, floor), min(0x10000, ceiling)
    arrays = _WINDOWS.get((lo, hi))
    if arrays is None:
        direct = bytearray(0x10001)
        direct2 = bytearray(0x10000)
        if lo < hi:
            direct[lo:hi] = _ONES[:hi - lo]
            direct2[lo:hi - 1] = _ONES[:hi - 1 - lo]
        if len(_WINDOWS) >= 64:
            _WINDOWS.clear()
        arrays = _WINDOWS[(lo, hi)] = (bytes(direct), bytes(direct2))
    return arrays


def _moves_control(table: str, opcode: int) -> bool:
    """Whether what entry ``opcode`` of dispatch table ``table`` runs may
    leave PC anywhere but at the next instruction: an isa flow other than
    next and halt (a jump, call, return or repeat); for a prefix, whether
    any entry of the page it dispatches to may."""
    flow = isa.TABLE_ENTRIES[table][opcode].flow
    if flow is not None:
        return flow not in (isa.FLOW_NEXT, isa.FLOW_HALT)
    prefix = isa.TABLES[table] + bytes([opcode])
    # (DD ED / FD ED: no table of their own; the ED page runs behind the prefix)
    page = next((name for name, bytes_ in isa.TABLES.items() if bytes_ == prefix), "ed")
    return any(_moves_control(page, op) for op in range(256))


#: MOVES_CONTROL[opcode]: the first byte may begin an instruction that moves
#: control (_moves_control): the cold loop counts an entry only after these.
MOVES_CONTROL = tuple(_moves_control("base", opcode) for opcode in range(256))


#: The options a CPU gets when it is given none.
DEFAULT_OPTIONS = BlockOptions()

#: Compiled blocks kept per CPU; reaching it flushes the CPU's cache.
MAX_LIVE_BLOCKS = 8192
#: Code objects kept module-wide (shared by every CPU), oldest evicted first.
MAX_CODE_OBJECTS = 16384
#: Writes into compiled code at one address before it counts as volatile.
VOLATILE_AFTER = 2

# (table, opcode) -> (mnemonic, template with its T-states filled in, params):
# the templates name their timing and handlers._timing fills in the spec's numbers.
# (Kept in the disk cache with the core below: emu/common/cache.py.)
def _template_rows() -> tuple:
    return tuple((h.table, h.opcode, h.mnemonic,
                  _handlers._timing(h.table, h.opcode, h.mnemonic, h.template).strip("\n"), h.params)
                 for h in _handlers.HANDLERS.values())


_TEMPLATES = {(table, opcode): (mnemonic, body, params)
              for table, opcode, mnemonic, body, params in sources.cached("z80-block-templates", _template_rows)}


def _tail_timing(text: str) -> str:
    """The core tail's timing names as the spec's numbers."""
    return _handlers._TAIL_TIMING.sub(lambda m: str(_handlers._tail_timing()[m.group(0)]), text)

# ---------------------------------------------------------------------------
# Macro expansion: the closure engine's, with every memory write checked
# against the code map.
# ---------------------------------------------------------------------------

_WRITE = re.compile(r"WRITE\((\w+), (.+)\)")
_PUSH = re.compile(r"PUSH\((.+)\)")
_PUSH2 = re.compile(r"PUSH2\((.+), (.+)\)")


_READ = re.compile(r"READ\((\w+)\)")
_POP = re.compile(r"POP\((\w+)\)")
_POP2 = re.compile(r"POP2\((\w+), (\w+)\)")


def expand_checked(body: str, read_hooks: bool = True, lookups: bool = True) -> str:
    """``handlers._expand`` with WRITE/PUSH/PUSH2 stored directly only where
    ``direct`` says so (the bus's direct window, less every byte compiled
    code was built from: BlockCache keeps it); any other write goes through
    ``write_slow``, which honours the window, calls the bus, and invalidates
    compiled code at the written address (``invalidate`` sets ``stop`` to -1).  With
    ``read_hooks`` False (the bus has no hooked read range, as when the block
    was compiled: BlockCache.check_bus) a data read is ``memory[addr]``, so
    it calls nothing out of the CPU.  ``lookups``: 16-bit wraps as table
    lookups (handlers._expand), for a handler; a block's instruction is
    expanded without (its PC a literal, the arithmetic folds: _fold)."""
    out = []
    for line in body.strip("\n").split("\n"):
        indent = line[: len(line) - len(line.lstrip())]
        stripped = line.strip()
        if not read_hooks:
            m = _POP.fullmatch(stripped)
            m2 = _POP2.fullmatch(stripped)
            if m or m2:
                high = "memory[WRAP(sp + 1)]"
                if m:
                    out.append(f"{indent}{m[1]} = memory[sp] | {high} << 8")
                else:
                    out += [f"{indent}{m2[2]} = memory[sp]", f"{indent}{m2[1]} = {high}"]
                out.append(f"{indent}sp = WRAP(sp + 2)")
                continue
            line = _READ.sub(r"memory[\1]", line)
            stripped = line.strip()
        m = _WRITE.fullmatch(stripped)
        if m:
            addr, value = m.groups()
            out += [f"{indent}if direct[{addr}]: memory[{addr}] = {value}",
                    f"{indent}else: write_slow({addr}, {value})"]
            continue
        m = _PUSH.fullmatch(stripped)
        if m:
            out.append(f"{indent}pushed = {m.group(1)}")
            stripped = "PUSH2(pushed >> 8, pushed & 0xFF)"
        m = _PUSH2.fullmatch(stripped)
        if m:
            high, low = m.groups()
            # direct2[x] is direct[x] and direct[x + 1]; direct2[FFFFH] is 0,
            # so SP = FFFFH (a wrap) takes the slow path
            out += [f"{indent}sp = WRAP(sp - 2)",
                    f"{indent}if direct2[sp]:",
                    f"{indent}    {'memory[WRAP(sp + 1)]' if lookups else 'memory[sp + 1]'} = {high}",
                    f"{indent}    memory[sp] = {low}",
                    f"{indent}else:",
                    f"{indent}    write_slow(WRAP(sp + 1), {high})",
                    f"{indent}    write_slow(sp, {low})"]
            continue
        out.append(line)
    return _handlers._expand("\n".join(out), lookups)


# ---------------------------------------------------------------------------
# Decoding one instruction at compile time: its prefix chain, its bytes
# ---------------------------------------------------------------------------

# A prefix handler: some statements, then the next table's handler for the byte at PC+n.
_DISPATCH = re.compile(r"(?P<pre>(?:.*\n)?)return (?P<table>\w+)_ops\[ARG\((?P<n>\d)\)\]\((?:ea)?\)", re.S)
# An ignored DD/FD before an opcode that does not involve HL (handlers._fill_passthrough).
_PASSTHROUGH = re.compile(r"NEXT\(1\)\nt \+= 4\nn = base_(?P<op>[0-9A-F]{2})\(\)\nt -= 4\nreturn n \+ 4")
_RETURN = re.compile(r"^(\s*)return (\d+)$", re.M)
_PC_ASSIGN = re.compile(r"(?<![\w.])pc\s*=(?!=)")
_WZ_ASSIGN = re.compile(r"(?<![\w.])wz\s*(?:[-+&|^]|<<|>>)?=(?!=)")
_PC_READ = re.compile(r"(?<![\w.])pc\b(?!\s*=(?!=))")
_T_NAME = re.compile(r"(?<![\w.])t\b")
_R_NAME = re.compile(r"(?<![\w.])r\b")
_CALLOUT = re.compile(r"\b(?:bus_read|bus_write|io_read|io_write|invalidate|write_slow)\(")
_NEXT_LINE = "__NEXT__ = "


class Instruction:
    """One decoded instruction: its code fragments (text, T-state offset of
    the fragment within the instruction), the addresses its bytes came
    from, and whether it falls through to ``next`` after ``tstates``."""

    __slots__ = ("addr", "frags", "addrs", "sequential", "tstates", "next", "callout", "term_base", "text",
                 "kind", "flow", "targets", "mnemonic", "control", "target", "return_address", "ret_tstates")

    def __init__(self, addr: int) -> None:
        self.addr = addr
        self.frags: list[tuple[str, int]] = []
        self.addrs: list[int] = []
        self.sequential = False
        self.tstates = 0
        self.next = 0
        self.callout = False
        self.term_base = addr
        self.text = ""
        # kind: "seq" (falls through), "jump" (to a literal target: next),
        # "branch" (side exits where it branches, else falls through to next),
        # "end" (PC known only at run time, or the run must look at stop)
        self.kind = "end"
        self.flow = ""            # the last fragment as it runs inside a block (jump/branch)
        self.targets: set = set()  # literal PCs its side exits may set (branch)
        self.mnemonic = ""         # an unprefixed instruction's mnemonic (the loop idioms)
        self.control = None        # its control-flow kind (isa.Encoding.flow)
        self.target = None         # a jump's or call's literal target (isa.LITERAL_TARGET_FLOWS)
        self.return_address = None  # the address an unprefixed CALL or RST pushes
        self.ret_tstates = None    # a return's T-states


def _operands(text: str, base: int, memory, addrs: list[int]) -> str:
    """Operand macros as literals read from memory at compile time; NEXT as a marker."""
    def byte(offset: int) -> int:
        where = (base + offset) & 0xFFFF
        addrs.append(where)
        return memory[where]

    text = re.sub(r"ARG16\((\d+)\)", lambda m: str(byte(int(m[1])) | byte(int(m[1]) + 1) << 8), text)
    text = re.sub(r"ARG\((\d+)\)", lambda m: str(byte(int(m[1]))), text)
    text = re.sub(r"DISP\((\d+)\)", lambda m: f"({(byte(int(m[1])) ^ 0x80) - 0x80})", text)
    text = re.sub(r"NEXT\((\d+)\)", lambda m: f"{_NEXT_LINE}{(base + int(m[1])) & 0xFFFF}", text)
    return text


_ASSIGN_CONST = re.compile(r"^(\s*(?:(?:pc|wz) = )+)((?:0x[0-9A-Fa-f]+|\d+|[()+\-& ])+)$", re.M)


_PUSHED_CONST = re.compile(r"^(?P<indent>\s*)pushed = (?P<value>(?:0x[0-9A-Fa-f]+|\d+|[()+\-& ])+)\n", re.M)


def _fold(text: str) -> str:
    """A jump target computed from literals (JR, DJNZ) as one literal, so the
    block can see whether it branches back to its own start; the return
    address a CALL or RST pushes as its two byte literals."""
    text = _ASSIGN_CONST.sub(lambda m: m[1] + str(eval(m[2], {"__builtins__": {}})), text)
    m = _PUSHED_CONST.search(text)
    if m:
        value = eval(m["value"], {"__builtins__": {}})
        rest = text[m.end():].replace("pushed >> 8", str(value >> 8)).replace("pushed & 0xFF", str(value & 0xFF))
        if not re.search(r"\bpushed\b", rest):
            text = text[:m.start()] + rest
    return text


_decoded: dict[tuple, Instruction] = {}
#: Decoded instructions kept module-wide (they are read only once made).
MAX_DECODED = 16384


def decode(memory, addr: int, read_hooks: bool = True) -> Instruction:
    """The instruction at ``addr`` as block code fragments (see Instruction);
    ``read_hooks``: whether the bus has a hooked read range (expand_checked).
    An instruction is at most 4 bytes, so those bytes key a memo of them."""
    key = (addr, read_hooks, memory[addr], memory[(addr + 1) & 0xFFFF], memory[(addr + 2) & 0xFFFF],
           memory[(addr + 3) & 0xFFFF])
    ins = _decoded.get(key)
    if ins is None:
        ins = _decode(memory, addr, read_hooks)
        if all((x - addr) & 0xFFFF < 4 for x in ins.addrs):
            if len(_decoded) >= MAX_DECODED:
                _decoded.clear()
            _decoded[key] = ins
    return ins


def _decode(memory, addr: int, read_hooks: bool) -> Instruction:
    ins = Instruction(addr)
    table, base, toff, tadd = "base", addr, 0, 0
    ins.addrs.append(addr)
    opcode = memory[addr]
    effects = _effects.Effects()
    while True:
        _mnemonic, body, _params = _TEMPLATES[(table, opcode)]
        effects = effects | _effects.EFFECTS[(table, opcode)]
        m = _DISPATCH.fullmatch(body)
        if m:
            pre = m["pre"].strip("\n")
            if pre:
                ins.frags.append((_operands(pre, base, memory, ins.addrs), base, toff))
            where = (base + int(m["n"])) & 0xFFFF
            ins.addrs.append(where)
            opcode, table = memory[where], m["table"]
            continue
        m = _PASSTHROUGH.fullmatch(body)
        if m:
            base = (base + 1) & 0xFFFF
            toff += 4
            tadd += 4
            table, opcode = "base", memory[base]
            continue
        break
    text = _operands(body, base, memory, ins.addrs)
    if tadd:
        text = _RETURN.sub(lambda m: f"{m[1]}return {int(m[2]) + tadd}", text)
    ins.frags.append((text, base, toff))
    ins.term_base = base
    if table == "base" and base == addr:
        ins.mnemonic = _mnemonic
    # expand macros and put PC in as a literal, fragment by fragment
    ins.frags = [(_fold(_PC_READ.sub(str(b), expand_checked(t, read_hooks, lookups=False))), off)
                 for t, b, off in ins.frags]
    last = ins.frags[-1][0]
    ins.text = "\n".join(t for t, _ in ins.frags)
    # it calls out of the CPU: a port, a memory write (write_slow: the bus,
    # code), a data read where the bus has hooks (its effects, from the templates)
    ins.callout = (effects.port_reads or effects.port_writes or effects.memory_writes
                   or (read_hooks and effects.memory_reads))
    # Where control goes is the spec's (isa: Encoding.flow, the target from
    # the instruction's bytes); the text only gives the statements to keep.
    entry = isa.TABLE_ENTRIES[table][opcode]
    control = ins.control = entry.flow
    if control in isa.LITERAL_TARGET_FLOWS:
        ins.target = _literal_target(memory, ins.term_base)
    if control in (isa.FLOW_CALL, isa.FLOW_CALL_CONDITIONAL) and ins.mnemonic:
        ins.return_address = (addr + entry.encoding.length) & 0xFFFF
    lines = last.split("\n")
    if effects.stops:
        return ins              # it may end the run (EI, HALT, RETN/RETI): the block ends with it
    tstates = int(_RETURN.fullmatch(lines[-1])[2])      # T-states of the way that falls through
    if control == isa.FLOW_RETURN:
        ins.ret_tstates = tstates
    if control == isa.FLOW_NEXT:
        nexts = [line for line in lines if line.startswith(_NEXT_LINE)]
        assert len(nexts) == 1 and not _PC_ASSIGN.search(ins.text), ins.text
        ins.sequential = True
        ins.kind = "seq"
        ins.tstates = tstates
        ins.next = int(nexts[0][len(_NEXT_LINE):])
        return ins
    if control in (isa.FLOW_JUMP, isa.FLOW_CALL):
        # JP nn, JR e, CALL nn, RST p: the statements before PC's assignment
        target = ins.target
        sets_wz = lines[-2] == f"pc = wz = {target}"
        assert sets_wz or lines[-2] == "pc = wz", ins.text
        ins.kind = "jump"
        ins.tstates = tstates
        ins.next = target
        ins.flow = "\n".join(lines[:-2] + ([f"wz = {target}"] if sets_wz else []))
        return ins
    if control not in isa.CONDITIONAL_FLOWS:
        return ins              # JP (HL), RET, HALT: PC known only at run time
    # a conditional branch, a conditional call or return, DJNZ, a repeating
    # block instruction: the taken way is a nested exit, the end falls through
    m = re.fullmatch(r"(?P<head>(?:.*\n)?)if (?P<cond>.+): pc = (?P<to>.+)\nelse: "
                     + _NEXT_LINE + r"(?P<next>\d+)\nreturn (?P<t>\d+)", last, re.S)
    if m:   # JP cc,nn: the one-line if/else as a nested exit
        last = (f"{m['head']}if {m['cond']}:\n    pc = {m['to']}\n    return {m['t']}\n"
                f"{_NEXT_LINE}{m['next']}\nreturn {m['t']}")
        lines = last.split("\n")
        ins.frags[-1] = (last, ins.frags[-1][1])
        ins.text = "\n".join(t for t, _ in ins.frags)
    assert lines[-2].startswith(_NEXT_LINE), ins.text
    ins.kind = "branch"
    ins.tstates = tstates
    ins.next = int(lines[-2][len(_NEXT_LINE):])
    ins.flow = "\n".join(lines[:-2])
    if control == isa.FLOW_REPEAT:
        ins.targets = {ins.term_base}        # PC left on the instruction
    elif control != isa.FLOW_RETURN_CONDITIONAL:
        ins.targets = {ins.target}
    return ins


def _literal_target(memory, addr: int) -> int:
    """The target the bytes of the jump or call at ``addr`` give (nn, e, RST's p)."""
    decoded = isa.decode(memory, addr)
    fields = decoded.fields
    if "nn" in fields:
        return fields["nn"]
    if "e" in fields:
        return fields["e"]
    return int(decoded.encoding.operands[0][1:].rstrip("H"), 16)     # RST p: "#38H"


# ---------------------------------------------------------------------------
# Writing a block's source
# ---------------------------------------------------------------------------

def _shift(text: str, t_off: int, r_off: int) -> str:
    if t_off:
        text = _T_NAME.sub(f"(t + {t_off})", text)
    if r_off:
        text = _R_NAME.sub(f"(r + {r_off})", text)
    return text


def _pc_before(lines: list[str], i: int):
    """What the last assignment to PC before the ``return`` at lines[i] set
    on its path: the expression's text, or None if the path sets no PC (or
    sets it only in a one-line compound statement, which is not followed)."""
    line = lines[i]
    depth = len(line) - len(line.lstrip())
    for j in range(i - 1, -1, -1):
        other = lines[j]
        body = other.lstrip()
        d = len(other) - len(body)
        if d > depth:
            continue
        if d < depth:
            depth = d
            continue
        m = re.match(r"pc = (?:wz = )?(.+)$", body)
        if m:
            return m[1]
        if body.startswith(_NEXT_LINE):
            return body[len(_NEXT_LINE):]
    return None


def _needs_pc_preamble(text: str) -> bool:
    """True if some ``return`` of a final instruction can be reached without
    an assignment to PC (a repeating block instruction leaves PC on itself)."""
    lines = text.split("\n")
    return any(line.lstrip().startswith("return") and _pc_before(lines, i) is None
               for i, line in enumerate(lines))


def _exit(indent: str, pc: int | None, tstates: int, count: int, prefixes: int = 0) -> list[str]:
    """The lines of an exit to PC = ``pc`` (None: PC is already set)."""
    lines = [] if pc is None else [f"{indent}pc = {pc}"]
    if tstates:
        lines.append(f"{indent}t += {tstates}")
    lines.append(f"{indent}r += {count}")
    if prefixes:
        lines.append(f"{indent}r_extra += {prefixes}")
    lines.append(f"{indent}return")
    return lines


_PREFIX_M1 = "r_extra += 1"


def _prefix_m1s(frags) -> int | None:
    """How many prefix M1 counts (``r_extra += 1`` lines) the instruction's
    fragments make, if that is all they do with ``r_extra`` (then the block
    adds them up and writes them back once at each exit); None if it also
    reads or sets ``r_extra`` (LD A,R, LD R,A, an ignored prefix)."""
    lines = [line for text, _ in frags for line in text.split("\n")]
    count = sum(1 for line in lines if line == _PREFIX_M1)
    mentions = sum(len(re.findall(r"\br_extra\b", line)) for line in lines)
    return count if count == mentions else None


# The counted-loop idioms summarised (see _loop_summary): the instructions of
# the loop body before its last one, by mnemonic, and the counter they count
# down (an 8-bit register, or a register pair as (high, low)).
_PAIRS = {"BC": ("b", "c"), "DE": ("d", "e"), "HL": ("h", "l")}
_COUNTED_BODIES: dict[tuple[str, ...], object] = {(): "b"}          # DJNZ to itself
for _reg in "BCDEHLA":
    _COUNTED_BODIES[(f"DEC {_reg}",)] = _reg.lower()               # DEC r / JR NZ
for _pair, (_hi, _lo) in _PAIRS.items():
    for _first, _second in ((_hi, _lo), (_lo, _hi)):                # DEC rr / LD A,hi / OR lo
        _COUNTED_BODIES[(f"DEC {_pair}", f"LD A,{_first.upper()}", f"OR {_second.upper()}")] = (_hi, _lo)
_COUNTED_LAST = {(): ("DJNZ e",)}
_NZ_BRANCHES = ("JR NZ,e", "JP NZ,nn")
# an unprefixed handler's mnemonic -> its opcode
_OPCODE_OF = {m: op for (table, op), (m, _body, _params) in _TEMPLATES.items() if table == "base"}


def _opcode(ins: Instruction) -> int:
    """The opcode byte of an unprefixed instruction (its table slot in "base")."""
    return _OPCODE_OF[ins.mnemonic]


def _loop_summary(start: int, instrs: list[Instruction], pre_total: int, options: BlockOptions) -> list[str]:
    """The source that fast-forwards a counted loop, or [] if the block is not one.

    A block that is one of the idioms of _COUNTED_BODIES (the delay loop
    ``DEC BC / LD A,B / OR C / JR NZ``, ``DEC r / JR NZ``, ``DJNZ`` to
    itself) keeps no state from one pass to the next but its counter: every
    other register it writes (A, F but its carry, Q, WZ) is written again by
    the next pass before it is read, and nothing calls out of the CPU.  So
    the taken passes before the last pass that would run (the last before the
    counter's exit, or the last whose final instruction starts before
    ``stop``) are one step: the counter, T-states and instruction count
    advanced by that many passes, WZ set as a taken branch sets it.  The loop
    code below then runs that last pass as it always does, so the run ends,
    and the flags, Q and WZ are left, exactly as without this
    (tests/z80/test_blocks.py runs both against the closure engine)."""
    if not options.on("summarise_loops"):
        return []
    last = instrs[-1]
    body = tuple(ins.mnemonic for ins in instrs[:-1])
    if last.kind != "branch" or last.targets != {start} or any(not m for m in body):
        return []
    counter = _COUNTED_BODIES.get(body)
    if counter is None or last.mnemonic not in (_COUNTED_LAST.get(body, _NZ_BRANCHES)):
        return []
    # the taken branch's T-states, from the spec (the idioms' branches are unprefixed)
    per_pass = pre_total + isa.TABLE_ENTRIES["base"][_opcode(last)].tstates_taken
    if isinstance(counter, tuple):
        value, mask = f"({counter[0]} << 8 | {counter[1]})", "0xFFFF"
        store = [f"    x = ({value} - skip) & 0xFFFF", f"    {counter[0]} = x >> 8", f"    {counter[1]} = x & 0xFF"]
    else:
        value, mask = counter, "0xFF"
        store = [f"    {counter} = ({counter} - skip) & 0xFF"]
    return [
        "# a counted loop: the taken passes before the last one to run, in one step",
        f"skip = ({value} - 1) & {mask}",
        f"fit = (stop - t - {pre_total + 1}) // {per_pass}",
        "if fit < skip: skip = fit",
        "if skip > 0:",
        *store,
        f"    t += skip * {per_pass}",
        f"    r += skip * {len(instrs)}",
        f"    wz = {start}",
    ]


def _callouts_only_before_exits(out: list, begin: int, ind: str) -> bool:
    """True if every call out of the CPU in the instruction's lines is on a
    nested path that leaves the block (a taken CALL cc pushes, then exits):
    the path that goes on in the block called nothing, so it needs no
    ``stop`` test."""
    top = len(ind)
    found = False
    for i in range(begin, len(out)):
        if not _CALLOUT.search(out[i]):
            continue
        found = True
        if len(out[i]) - len(out[i].lstrip()) <= top:
            return False
        for j in range(i + 1, len(out)):
            if len(out[j]) - len(out[j].lstrip()) <= top:
                return False
            if out[j].strip() == "return":
                break
        else:
            return False
    return found


def _slow_write_tail(out: list, begin: int, ind: str, text: str) -> str:
    """Where the ``stop`` test after an instruction that calls out goes.

    If its only call-outs are memory writes off the direct path
    (``write_slow``) and its last statement is the ``else:`` of such a write
    (a store such as LD (IX+d),r or PUSH ends with it), only that branch can
    have set ``stop``: the test goes inside it (out is rewritten so), and the
    direct path runs on without it.  Otherwise the test follows the
    instruction at the block's level."""
    if set(_CALLOUT.findall(text)) != {"write_slow("}:
        return ind
    top = len(ind)
    for i in range(len(out) - 1, begin - 1, -1):
        line = out[i]
        if len(line) - len(line.lstrip()) > top:
            continue
        if len(line) - len(line.lstrip()) < top or not line[top:].startswith("else:"):
            return ind
        # the else of the direct store's if, and no slow write before it
        head = next((j for j in range(i - 1, begin - 1, -1)
                     if len(out[j]) - len(out[j].lstrip()) == top), None)
        if (head is None or not out[head][top:].startswith(("if direct[", "if direct2["))
                or any("write_slow(" in out[j] for j in range(begin, head))):
            return ind
        rest = line[top + len("else:"):].strip()
        if rest:                    # else: write_slow(...) on one line
            out[i] = ind + "else:"
            out.insert(i + 1, ind + "    " + rest)
        return ind + "    "
    return ind


class Step:
    """One instruction on a path of a block's tree (block_instructions).

    ``taken``: the path followed where a conditional branch, call or return
    is taken (nested under its ``if``; the untaken path goes on after it),
    or None where the taken path is a side exit.  ``ret_to``: for RET, and
    for the taken arm of RET cc, the return address a CALL earlier on the
    same path pushed; the block goes on there when the popped address is
    that one, and exits with PC = the popped address otherwise.  ``back``:
    the path goes on at the block's start (a back edge: the block loops).
    An empty ``taken`` is a taken arm that is such a back edge."""

    __slots__ = ("ins", "taken", "ret_to", "back")

    def __init__(self, ins: Instruction) -> None:
        self.ins = ins
        self.taken: list[Step] | None = None
        self.ret_to: int | None = None
        self.back = False


class Block(list):
    """A block's instructions in source order (every copy of a duplicated
    tail included), with ``tree``: its paths as Steps."""

    tree: list[Step]


def _taken_return(ins: Instruction):
    """A branch's single nested ``return`` (its taken path) in ``ins.flow``:
    (line index, where it goes: a literal PC, or "ret" for an unprefixed
    RET cc), or None (a repeat: its taken path stays on itself)."""
    lines = ins.flow.split("\n")
    nested = [i for i, line in enumerate(lines) if line.startswith(" ") and _RETURN.fullmatch(line)]
    if len(nested) != 1:
        return None
    if ins.control in isa.LITERAL_TARGET_FLOWS:
        return nested[0], ins.target
    if ins.control == isa.FLOW_RETURN_CONDITIONAL and ins.mnemonic:
        return nested[0], "ret"
    return None


def _return_address(ins: Instruction) -> int | None:
    """The return address an unprefixed CALL nn / CALL cc,nn / RST p pushes
    (the instruction after it)."""
    return ins.return_address


def _ret_tstates(ins: Instruction) -> int | None:
    """RET's T-states, if it is the plain RET this block can follow."""
    if ins.control != isa.FLOW_RETURN or not ins.mnemonic or ins.kind != "end":
        return None
    return ins.ret_tstates


def _taken_tstates(ins: Instruction) -> int:
    i, _to = _taken_return(ins)
    return int(_RETURN.fullmatch(ins.flow.split("\n")[i])[2])


def _step_tstates(step: Step) -> int:
    """T-states from a step's start to where its path goes on (untaken, or RET's return)."""
    if step.ret_to is not None and step.ins.kind == "end":
        return _ret_tstates(step.ins)
    return step.ins.tstates


def _is_final(step: Step, last: bool) -> bool:
    """The path's last step, written as today's final instruction (its own exits)."""
    return last and step.taken is None and step.ret_to is None and not step.back and not step.ins.sequential


def _last_starts(steps: list[Step], offset: int = 0):
    """The T-state offset at which each path's last instruction starts."""
    for j, step in enumerate(steps):
        if j == len(steps) - 1:
            yield offset
        if step.taken is not None:
            yield from _last_starts(step.taken, offset + _taken_tstates(step.ins))
        if j < len(steps) - 1:
            offset += _step_tstates(step)


def _finals(steps: list[Step]):
    """The final instructions (see _is_final) of every path."""
    for j, step in enumerate(steps):
        if step.taken is not None:
            yield from _finals(step.taken)
        if _is_final(step, j == len(steps) - 1):
            yield step.ins


def _forks(steps: list[Step]) -> bool:
    return any(s.taken is not None or s.ret_to is not None or s.back for s in steps)


def _back_edges(steps: list[Step]) -> bool:
    return any(s.back or s.taken == [] or (s.taken is not None and _back_edges(s.taken)) for s in steps)


def _signature(steps: list[Step]) -> tuple:
    """The tree's shape: part of the code cache's key."""
    return tuple((s.ins.addr, s.ret_to, s.back, None if s.taken is None else _signature(s.taken))
                 for s in steps)


def block_source(start: int, instrs, loop_allowed: bool, options: BlockOptions = DEFAULT_OPTIONS) -> str:
    """The Python source of ``def blk():`` running ``instrs`` from ``start``
    (a Block from block_instructions, or a plain list: one straight path):
    block_ir written out."""
    return _ir().unparse(block_ir(start, instrs, loop_allowed, options))


def block_ir(start: int, instrs, loop_allowed: bool, options: BlockOptions = DEFAULT_OPTIONS) -> list:
    """The body of ``def blk():`` as IR statements (emu/z80/ir.py), through
    the IR passes that ``options`` turns on."""
    tree = getattr(instrs, "tree", None)
    if tree is None:
        tree = [Step(ins) for ins in instrs]
    pre_max = max(_last_starts(tree))      # the latest start of any path's last instruction
    loop = loop_allowed and (_back_edges(tree) or any(
        last.term_base == start or re.search(rf"(?<![\w.]){start}(?!\w)", last.text) is not None
        for last in _finals(tree)))
    out: list[str] = []
    if pre_max:
        out += [f"if t + {pre_max} >= stop:", "    return run_singles()"]
    ind = ""
    if loop:
        if not _forks(tree):
            out += _loop_summary(start, [s.ins for s in tree], pre_max, options)
        out.append("while True:")
        ind = "    "
    _emit_path(out, tree, ind, 0, 0, 0, start, loop, pre_max, options)
    return _post_passes("\n".join(line for line in out if line is not None), options)


def _arm_lines(out: list, here: str) -> int:
    """Where the arm indented ``here`` that ends ``out`` begins (after its ``if``)."""
    depth = len(here)
    j = len(out)
    while j > 0 and (out[j - 1] is None or len(out[j - 1]) - len(out[j - 1].lstrip()) >= depth):
        j -= 1
    return j


def _emit_instruction(out: list, step: Step | None, ins: Instruction, ind: str, offset: int, k: int,
                      prefixes: int, counted, follow) -> None:
    """A non-final instruction's lines: side exits where it branches, or
    (``follow``: the emitter of the taken path) the taken path nested
    under its ``if``; RET followed: the guard on the popped address."""
    frags = list(ins.frags)
    if ins.kind in ("jump", "branch"):
        frags[-1] = (ins.flow, frags[-1][1])
    taken = _taken_return(ins) if follow is not None and step.taken is not None else None
    first = len(out)
    for f_index, (text, toff) in enumerate(frags):
        lines = _shift(text, offset + toff, k + 1).split("\n")
        for i, line in enumerate(lines):
            if counted and line == _PREFIX_M1:
                continue
            if not (line.startswith(_NEXT_LINE) or _RETURN.fullmatch(line)):
                out.append(ind + line)
                continue
            m = _RETURN.fullmatch(line)
            if m is None:
                continue
            if not m[1]:
                if follow is not None and step.ret_to is not None and ins.kind == "end":
                    # RET to the known caller: on if the popped address is that one
                    test = f"pc != {step.ret_to}"
                    if any(_CALLOUT.search(x) for x in out[first:] if x is not None):
                        test += " or stop < 0"
                    out.append(f"{ind}if {test}:")
                    out += _exit(ind + "    ", None, offset + int(m[2]), k + 1, prefixes)
                continue
            if ins.kind != "branch":
                continue
            here = ind + m[1]
            if taken is not None and f_index == len(frags) - 1 and i == taken[0]:
                to = offset + int(m[2])
                begin = max(first, _arm_lines(out, here))
                callout = any(_CALLOUT.search(x) for x in out[begin:] if x is not None)
                if taken[1] == "ret":
                    test = f"pc != {step.ret_to}" + (" or stop < 0" if callout else "")
                    out.append(f"{here}if {test}:")
                    out += _exit(here + "    ", None, to, k + 1, prefixes)
                else:
                    # PC is set at the path's exits: drop its store on the way in
                    for j in range(len(out) - 1, begin - 1, -1):
                        line_j = out[j]
                        if line_j is None or len(line_j) - len(line_j.lstrip()) != len(here):
                            continue
                        pm = re.fullmatch(r"(\s*)pc = (wz = .+|wz)", line_j)
                        if pm:
                            if pm[2] == "wz":
                                del out[j]
                            else:
                                out[j] = pm[1] + pm[2]
                            break
                    if callout:
                        out.append(f"{here}if stop < 0:")
                        out += _exit(here + "    ", taken[1], to, k + 1, prefixes)
                follow(here, to)
                continue
            if _pc_before(lines, i) is None:
                out.append(f"{here}pc = {ins.term_base}")
            out += _exit(here, None, offset + int(m[2]), k + 1, prefixes)


def _back_edge(indent: str, start: int, tstates: int, count: int, prefixes: int, loop: bool,
               pre_max: int) -> list[str]:
    """A path that goes on at the block's start: the next pass, if it fits before stop."""
    if not loop:
        return _exit(indent, start, tstates, count, prefixes)
    lines = [f"{indent}t += {tstates}", f"{indent}r += {count}"]
    if prefixes:
        lines.append(f"{indent}r_extra += {prefixes}")
    return lines + [f"{indent}if t + {pre_max} < stop:", f"{indent}    continue",
                    f"{indent}pc = {start}", f"{indent}return"]


def _emit_path(out: list, steps: list[Step], ind: str, offset: int, k0: int, prefixes: int,
               start: int, loop: bool, pre_max: int, options: BlockOptions) -> None:
    """One path of the tree from T-state ``offset`` and instruction ``k0``
    of the pass, with ``prefixes`` prefix M1s not yet added to r_extra.
    Each instruction opens with its Mark (ir.Mark: PLAIN, FORK, or LAST for
    the path's last), which the passes along a path go by."""
    n = len(steps)
    for j, step in enumerate(steps):
        ins = step.ins
        k = k0 + j
        last = j == n - 1
        if _is_final(step, last):
            _emit_final(out, ins, ind, offset, k + 1, prefixes, start, loop, pre_max)
            break
        forked = step.taken is not None or step.ret_to is not None
        mark = _ir().Mark
        kind = mark.LAST if last else mark.FORK if forked else mark.PLAIN
        out.append(f"{ind}__mark__({ins.addr}, {kind})")
        begin = len(out)
        frags = list(ins.frags)
        if ins.kind in ("jump", "branch"):
            frags[-1] = (ins.flow, frags[-1][1])
        counted = _prefix_m1s(frags)
        if counted is None and prefixes:
            out.append(f"{ind}r_extra += {prefixes}")
            prefixes = 0
        prefixes += counted or 0
        if forked:
            # where the untaken path needs a stop test: as if the taken path were a side exit
            scratch: list[str] = []
            _emit_instruction(scratch, step, ins, ind, offset, k, prefixes, counted, None)
            untaken_stop = (ins.kind != "end" and ins.callout
                            and not _callouts_only_before_exits(scratch, 0, ind))

            def follow(here, to, step=step, k=k, prefixes=prefixes):
                if step.taken:
                    _emit_path(out, step.taken, here, to, k + 1, prefixes, start, loop, pre_max, options)
                else:
                    out.extend(_back_edge(here, start, to, k + 1, prefixes, loop, pre_max))
        else:
            follow = None
        _emit_instruction(out, step, ins, ind, offset, k, prefixes, counted, follow)
        offset += _step_tstates(step)
        following = step.ret_to if ins.kind == "end" else ins.next
        if last and step.back:
            out += _back_edge(ind, start, offset, k + 1, prefixes, loop, pre_max)
        elif last:
            out += _exit(ind, following, offset, k + 1, prefixes)
        elif forked:
            if untaken_stop:
                out.append(f"{ind}if stop < 0:")
                out += _exit(ind + "    ", following, offset, k + 1, prefixes)
        elif ins.callout and not _callouts_only_before_exits(out, begin, ind):
            inner = _slow_write_tail(out, begin, ind, ins.text)
            out.append(f"{inner}if stop < 0:")
            out += _exit(inner + "    ", ins.next, offset, k + 1, prefixes)


def _emit_final(out: list, last: Instruction, ind: str, pre_total: int, n: int, prefixes: int,
                start: int, loop: bool, pre_max: int) -> None:
    """A path's last instruction, which sets PC itself: the instruction
    count written back first, then its own exits; a taken branch back to
    ``start`` loops while the next pass fits before stop (``pre_max``: the
    latest start of any path's last instruction)."""
    out.append(f"{ind}__mark__({last.addr}, {_ir().Mark.LAST})")
    out.append(f"{ind}r += {n}")
    if prefixes:
        out.append(f"{ind}r_extra += {prefixes}")
    # The path's T-states before its last instruction go into each of
    # that instruction's returns when it does not read t (a jump, a
    # branch, a return: no port), so every exit adds t once.
    final_text = "\n".join(text for text, _toff in last.frags)
    folded = pre_total if not _T_NAME.search(final_text) else 0
    if pre_total and not folded:
        out.append(f"{ind}t += {pre_total}")
    if _needs_pc_preamble(last.frags[-1][0]):
        out.append(f"{ind}pc = {last.term_base}")
    wz_literal = None       # WZ's value where the instruction set it to a literal at its top level
    for text, toff in last.frags:
        for line in _shift(text, toff, 0).split("\n"):
            if line.startswith(_NEXT_LINE):
                out.append(ind + "pc = " + line[len(_NEXT_LINE):])
                continue
            m = _RETURN.fullmatch(line)
            if m is None:
                m2 = re.fullmatch(r"(\s*)" + _NEXT_LINE + r"(\d+)", line)
                if m2:
                    out.append(f"{ind}{m2[1]}pc = {m2[2]}")
                else:
                    out.append(ind + line.replace(_NEXT_LINE, "pc = "))
                literal = re.fullmatch(r"wz = (\d+)", line)
                if literal:
                    wz_literal = int(literal[1])
                elif _WZ_ASSIGN.search(line):
                    wz_literal = None
                continue
            here = ind + m[1]
            # PC just set to a literal (or to WZ holding one) at this level:
            # the loop test is static
            target = re.fullmatch(re.escape(here) + r"pc = (?:wz = )?(\d+)", out[-1])
            to = int(target[1]) if target else None
            if to is None and out[-1] == f"{here}pc = wz" and wz_literal is not None:
                to = wz_literal
            out_t = int(m[2]) + folded
            if loop and to == start:
                # back to the top: PC is set only when the loop ends (no
                # block code reads the PC cell; every exit sets it)
                out[-1] = out[-1].replace("pc = ", "", 1) if target and "wz = " in out[-1] else None
                out.append(f"{here}t += {out_t}")
                out.append(f"{here}if t + {pre_max} < stop:")
                out.append(f"{here}    continue")
                out.append(f"{here}pc = {start}")
            elif loop and to is None:
                out.append(f"{here}t += {out_t}")
                out.append(f"{here}if pc == {start} and t + {pre_max} < stop:")
                out.append(f"{here}    continue")
            else:
                out.append(f"{here}t += {out_t}")
            out.append(f"{here}return")


# ---------------------------------------------------------------------------
# Passes over the block IR, after the paths are written out
# ---------------------------------------------------------------------------
#
# block_source writes each path's instructions out as the templates give
# them; the block is then parsed once into statement objects (emu/z80/ir.py)
# and three passes rewrite it, each a function from that form to that form
# in a module of its own (emu/z80/passes/), along the paths of its tree (a
# nested body is a fork's arm or a rare branch such as a write off the
# direct path):
#   virtual_sp   SP as the cell plus an offset known on the path,
#   known_pairs  register pairs set to literals folded, EA not recomputed,
#   sink_wz      WZ stored only where it can be seen.
# The block is compiled from the IR's ast (block_source writes it out as text).

_IR_PASSES: tuple = ()          # (name, run) of each pass, in order: _ir() fills it


def _ir():
    """emu/z80/ir.py, with _IR_PASSES filled, imported when the first block is
    compiled (a run whose blocks all come from the disk cache compiles none)."""
    global _IR_PASSES
    # start-up: the IR and its passes are 80 ms of imports a warm run does without
    from emu.z80 import ir
    from emu.z80.passes import dead_stores, known_pairs, q_marker, sink_wz, virtual_sp

    if not _IR_PASSES:
        _IR_PASSES = (("q_marker", q_marker.run), ("dead_stores", dead_stores.run),
                      ("virtual_sp", virtual_sp.run), ("known_pairs", known_pairs.run),
                      ("sink_wz", sink_wz.run))
    return ir


def _post_passes(source: str, options: BlockOptions) -> list:
    """``source`` as IR, through the IR passes that are on."""
    body = _ir().parse(source)
    for name, run in _IR_PASSES:
        if options.on(name):
            body = run(body)
    return body


# Every closure cell of the core a block may use.
_BLOCK_CELLS = frozenset(_handlers._CELLS) | {
    "memory", "bus_read", "bus_write", "io_read", "io_write", "code_map", "invalidate", "run_singles",
    "direct", "direct2", "write_slow",
}

#: The handlers' lookup tables a block uses too, after its passes (ir.lookup_forms).
_LOOKUP_TABLES = frozenset(_lookups.TABLES)

_code_objects: dict[tuple, types.CodeType] = {}
#: _KNOWN_STARTS[start]: this process has compiled (or loaded) a block at
#: ``start``, for some bytes and options (BlockOptions.known_after).  A hint
#: only: what is installed is always found by the whole key.
_KNOWN_STARTS = bytearray(0x10000)
#: Blocks one process writes to the disk cache at most (the first compiled:
#: a command's start-up and the hot code of a short run; a long run such as
#: ZEXALL's compiles thousands it need not leave behind).
MAX_STORED_BLOCKS = 256
_stored_blocks = [0]


def _compile_block(start: int, instrs: list[Instruction], loop_allowed: bool, key: tuple,
                   options: BlockOptions) -> types.CodeType:
    code = _code_objects.get(key)
    if code is not None:
        return code
    if loop_allowed:
        _KNOWN_STARTS[start] = 1
    # the disk cache (emu/common/cache.py): the key says everything the code
    # is made from (start, options, bus, tree, bytes) and sources.key the rest
    disk_key = sources.key("z80-block", repr(key))
    code = cache.load("z80-block", disk_key)
    if code is cache.MISSING:
        body = block_ir(start, instrs, loop_allowed, options)
        used = set()
        for statement in body:
            used |= statement.loads | statement.stores
        code = _ir().compile_function(body, "blk", sorted(_BLOCK_CELLS & used), f"<Z-80 block {start:04X}>",
                                      _LOOKUP_TABLES)
        if _stored_blocks[0] < MAX_STORED_BLOCKS:
            _stored_blocks[0] += cache.store("z80-block", disk_key, code)
    if len(_code_objects) >= MAX_CODE_OBJECTS:
        del _code_objects[next(iter(_code_objects))]
    _code_objects[key] = code
    return code


def forget_code() -> None:
    """Forget every code object, decoded instruction and known start of this
    process (the disk cache is left alone): the next CPU compiles as the
    first one did, as a benchmark of fresh code needs."""
    _code_objects.clear()
    _decoded.clear()
    _KNOWN_STARTS[:] = bytes(0x10000)


def block_instructions(memory, pc: int, volatile=lambda ins: False,
                       read_hooks: bool = True, options: BlockOptions = DEFAULT_OPTIONS) -> Block:
    """The block starting at ``pc``, as a tree of paths (Block.tree).

    A path follows the code through jumps and calls to literal targets, and
    past conditional branches: where the branch is taken, the path forks
    (its taken arm is followed as a nested path, the tail both arms share
    duplicated) while the tree has room (``options``: max_tree_instructions,
    max_forks on a path), else the taken path is a side exit.  RET, and RET cc taken,
    go on at the return address a CALL earlier on the path pushed (guarded
    at run time: see Step).  A path ends at an instruction that ends blocks,
    a branch back to ``pc`` (the block then loops), an address already on
    the path, a volatile instruction (not included), or
    max_block_instructions on the path."""
    block = Block()
    budget = [options.max_tree_instructions]
    max_length, max_forks = options.max_block_instructions, options.max_forks
    max_unrolls = options.max_unrolls if options.on("unroll_loops") else 0

    def path(addr: int, on_path: set, forks: int, rets: tuple, length: int, unrolls: int = 0) -> list[Step]:
        steps: list[Step] = []
        while length < max_length and budget[0] > 0:
            ins = decode(memory, addr, read_hooks)
            if volatile(ins):
                break
            step = Step(ins)
            steps.append(step)
            block.append(ins)
            budget[0] -= 1
            length += 1
            on_path.add(addr)
            if ins.kind == "end":
                to = rets[-1] if rets else None
                if to is None or _ret_tstates(ins) is None:
                    break
                if to == pc:
                    step.ret_to = to
                    step.back = True       # back to the block's start: it loops
                    break
                if to in on_path or length >= max_length or budget[0] <= 0:
                    break
                step.ret_to = to
                rets = rets[:-1]
                addr = to
                continue
            if ins.kind == "jump" and ins.next == pc:
                break                  # the back edge of a loop: last, so the block loops
            if ins.kind == "branch" and pc in ins.targets:
                break
            if (ins.kind == "branch" and forks < max_forks and budget[0] > 1
                    and (ins.next not in on_path or ins.next == pc)):
                taken = _taken_return(ins)
                to = None
                unrolled = False
                if taken is not None and taken[1] == "ret":
                    if rets and (rets[-1] not in on_path or rets[-1] == pc):
                        to = rets[-1]
                elif taken is not None and taken[1] not in on_path:
                    to = taken[1]
                elif taken is not None and taken[1] != pc and unrolls < max_unrolls:
                    to = taken[1]           # an inner loop: its next pass, on a path of its own
                    unrolled = True
                if to is not None:
                    pushed = _return_address(ins)
                    arm_rets = (rets[:-1] if taken[1] == "ret" else
                                rets + (pushed,) if pushed is not None else rets)
                    budget[0] -= 1              # room for the untaken path's next instruction
                    arm = [] if to == pc else path(to, set() if unrolled else set(on_path), forks + 1,
                                                   arm_rets, length, unrolls + unrolled)
                    budget[0] += 1
                    if arm or to == pc:         # (empty: a back edge to the start)
                        step.taken = arm
                        if taken[1] == "ret":
                            step.ret_to = to
            if ins.kind == "jump":
                pushed = _return_address(ins)
                if pushed is not None:
                    rets = rets + (pushed,)
            if ins.next == pc and ins.kind != "jump":
                step.back = True           # back to the block's start: it loops
                break
            if ins.next in on_path:
                break                      # into the path again: end it there
            addr = ins.next
        if steps and steps[-1].ins.kind == "end" and not steps[-1].back:
            steps[-1].ret_to = None        # no room after it: RET as it is, the last
        return steps

    block.tree = path(pc, set(), 0, (), 0)
    return block


# ---------------------------------------------------------------------------
# The per-CPU cache
# ---------------------------------------------------------------------------

class BlockCache:
    """The compiled blocks of one CPU, what they were built from, and their
    invalidation.  ``blocks[addr]`` / ``singles[addr]`` hold the function to
    call with PC = addr (until compiled: ``cold`` / none, the core's counting
    entries, which compile on the BlockOptions.hot_after-th call)."""

    def __init__(self, code_map: bytes, blocks: list, singles: dict, direct: bytes,
                 direct2: bytes, heat: list, single_heat: dict, window: tuple[int, int],
                 read_hooks: bool) -> None:
        # code_map, direct and direct2 start as read-only arrays shared by
        # every CPU (no code, and a window's direct bytes, _window_arrays):
        # a CPU that only steps (SingleStepTests: a CPU per instruction)
        # makes no 64K arrays.  The first compile gives this CPU its own
        # (_own), in the core's cells too.
        self.owned = False
        self.code_map = code_map
        self.heat = heat                     # entries of each start not compiled yet (tiering)
        self.single_heat = single_heat       # the same for single-instruction blocks
        self.direct = direct                 # 1: a CPU write stores into memory directly
        self.direct2 = direct2               # direct2[x]: direct[x] and direct[x + 1] (a PUSH)
        self.window = window                 # the bus's write_floor, write_ceiling in direct
        self.blocks = blocks
        self.singles = singles
        self.shadow = None                   # code bytes as they were when compiled (_own)
        self.smc_hits = None                 # writes into compiled code, per address, saturating (_own)
        self.live: dict[tuple[int, int], tuple[int, ...]] = {}   # (kind, start) -> its byte addresses
        self.early: set[int] = set()         # starts warm() set to be tried early (known_after)
        self.owners: dict[int, set] = {}
        self.memory = None
        self.read_hooks = read_hooks  # compiled for a bus with a hooked read range (check_bus)
        self.options = DEFAULT_OPTIONS  # how blocks are built (build() sets it); in the code key
        # statistics (Z80.block_stats())
        self.compiled = 0
        self.compile_seconds = 0.0
        self.invalidations = 0
        self.flushes = 0

    def bind(self, holder, interp_one, cold) -> None:
        """``holder``: a function of the core that names every cell a block
        may use (_CELL_HOLDER); ``cells`` is made from it when first needed
        (a CPU that only steps never needs it)."""
        self._holder, self._cells = holder, None
        self.interp_one = interp_one
        self.cold = cold                     # blocks[start] of a start not compiled yet

    @property
    def cells(self) -> dict:
        """The core's cells a block may use, by name."""
        if self._cells is None:
            holder = self._holder
            self._cells = dict(zip(holder.__code__.co_freevars, holder.__closure__))
        return self._cells

    def _own(self) -> None:
        """This CPU's own code_map, direct and direct2 (copies of the shared
        ones, put in the core's cells where the handlers and blocks read
        them), shadow and smc_hits: before anything marks code."""
        if self.owned:
            return
        self.owned = True
        self.code_map = bytearray(self.code_map)
        self.direct = bytearray(self.direct)
        self.direct2 = bytearray(self.direct2)
        self.shadow = bytearray(0x10000)
        self.smc_hits = bytearray(0x10000)
        for name in ("code_map", "direct", "direct2"):
            self.cells[name].cell_contents = getattr(self, name)

    # -- compiling ----------------------------------------------------------
    def _volatile(self, ins: Instruction) -> bool:
        hits = self.smc_hits
        return hits is not None and any(hits[x] >= VOLATILE_AFTER for x in ins.addrs)

    def compile_block(self, pc: int):
        memory = self.cells["memory"].cell_contents
        instrs = block_instructions(memory, pc, self._volatile, self.read_hooks, self.options)
        if not instrs:
            self.blocks[pc] = self.interp_one
            self.heat[pc] = HOT
            return self.interp_one
        key = self._key(0, pc, instrs, memory)
        if pc in self.early:
            # tried early (known_after): only if the process holds its code now
            self.early.discard(pc)
            if key not in _code_objects:
                self.heat[pc] = self.options.known_after      # its entries so far: count on
                return None
        return self._install(0, pc, instrs, memory, key)

    def warm(self) -> None:
        """At the first run(): the starts this process knows (_KNOWN_STARTS)
        count from hot_after - known_after, so they are tried on their
        known_after-th entry (compile_block)."""
        head = self.options.hot_after - self.options.known_after
        if head <= 0 or not any(_KNOWN_STARTS):
            return
        known = numpy.flatnonzero(numpy.frombuffer(_KNOWN_STARTS, numpy.uint8)).tolist()
        heat = self.heat
        for start in known:
            heat[start] = head
        self.early = set(known)

    def _key(self, kind: int, start: int, instrs: list[Instruction], memory) -> tuple:
        """The code cache's key of the block ``instrs`` at ``start``: all it is made from."""
        tree = getattr(instrs, "tree", None)
        return (start, kind == 0, self.options, self.read_hooks,
                None if tree is None else _signature(tree),
                bytes(memory[x] for ins in instrs for x in ins.addrs))

    def compile_single(self, pc: int):
        memory = self.cells["memory"].cell_contents
        ins = decode(memory, pc, self.read_hooks)
        if self._volatile(ins):
            self.singles[pc] = self.interp_one
            return self.interp_one
        return self._install(1, pc, [ins], memory)

    def _install(self, kind: int, start: int, instrs: list[Instruction], memory, key: tuple | None = None):
        if len(self.live) >= MAX_LIVE_BLOCKS:
            self.flush()
        self._own()
        began = time.perf_counter()
        addrs = [x for ins in instrs for x in ins.addrs]
        loop_allowed = kind == 0
        if key is None:
            key = self._key(kind, start, instrs, memory)
        code = _compile_block(start, instrs, loop_allowed, key, self.options)
        cells = self.cells
        fn = types.FunctionType(code, _block_globals, code.co_name, None,
                                tuple(cells[name] for name in code.co_freevars))
        span = tuple(set(addrs))
        code_map, shadow, owners = self.code_map, self.shadow, self.owners
        for x in span:
            # a byte that older blocks were built from, changed around the CPU
            # since (a loader, a test, between step()s): they are stale, and
            # the shadow must not take the new byte while they live on it
            if code_map[x] and shadow[x] != memory[x]:
                self.invalidate(x)
        self.live[(kind, start)] = span
        direct, direct2 = self.direct, self.direct2
        for x in span:
            code_map[x] = 1
            direct[x] = direct2[x] = direct2[x - 1] = 0     # direct2[-1] is direct2[FFFFH]: 0 anyway
            shadow[x] = memory[x]
            owners.setdefault(x, set()).add((kind, start))
        if kind == 0:
            self.blocks[start] = fn
            self.heat[start] = HOT
        else:
            self.singles[start] = fn
        self.compiled += 1
        self.compile_seconds += time.perf_counter() - began
        return fn

    # -- invalidating -------------------------------------------------------
    def invalidate(self, addr: int) -> None:
        """Forget every block built from the byte at ``addr`` (it was written)."""
        self._own()
        self.invalidations += 1
        if self.smc_hits[addr] < 255:
            self.smc_hits[addr] += 1
        keys = self.owners.pop(addr, ())
        self.code_map[addr] = 0
        floor, ceiling = self.window
        direct = self.direct
        direct[addr] = floor <= addr < ceiling
        self._pairs(addr)
        for key in keys:
            span = self.live.pop(key, None)
            if span is None:
                continue
            kind, start = key
            # the start goes back to cold, its count from 0 (promotion left it
            # there): what runs there next is the handlers on the new bytes,
            # then a block built from them
            if kind == 0:
                self.blocks[start] = self.cold
                self.heat[start] = 0
            else:
                self.singles.pop(start, None)
            for x in span:
                holders = self.owners.get(x)
                if holders is not None:
                    holders.discard(key)
                    if not holders:
                        del self.owners[x]
                        self.code_map[x] = 0
                        direct[x] = floor <= x < ceiling
                        self._pairs(x)

    def _pairs(self, x: int) -> None:
        """direct2 at x - 1 and x after direct[x] changed."""
        direct, direct2 = self.direct, self.direct2
        if x:
            direct2[x - 1] = direct[x - 1] & direct[x]
        if x < 0xFFFF:
            direct2[x] = direct[x] & direct[x + 1]

    def flush(self) -> None:
        """Forget every compiled block (the cap was reached, or memory was replaced)."""
        self.flushes += 1
        self.live.clear()
        self.owners.clear()
        if self.owned:
            self.code_map[:] = NO_CODE
        self._fill_direct()
        if self.blocks:
            self.blocks[:] = [self.cold] * 0x10000
        self.singles.clear()
        if self.heat:
            self.heat[:] = _no_heat()
        self.early.clear()
        self.single_heat.clear()

    def set_window(self, floor: int, ceiling: int) -> None:
        """The bus's direct write window (refresh_bus gives it at every run/step)."""
        if (floor, ceiling) != self.window:
            self.window = (floor, ceiling)
            self._fill_direct()

    def _fill_direct(self) -> None:
        floor, ceiling = self.window
        shared = _window_arrays(floor, ceiling)
        if not self.owned:
            self.direct, self.direct2 = shared
            cells = self.cells
            cells["direct"].cell_contents, cells["direct2"].cell_contents = shared
            return
        direct, direct2 = self.direct, self.direct2
        direct[:], direct2[:] = shared
        if self.owners:
            for x in self.owners:
                direct[x] = 0
            pairs = numpy.frombuffer(direct, numpy.uint8)
            direct2[:0xFFFF] = (pairs[:0xFFFF] & pairs[1:0x10000]).tobytes()

    def check_bus(self) -> None:
        """At run() / step(): blocks compiled for a bus without read hooks
        read memory directly; if the bus now has a hooked range (or no longer
        has one), forget them."""
        cells = self.cells
        hooked = cells["hook_lo"].cell_contents != cells["hook_hi"].cell_contents
        if hooked != self.read_hooks:
            if self.live:
                self.flush()
            self.read_hooks = hooked

    def sync(self, memory) -> None:
        """Find code bytes changed around the CPU since they were compiled."""
        if memory is not self.memory:
            if self.memory is not None:
                self.flush()
            self.memory = memory
            return
        if not self.live:
            return
        changed = numpy.flatnonzero(
            (numpy.frombuffer(memory, numpy.uint8) != numpy.frombuffer(self.shadow, numpy.uint8))
            & (numpy.frombuffer(self.code_map, numpy.uint8) != 0))
        for addr in changed.tolist():
            if self.code_map[addr]:
                self.invalidate(addr)

    def fresh_single(self, memory, pc: int) -> None:
        """Before one step: the single at pc still matches memory."""
        span = self.live.get((1, pc))
        if span is None:
            return
        shadow = self.shadow
        for x in span:
            if memory[x] != shadow[x] and self.code_map[x]:
                self.invalidate(x)

    def release(self) -> None:
        """Break the reference cycles through the cache (the CPU is going
        away), so the CPU is freed without waiting for the cyclic collector."""
        self._holder, self._cells = None, {}
        self.interp_one = self.cold = None
        self.blocks.clear()
        self.singles.clear()

    def stats(self) -> dict:
        return {"live_blocks": len(self.live), "compiled": self.compiled,
                "compile_seconds": self.compile_seconds, "invalidations": self.invalidations,
                "flushes": self.flushes, "code_objects": len(_code_objects),
                "volatile_bytes": 0 if self.smc_hits is None
                else sum(1 for h in self.smc_hits if h >= VOLATILE_AFTER)}


# The cold loop's entry count, inside each unprefixed handler that may move
# control (COUNTING_OPCODES): cold_XX is base_XX with PC kept at its top and
# this before each of its returns.  Where control moved (PC not 1-4 bytes
# on from the instruction's), the new PC is a block start and this is an
# entry of it; if it is due (compiled then: due()) or not cold (HOT), stop
# = -1 ends the loop at this boundary, as a HALT does.  The prefixes (DD,
# ED, FD) dispatch to a page and run behind ``counted``, a wrapper with
# this same count in it (_BLOCK_CORE's "#@ entry count").  Written into the
# handler, a jump costs no call: ZEXDOC's first 2 M T (nothing compiled)
# 57.3 ms against 61.3 ms with every opcode wrapped (docs/z80-core.md,
# "Tiered execution").
_ENTRY_COUNT = """\
to_pc = pc
if not 0 < to_pc - from_pc < 5:
    entries = heat[to_pc] + 1
    if entries < hot_after:
        heat[to_pc] = entries
    elif due(to_pc, entries):
        stop = -1"""
_RETURN_LINE = re.compile(r"( *)return (\w+)")


# ---------------------------------------------------------------------------
# The block engine's core: the closure core with checked writes, in the
# core's frame (emu/z80/core.py: run() and step(), one instruction-boundary
# logic for both engines), whose slots _TAIL_SLOTS fills: _BLOCK_CORE (the
# cache and its helpers) before run(), block dispatch inside run and step.
# ---------------------------------------------------------------------------

_BLOCK_CORE = '''
    # BlockCache keeps these three (shared until its first compile): code
    # bytes, the window less code bytes, direct[x] and direct[x + 1]
    code_map = NO_CODE
    direct, direct2 = window_arrays(write_floor, write_ceiling)

    def write_slow(addr, value):
        """A write not stored directly: outside the bus's window, or into code."""
        if write_floor <= addr < write_ceiling:
            memory[addr] = value
        else:
            bus_write(addr, value)
        if code_map[addr]:
            invalidate(addr)

    def invalidate(addr):
        """A write hit compiled code: forget those blocks, end the running one."""
        nonlocal stop
        stop = -1
        cache.invalidate(addr)

    def run_singles():
        """Near the stop T-state: one instruction at a time (closure boundaries)."""
        while t < stop:
            single(pc, single_cold)()

    def interp_one():
        """A volatile instruction: the per-instruction handler, bytes read live."""
        nonlocal r, t
        r += 1
        t += base_ops[memory[pc]]()

    # ---- tiering (BlockOptions.hot_after): cold code on the handlers
    heat = []                              # entries of each block start not compiled yet
                                           # (its 64K counters made at the first run())
    single_heat = {}                       # the same, single-instruction blocks (step())
    cold_ops = []                          # base_ops, counting entries (cold; the first run() makes it)
    hot_after = 1                          # compiled on this entry (configure() sets it)
    tstates_per_entry = 1                  # a cold stretch's T-states per entry it counts as (configure())
    weigh_after = 0                        # from this T-state of the CPU's on (configure())

    def cold():
        """blocks[pc] of a start not compiled yet.  Count the entry; on the
        hot_after-th compile the block and run it.  Else run the handlers
        one instruction at a time (the closure engine's loop, over cold_ops)
        until stop: the starts control moves to on the way are counted by
        the wrapped handlers (counted), which end the loop at one that is
        due or compiled.  Past weigh_after, the stretch's T-states count
        as entries of p too (BlockOptions.hot_tstates), short of compiling."""
        nonlocal r, t
        p = pc
        n = heat[p] + 1
        if n < hot_after:
            heat[p] = n
        else:                               # (compiling leaves heat[p] HOT)
            block = cache.compile_block(p)
            if block is not None:           # (None: tried early and not held: cold on)
                block()
                return
        ops, mem = cold_ops, memory         # (locals: the loop is the closure engine's)
        began = t
        for r in count(r + 1):              # R as the closure engine's run() counts it
            t += ops[mem[pc]]()
            if t >= stop:
                # the stretch run from p counts too: an entry per
                # tstates_per_entry T-states it took (BlockOptions.hot_tstates)
                n = heat[p]
                if n != HOT and t_base + t > weigh_after:
                    n += (t - began) // tstates_per_entry
                    heat[p] = n if n < hot_after else hot_after - 1
                return

    def counted(handler):
        """cold_ops[op] of a prefix that may move control (MOVES_CONTROL
        less COUNTING_OPCODES, whose cold_XX count inline): run the
        handler; if control moved (PC not 1-4 bytes on), the new PC
        is a block start: count its entry.  If it is due (its hot_after-th
        entry: compile it) or not cold (HOT), end the loop at this boundary
        (stop = -1, as a HALT does): run() calls blocks[PC]."""
        def run_counted():
            nonlocal stop
            from_pc = pc
            n = handler()
            #@ entry count
            return n
        return run_counted

    def due(q, k):
        """The cold loop reached start q on its k-th entry (k >= hot_after):
        compile it if it is due (not HOT); whether the loop ends there."""
        if k <= MAX_HOT_AFTER and cache.compile_block(q) is None:
            return False                    # tried early and not held: cold on
        return True

    def single_cold():
        """singles[pc] of an instruction not compiled yet: counted as cold() counts."""
        p = pc
        n = single_heat.get(p, 0) + 1
        if n >= hot_after:
            single_heat[p] = 0
            cache.compile_single(p)()
            return
        single_heat[p] = n
        interp_one()

    def configure(options):
        nonlocal hot_after, tstates_per_entry, weigh_after
        cache.options = options
        hot_after = options.hot_after
        tstates_per_entry = options.tstates_per_entry
        weigh_after = options.weigh_after

    blocks = []                            # start address -> block (run() fills it with cold)
    singles = {}                           # start address -> single-instruction block
    single = singles.get
    cache = BlockCache(code_map, blocks, singles, direct, direct2, heat, single_heat,
                       (write_floor, write_ceiling), hook_lo != hook_hi)

'''

# Where the cells of the core a block may use are bound to the cache.
_CELL_HOLDER = "def cell_holder():\n    nonlocal {names}\n\n" \
    "cache.bind(cell_holder, interp_one, cold)\n"

# The block engine's slots of the core's frame (emu/z80/core.py: run() and
# step(), the instruction-boundary logic, are written once there; the
# closure engine's slots are handlers._TAIL_SLOTS).
_TAIL_SLOTS = {
    "engine parts": textwrap.dedent(_BLOCK_CORE).strip("\n").replace(
        "        #@ entry count", textwrap.indent(_ENTRY_COUNT, " " * 8)) + "\n\n"
                    + _CELL_HOLDER.format(names=", ".join(sorted(_BLOCK_CELLS))),
    "bus refreshed": "if (write_floor, write_ceiling) != cache.window:\n"
                     "    cache.set_window(write_floor, write_ceiling)",
    "results": '"block_stats": cache.stats, "release": cache.release, "block_cache": cache, "configure": configure,',
    "run entry": ("cache.check_bus()\ncache.sync(memory)\n"
                  "if not blocks:\n    blocks[:] = [cold] * 0x10000\n    heat[:] = no_heat()\n    cache.warm()\n"
                  "    counting_ops = make_counting_ops()\n"
                  "    cold_ops[:] = [counting_ops.get(i) or (counted(op) if moves else op)\n"
                  "                   for i, (op, moves) in enumerate(zip(base_ops, MOVES_CONTROL))]"),
    # a block runs only if it fits before stop (else run_singles): see BlockCache
    "run to stop": "while t < stop:\n    blocks[pc]()",
    "step entry": ("if (hook_lo != hook_hi) is not cache.read_hooks:\n    cache.check_bus()\n"
                   "if cache.memory is not memory:\n    cache.sync(memory)"),
    # a compiled single is checked against memory first (bytes changed between steps)
    "step one instruction": ("if pc in singles:\n    cache.fresh_single(memory, pc)\n"
                             "single(pc, single_cold)()"),
}


def _counting(code: str) -> str:
    """A control-moving handler's code (expanded) as its cold variant: PC
    kept at its top, _ENTRY_COUNT before each ``return``."""
    out = ["from_pc = pc"]
    for line in code.split("\n"):
        m = _RETURN_LINE.fullmatch(line)
        if m is not None:
            out += [m[1] + count for count in _ENTRY_COUNT.split("\n")]
        elif line.lstrip().startswith("return"):
            raise AssertionError(f"a return the cold variant cannot count before: {line!r}")
        out.append(line)
    return "\n".join(out)


#: The unprefixed opcodes whose cold handler counts entries itself
#: (_counting); the prefixes among MOVES_CONTROL run behind ``counted``.
COUNTING_OPCODES = tuple(op for op in range(256) if MOVES_CONTROL[op]
                         and op not in (isa.PREFIX_CB, isa.PREFIX_IX, isa.PREFIX_ED, isa.PREFIX_IY))


def _generate() -> str:
    defs = []
    for (table, opcode), (mnemonic, body, params) in _TEMPLATES.items():
        defs.append(_handlers.handler_def(f"{table}_{opcode:02X}", mnemonic, params, expand_checked(body)))
    # the cold handlers are made by the first run() (make_counting_ops): a
    # CPU that only steps (SingleStepTests: a CPU per instruction) makes none
    counting = ["    def make_counting_ops():"]
    for opcode in COUNTING_OPCODES:
        mnemonic, body, params = _TEMPLATES[("base", opcode)]
        counting.append(textwrap.indent(_handlers.handler_def(f"cold_{opcode:02X}", mnemonic + " (cold: counting entries)",
                                                     params, _counting(expand_checked(body))), "    "))
    counting.append("        return {\n" + "".join(
        f"            0x{op:02X}: cold_{op:02X},  # {_TEMPLATES[('base', op)][0]}\n" for op in COUNTING_OPCODES)
        + "        }")
    defs.append("\n".join(counting))
    tables = []
    for table in _handlers._TABLES:
        lines = [f"    {table}_ops = ["]
        for opcode in range(256):
            lines.append(f"        {table}_{opcode:02X},  # {opcode:02X} {_TEMPLATES[(table, opcode)][0]}")
        lines.append("    ]")
        tables.append("\n".join(lines))
    tail = _handlers.fill_tail(_handlers._CORE_TAIL, _TAIL_SLOTS)
    tail = _tail_timing(expand_checked(tail))
    return "\n".join([_handlers._CORE_HEAD, *defs, *tables, tail]) + "\n"


def _product() -> dict:
    """The block engine's core: its source and compiled code (marshal data,
    kept in the disk cache like the closure core's: emu/common/cache.py)."""
    source = _generate()
    return {"source": source, "code": compile(source, "<emu.z80.blocks generated core>", "exec")}


_PRODUCT = sources.cached("z80-block-core", _product)
GENERATED_SOURCE: str = _PRODUCT["source"]
_block_globals = dict(_handlers._namespace)
_block_globals.pop("build", None)
_block_globals["BlockCache"] = BlockCache
_block_globals["no_heat"] = _no_heat
_block_globals["NO_CODE"] = NO_CODE
_block_globals["window_arrays"] = _window_arrays
_block_globals["MAX_HOT_AFTER"] = MAX_HOT_AFTER
_block_globals["HOT"] = HOT
_block_globals["MOVES_CONTROL"] = MOVES_CONTROL
exec(_PRODUCT["code"], _block_globals)
_build_core = _block_globals["build"]


def build(bus, options: BlockOptions | None = None) -> dict:
    """The block engine's core for ``bus`` (the closure core's dict, plus
    ``block_stats``, ``release`` and ``block_cache``), building its blocks
    with ``options`` (DEFAULT_OPTIONS when None)."""
    if options is not None and not isinstance(options, BlockOptions):
        raise TypeError(f"block options must be a BlockOptions, not {type(options).__name__}")
    core = _build_core(bus)
    core["configure"](DEFAULT_OPTIONS if options is None else options)
    return core


if __name__ == "__main__":
    # The block engine's core (checked handlers, block dispatch), then the
    # source of the blocks of a sample delay loop: python -m emu.z80.blocks
    print(GENERATED_SOURCE)
