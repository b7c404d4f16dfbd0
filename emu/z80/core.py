"""The CPU core's frame as real Python: ``build(bus)``'s cells, run loop,
step, interrupts and state functions, one copy for both engines.

Nothing calls this ``build``: the generator (emu/z80/handlers.py) takes its
source with ``inspect.getsource``, puts the generated handlers and dispatch
tables where the ``#@ handlers`` line is, fills every other ``#@ name`` line
with the engine's code (``handlers._TAIL_SLOTS`` for the closure engine,
``blocks._TAIL_SLOTS`` for the block engine: each slot's code indented as
its line) and compiles the result.  Inside it, names the generator supplies
stand as they will run: the handler tables (``base_ops`` ...), the
templates' macros (``WRITE``, ``PUSH``: expanded by the generator) and the
spec's timing names (``NMI_TSTATES`` ...: filled in from emu/z80/isa.py).
"""

# ruff: noqa: F821  (the tables, macros and timing names the generator supplies)
# flake8: noqa

def build(bus):
    count = itertools.count
    memory = bus.memory
    bus_read, bus_write = bus.read, bus.write
    io_read, io_write = bus.io_read, bus.io_write
    write_floor, hook_lo, hook_hi = bus.write_floor, bus.read_hook_lo, bus.read_hook_hi
    write_ceiling = getattr(bus, "write_ceiling", 0x10000)
    # Registers after /RESET (Zilog manual: PC, I, R, IFF1/2, IM cleared;
    # AF and SP read as FFFF on real chips)
    a = f = 0xFF
    b = c = d = e = h = l = 0
    af_ = bc_ = de_ = hl_ = 0
    ix = iy = 0
    sp = 0xFFFF
    pc = wz = ireg = 0
    r = 0x100          # instruction counter (one M1 each)
    r_extra = -0x100   # further M1s of prefixed instructions; R = r7 | ((r + r_extra) & 0x7F)
    r7 = 0
    im = iff1 = iff2 = 0
    q_at = p_at = ei_at = -1   # r at the last flag write / LD A,I|R / EI
    prefix_at = -1             # r at the last ignored DD/FD prefix (no interrupt after it)
    halted = False
    halt_count = 0
    t = 0              # T-states since t_base (kept small: run() rebases it)
    t_base = 0
    stop = 0
    int_line = False
    int_data = 0xFF
    nmi_pending = False
    #@ handlers

    def refresh_bus():
        """Pick up the bus's attributes and methods (they may change between runs)."""
        nonlocal memory, bus_read, bus_write, io_read, io_write, write_floor, write_ceiling, hook_lo, hook_hi
        memory = bus.memory
        bus_read, bus_write = bus.read, bus.write
        io_read, io_write = bus.io_read, bus.io_write
        write_floor, hook_lo, hook_hi = bus.write_floor, bus.read_hook_lo, bus.read_hook_hi
        write_ceiling = getattr(bus, "write_ceiling", 0x10000)
        #@ bus refreshed

    def renormalise_r():
        """Keep the counters small ints; the markers move with r, and the
        shifts are multiples of 128 so R keeps its value."""
        nonlocal r, r_extra, q_at, p_at, ei_at, prefix_at
        r_extra = (r_extra & 0x7F) - 0x80
        if r > 0x10000000:
            delta = r - (0x1000 | (r & 0x7F))
            r -= delta
            q_at -= delta
            p_at -= delta
            ei_at -= delta
            prefix_at -= delta

    def accept_interrupt():
        """Interrupt response at an instruction boundary; returns its T-states.

        NMI: 11 T = 5,3,3, PC -> 0066H, IFF1 reset, IFF2 kept.
        INT: IFF1 = IFF2 = 0; IM 0 executes the byte on the data bus as an
        instruction, its M1 (the INTA cycle) lengthened by two wait states
        (RST p: 13 T = 6,3,3); IM 1: RST 38H, 13 T; IM 2: the vector at
        I:int_data, 19 T = 7,3,3,3,3 (Zilog manual, "Interrupt Response").
        If the interrupted instruction was LD A,I or LD A,R, its P/V flag
        reads 0 (NMOS erratum; Undocumented Z80 Documented, LD A,I).

        IM 0 runs the unprefixed handler for int_data with PC one below the
        interrupted address, so the handler's own PC step lands on it (an RST
        pushes the interrupted address).  The bus supplies one byte only:
        an instruction with operands would take them from memory at PC.
        """
        nonlocal pc, sp, wz, r, f, iff1, iff2, halted, nmi_pending, q_at
        if p_at == r:
            f &= 0xFB
        halted = False
        r += 1
        if nmi_pending:
            nmi_pending = False
            iff1 = 0
            PUSH(pc)
            pc = wz = 0x66
            return NMI_TSTATES
        iff1 = iff2 = 0
        if im == 0:
            pc = WRAP(pc - 1)
            return base_ops[int_data & 0xFF]() + IM0_EXTRA_TSTATES
        PUSH(pc)
        if im == 2:
            vector = ireg << 8 | (int_data & 0xFF)
            v2 = (vector + 1) & 0xFFFF
            pc = wz = READ(vector) | READ(v2) << 8
            return IM2_TSTATES
        pc = wz = 0x38                 # IM 1
        return IM1_TSTATES

    #@ engine parts
    def run(until):
        nonlocal t, t_base, r, stop, halted, host_stop
        refresh_bus()
        renormalise_r()
        #@ run entry
        # Count from 0 inside the run: small ints stay on CPython's fast path.
        t_base += t
        t = 0
        until -= t_base
        halts_at_entry = halt_count
        while True:
            # ---- instruction boundary
            if halted and halt_count != halts_at_entry:
                return "halt"
            if t >= until:
                return "until"
            if prefix_at != r and (nmi_pending or (int_line and iff1 and ei_at != r)):
                t += accept_interrupt()
                continue
            if halted:
                # HALT repeats NOP M1 cycles (4 T, R counts them) and nothing
                # can change until the caller raises a line.
                cycles = (until - t + HALT_M1_TSTATES - 1) // HALT_M1_TSTATES
                t += cycles * HALT_M1_TSTATES
                r += cycles
                return "until"
            # one instruction only while an interrupt waits (EI delay, prefix)
            stop = t + 1 if (nmi_pending or (int_line and iff1)) else until
            if host_stop:           # request_stop(): checked here, never per instruction
                host_stop = False
                return "stopped"
            #@ run to stop

    # ---- the checked run loop (the debugger's): the plain loop above stays check-free
    host_stop = False   # request_stop(): end the run at the next instruction boundary
    insn_pc = 0         # run_checked(): the address of the instruction being executed

    def get_insn_pc():
        return insn_pc

    def request_stop():
        """Ask run() / run_checked() to return 'stopped' at the next instruction
        boundary.  Safe from a signal handler or another thread: it only sets
        two cells, and the plain loop sees them through ``stop``."""
        nonlocal host_stop, stop
        host_stop = True
        stop = -1

    def take_stop():
        """True (once) when request_stop() is pending, which it then clears:
        how the cycle engine's own run loop (emu/z80/cycles.py) sees it."""
        nonlocal host_stop
        if host_stop:
            host_stop = False
            return True
        return False

    def run_checked(until, breaks, limit, hits, sp_above, check_first):
        """run() with a check at every instruction boundary.

        Returns (reason, instructions executed).  Before each instruction
        (before the first one of this call only if ``check_first``: a run
        resumes from a breakpoint) it stops with 'break' when PC is in the set
        ``breaks``, 'watch' when the list ``hits`` is not empty (the
        debugger's bus hooks append to it during the instruction that made
        the access), 'sp' when SP > ``sp_above``; and like run(): 'halt'
        after a HALT executed in this call, 'stopped' after request_stop(),
        'until' at ``until``, 'count' after ``limit`` instructions.
        Interrupts are accepted at boundaries exactly as run() accepts them
        (a response, like a HALT NOP cycle, is not counted as an
        instruction).  ``insn_pc`` holds the address of the instruction being
        executed, for the bus hooks (Z80.instruction_pc).  The inner loop is
        run()'s with the checks added after each instruction.
        """
        nonlocal t, t_base, r, stop, halted, host_stop, insn_pc
        refresh_bus()
        renormalise_r()
        t_base += t
        t = 0
        until -= t_base
        ops = base_ops
        mem = memory
        halts_at_entry = halt_count
        r_start = r
        other = 0       # r counts that were not instructions (responses, HALT cycles)
        while True:
            # ---- instruction boundary
            if halted and halt_count != halts_at_entry:
                return "halt", r - r_start - other
            if t or check_first:
                if pc in breaks:
                    return "break", r - r_start - other
                if hits:
                    return "watch", r - r_start - other
                if sp > sp_above:
                    return "sp", r - r_start - other
            if t >= until:
                return "until", r - r_start - other
            if r - r_start - other >= limit:
                return "count", r - r_start - other
            if prefix_at != r and (nmi_pending or (int_line and iff1 and ei_at != r)):
                t += accept_interrupt()
                other += 1
                continue
            if halted:
                cycles = (until - t + HALT_M1_TSTATES - 1) // HALT_M1_TSTATES
                t += cycles * HALT_M1_TSTATES
                r += cycles
                other += cycles
                return "until", r - r_start - other
            stop = t + 1 if (nmi_pending or (int_line and iff1)) else until
            if host_stop:
                host_stop = False
                return "stopped", r - r_start - other
            last = r_start + other + limit      # r of the last instruction allowed
            for r in count(r + 1):
                insn_pc = pc
                t += ops[mem[pc]]()
                if t >= stop or r >= last or pc in breaks or hits or sp > sp_above:
                    break

    def step():
        nonlocal t, r, insn_pc
        refresh_bus()
        #@ step entry
        start = t
        if prefix_at != r and (nmi_pending or (int_line and iff1 and ei_at != r)):
            t += accept_interrupt()
        elif halted:
            t += HALT_M1_TSTATES
            r += 1
        else:
            insn_pc = pc
            #@ step one instruction
        return t - start

    def boundary():
        """What the next step() will do, and what the bus sees as it starts:
        (event, pc, ir, im, int_data, tstates); event is 'nmi', 'int' (an
        interrupt is accepted), 'halt' (a HALT NOP M1) or 'instr'; ir = I:R,
        the refresh address of the first M1 (emu/z80/cycles.py lays out the
        cycles)."""
        if prefix_at != r and (nmi_pending or (int_line and iff1 and ei_at != r)):
            event = "nmi" if nmi_pending else "int"
        elif halted:
            event = "halt"
        else:
            event = "instr"
        return event, pc, ireg << 8 | r7 | ((r + r_extra) & 0x7F), im, int_data, t_base + t

    def get_state():
        return {
            "pc": pc, "sp": sp, "a": a, "b": b, "c": c, "d": d, "e": e, "f": f, "h": h, "l": l,
            "i": ireg, "r": r7 | ((r + r_extra) & 0x7F), "ei": int(ei_at == r), "wz": wz, "ix": ix, "iy": iy,
            "af_": af_, "bc_": bc_, "de_": de_, "hl_": hl_, "im": im,
            "p": int(p_at == r), "q": f if q_at == r else 0, "iff1": iff1, "iff2": iff2,
            "halted": halted, "tstates": t_base + t,
        }

    def set_state(s):
        nonlocal pc, sp, a, b, c, d, e, f, h, l, ireg, r, r_extra, r7, ei_at, prefix_at, wz, ix, iy
        nonlocal af_, bc_, de_, hl_, im, p_at, q_at, iff1, iff2, halted, t, t_base
        pc, sp, a, b, c, d, e, f, h, l = s["pc"], s["sp"], s["a"], s["b"], s["c"], s["d"], s["e"], s["f"], s["h"], s["l"]
        ireg, wz, ix, iy = s["i"], s["wz"], s["ix"], s["iy"]
        af_, bc_, de_, hl_ = s["af_"], s["bc_"], s["de_"], s["hl_"]
        im, iff1, iff2, halted = s["im"], s["iff1"], s["iff2"], s["halted"]
        t_base, t = s["tstates"], 0
        r7 = s["r"] & 0x80
        r = 0x1000
        r_extra = s["r"] & 0x7F
        ei_at = r if s["ei"] else -1
        prefix_at = -1
        p_at = r if s["p"] else -1
        q_at = r if s["q"] else -1

    def set_tstates(value):
        nonlocal t, t_base
        t_base, t = value, 0

    def get_tstates():
        return t_base + t

    def set_int_line(level):
        nonlocal int_line, stop
        int_line = level
        if level:
            stop = -1

    def get_int_line():
        return int_line

    def set_int_data(value):
        nonlocal int_data
        int_data = value

    def get_int_data():
        return int_data

    def request_nmi():
        nonlocal nmi_pending, stop
        nmi_pending = True
        stop = -1

    def is_halted():
        return halted

    return {
        #@ results
        "run": run, "step": step, "get_state": get_state, "set_state": set_state,
        "set_tstates": set_tstates, "get_tstates": get_tstates,
        "set_int_line": set_int_line, "get_int_line": get_int_line,
        "set_int_data": set_int_data, "get_int_data": get_int_data,
        "request_nmi": request_nmi, "is_halted": is_halted, "boundary": boundary,
        "request_stop": request_stop, "run_checked": run_checked, "get_insn_pc": get_insn_pc,
        "take_stop": take_stop,
        "tables": {"base": base_ops, "cb": cb_ops, "ed": ed_ops, "ix": ix_ops, "iy": iy_ops,
                   "ixcb": ixcb_ops, "iycb": iycb_ops},
    }
