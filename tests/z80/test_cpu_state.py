"""State in and out, R counting, run(until) stopping and port timing of the Z-80 core.

Expected T-states and port-access offsets come from the SingleStepTests data
(../shared/conformance/singlestep: len(cycles), and the index of the cycle
whose pins contain 'i') and the Zilog Z80 CPU User Manual; expected R counts
from the manual's rule that R counts M1 cycles (one per opcode byte fetched
as an opcode, so a DD CB d op instruction counts two).
"""

from __future__ import annotations

import gzip
import json

import pytest

from emu.z80.bus import Bus, FlatBus
from emu.z80.cpu import Z80

ORG = 0x0100
STACK = 0xF000
FIELDS = "pc sp a b c d e f h l i r ei wz ix iy af_ bc_ de_ hl_ im p q iff1 iff2".split()


def make_cpu(code: bytes, bus: Bus | None = None, **state) -> tuple[Z80, Bus]:
    bus = bus or FlatBus()
    bus.memory[ORG:ORG + len(code)] = code
    cpu = Z80(bus)
    cpu.set_state({"pc": ORG, "sp": STACK, "tstates": 0, **state})
    return cpu, bus


# ---------------------------------------------------------------- R register

@pytest.mark.parametrize("code, m1_cycles", [
    (bytes([0x00]), 1),                          # NOP
    (bytes([0xCB, 0x00]), 2),                    # RLC B
    (bytes([0xED, 0x44]), 2),                    # NEG
    (bytes([0xDD, 0x21, 0x34, 0x12]), 2),        # LD IX,1234H
    (bytes([0xFD, 0xCB, 0x05, 0x06]), 2),        # RLC (IY+5): d and op are not M1 fetches
    (bytes([0xDD, 0x00]), 2),                    # DD prefix before NOP
    (bytes([0xDD, 0xED, 0x44]), 3),              # DD ignored before ED NEG
])
def test_r_counts_m1_cycles_including_prefixes(code, m1_cycles):
    cpu, _bus = make_cpu(code, r=0x10)
    cpu.step()
    assert cpu.get_state()["r"] == 0x10 + m1_cycles


def test_r_wraps_in_seven_bits_and_keeps_bit_7():
    cpu, _bus = make_cpu(bytes([0x00, 0x00]), r=0xFF)
    cpu.step()
    assert cpu.get_state()["r"] == 0x80
    cpu.set_state({"r": 0x7F})
    cpu.step()
    assert cpu.get_state()["r"] == 0x00


def test_ld_r_a_then_ld_a_r():
    # LD R,A sets all 8 bits; LD A,R two instructions later sees R advanced by
    # the M1 cycles in between (LD A,R's own two fetches count before it reads).
    code = bytes([0xED, 0x4F, 0x00, 0xED, 0x5F])   # LD R,A / NOP / LD A,R
    cpu, _bus = make_cpu(code, a=0xFE)
    cpu.step()
    assert cpu.get_state()["r"] == 0xFE
    cpu.step()
    cpu.step()
    assert cpu.get_state()["a"] == 0x80 | ((0xFE + 3) & 0x7F)


def test_ldir_counts_two_m1_per_iteration():
    code = bytes([0xED, 0xB0])                     # LDIR
    cpu, _bus = make_cpu(code, r=0, b=0, c=3, h=0x20, l=0, d=0x30, e=0)
    taken = [cpu.step() for _ in range(3)]
    assert taken == [21, 21, 16]                   # SingleStepTests ed_b0: 21 repeating, 16 last
    assert cpu.get_state()["r"] == 6


def test_long_chain_of_dd_prefixes_never_recurses_or_hangs():
    bus = FlatBus()
    bus.memory[:] = bytes([0xDD]) * 0x10000
    cpu = Z80(bus)
    assert cpu.run(40_000) == "until"
    assert cpu.tstates == 40_000, "each ignored DD prefix is a 4 T M1 cycle"
    assert cpu.get_state()["pc"] == 10_000


# ---------------------------------------------------------------- run(until)

def test_run_stops_at_the_first_boundary_at_or_after_until():
    # JP 0100H (10 T) forever: boundaries at multiples of 10.
    cpu, _bus = make_cpu(bytes([0xC3, 0x00, 0x01]))
    assert cpu.run(95) == "until"
    assert cpu.tstates == 100
    assert cpu.run(100) == "until" and cpu.tstates == 100, "nothing to do when already there"
    assert cpu.run(101) == "until" and cpu.tstates == 110


def test_run_stops_on_halt_with_pc_after_it():
    cpu, _bus = make_cpu(bytes([0x3E, 0x07, 0x76, 0x00]))   # LD A,7 / HALT
    assert cpu.run(1_000_000) == "halt"
    assert cpu.tstates == 7 + 4
    state = cpu.get_state()
    assert state["a"] == 7 and state["pc"] == ORG + 3 and state["halted"]


def test_delay_loop_t_states_match_the_manual():
    # LD BC,3 / loop: DEC BC / LD A,B / OR C / JR NZ,loop / HALT
    code = bytes([0x01, 0x03, 0x00, 0x0B, 0x78, 0xB1, 0x20, 0xFB, 0x76])
    cpu, _bus = make_cpu(code)
    assert cpu.run(10_000) == "halt"
    assert cpu.tstates == 10 + 3 * (6 + 4 + 4) + 2 * 12 + 7 + 4


# ---------------------------------------------------------------- ports

def test_out_n_a_passes_port_a_n_and_absolute_tstate():
    code = bytes([0x3E, 0x12, 0xD3, 0x34])           # LD A,12H / OUT (34H),A
    cpu, bus = make_cpu(code, tstates=1000)
    cpu.step()
    cpu.step()
    # SingleStepTests d3: the 'i' cycle is index 9 of the instruction
    assert bus.io_writes == [(0x1234, 0x12, 1000 + 7 + 9)]


def test_out_c_r_and_in_r_c_offsets():
    code = bytes([0xED, 0x79, 0xED, 0x50])           # OUT (C),A / IN D,(C)
    bus = FlatBus(io_read=lambda port, tstate: 0x5A)
    cpu, bus = make_cpu(code, bus=bus, a=0x99, b=0xAB, c=0xCD)
    cpu.step()
    cpu.step()
    assert bus.io_writes == [(0xABCD, 0x99, 10)]     # ed_79: 'i' at 10
    assert bus.io_reads == [(0xABCD, 0x5A, 12 + 10)]
    assert cpu.get_state()["d"] == 0x5A


def test_otir_each_write_has_its_own_tstate():
    code = bytes([0xED, 0xB3])                       # OTIR
    cpu, bus = make_cpu(code, b=3, c=0x10, h=0x20, l=0x00)
    bus.memory[0x2000:0x2003] = bytes([1, 2, 3])
    for _ in range(3):
        cpu.step()
    # ed_b3: the write is at offset 14; repeats take 21 T, the last 16 T.
    # B is decremented before the write, so A8-A15 carry the new B.
    assert bus.io_writes == [(0x0210, 1, 14), (0x0110, 2, 21 + 14), (0x0010, 3, 42 + 14)]
    assert cpu.tstates == 21 + 21 + 16


def test_prefixed_port_access_counts_the_ignored_prefix():
    code = bytes([0xDD, 0xD3, 0x01])                 # DD ignored, OUT (01H),A
    cpu, bus = make_cpu(code, a=0x80)
    assert cpu.step() == 4 + 11
    assert bus.io_writes == [(0x8001, 0x80, 4 + 9)]


def test_bus_write_floor_and_read_hooks():
    class RomBus(Bus):
        def __init__(self):
            super().__init__()
            self.write_floor = 0x4000
            self.read_hook_lo, self.read_hook_hi = 0x3800, 0x3C00
            self.writes, self.reads = [], []

        def write(self, addr, value):
            self.writes.append((addr, value))       # ROM: ignored

        def read(self, addr):
            self.reads.append(addr)
            return 0x42

    # LD (1000H),A / LD A,(3801H) / LD (5000H),A / LD B,(HL)=(0100H)
    code = bytes([0x32, 0x00, 0x10, 0x3A, 0x01, 0x38, 0x32, 0x00, 0x50, 0x46])
    cpu, bus = make_cpu(code, bus=RomBus(), a=0x11, h=0x01, l=0x00)
    for _ in range(4):
        cpu.step()
    assert bus.writes == [(0x1000, 0x11)] and bus.memory[0x1000] == 0
    assert bus.reads == [0x3801], "opcode fetches never go through read()"
    assert bus.memory[0x5000] == 0x42
    assert cpu.get_state()["b"] == 0x32


# ---------------------------------------------------------------- state

def test_set_state_keeps_missing_fields():
    cpu, _bus = make_cpu(b"", a=0x12, b=0x34)
    cpu.set_state({"a": 0x56})
    state = cpu.get_state()
    assert (state["a"], state["b"], state["pc"], state["sp"]) == (0x56, 0x34, ORG, STACK)


@pytest.mark.parametrize("field, value", [
    ("a", 256), ("f", -1), ("pc", 0x10000), ("sp", -1), ("wz", 70000), ("im", 3),
    ("iff1", 2), ("ei", 5), ("q", 300), ("r", 0x100), ("tstates", -5), ("a", "12"),
    ("halted", 2),
])
def test_set_state_rejects_out_of_range_values_naming_the_field(field, value):
    cpu, _bus = make_cpu(b"")
    before = cpu.get_state()
    with pytest.raises(ValueError, match=repr(field)):
        cpu.set_state({field: value})
    assert cpu.get_state() == before, "a rejected state must not be half applied"


def test_set_state_rejects_unknown_fields():
    cpu, _bus = make_cpu(b"")
    with pytest.raises(ValueError, match="'hl'"):
        cpu.set_state({"hl": 0x1234})


def test_get_state_round_trips_every_field():
    cpu, _bus = make_cpu(b"")
    wanted = {name: (index * 37 + 5) & 0xFF for index, name in enumerate(FIELDS)}
    wanted.update(pc=0x1234, sp=0x8765, wz=0xBEEF, ix=0x1111, iy=0x2222, af_=0x3333,
                  bc_=0x4444, de_=0x5555, hl_=0x6666, im=2, p=1, ei=1, iff1=1, iff2=0,
                  halted=True, tstates=123_456_789)
    wanted["q"] = wanted["f"]        # Q is F after a flag write, else 0
    cpu.set_state(wanted)
    assert cpu.get_state() == wanted


def test_q_latch_drives_scf_bits_5_and_3():
    # "The Undocumented Z80 Documented": after an instruction that wrote the
    # flags SCF takes 5/3 from A; otherwise from A | F.
    code = bytes([0x37])
    cpu, _bus = make_cpu(code, a=0x00, f=0x28, q=0x28)
    cpu.step()
    assert cpu.get_state()["f"] & 0x28 == 0x00
    cpu, _bus = make_cpu(code, a=0x00, f=0x28, q=0)
    cpu.step()
    assert cpu.get_state()["f"] & 0x28 == 0x28


def _rich_program() -> bytes:
    # A loop mixing flag-writing and non-writing instructions, SCF/CCF (read
    # Q), LD A,R (R and P), EX AF,AF', EXX, block moves and stack traffic.
    return bytes([
        0x31, 0x00, 0xF0,        # 0100 LD SP,F000H
        0x21, 0x00, 0x02,        # 0103 LD HL,0200H
        0x11, 0x00, 0x03,        # 0106 LD DE,0300H
        0x01, 0x10, 0x00,        # 0109 LD BC,0010H
        0xED, 0xB0,              # 010C LDIR
        0xED, 0x5F,              # 010E LD A,R
        0x37,                    # 0110 SCF
        0x8F,                    # 0111 ADC A,A
        0x3F,                    # 0112 CCF
        0x08,                    # 0113 EX AF,AF'
        0xD9,                    # 0114 EXX
        0xF5,                    # 0115 PUSH AF
        0xE1,                    # 0116 POP HL
        0xDD, 0x23,              # 0117 INC IX
        0xDD, 0x86, 0x05,        # 0119 ADD A,(IX+5)
        0xC3, 0x03, 0x01,        # 011C JP 0103H
    ])


def test_snapshot_restored_runs_identically():
    cpu, bus = make_cpu(_rich_program())
    bus.memory[0x0200:0x0210] = bytes(range(0x30, 0x40))
    cpu.run(5_003)
    snapshot = cpu.get_state()
    memory = bytes(bus.memory)
    cpu.run(60_000)
    expected_state, expected_memory = cpu.get_state(), bytes(bus.memory)

    bus2 = FlatBus()
    bus2.memory[:] = memory
    cpu2 = Z80(bus2)
    cpu2.set_state(snapshot)
    cpu2.run(60_000)
    assert cpu2.get_state() == expected_state
    assert bytes(bus2.memory) == expected_memory


def test_snapshot_after_every_instruction_matches():
    # Restore at each boundary and step once: every hidden bit (Q, P, EI, WZ)
    # must be captured by get_state for the next instruction to agree.
    cpu, bus = make_cpu(_rich_program())
    bus.memory[0x0200:0x0210] = bytes(range(0x30, 0x40))
    shadow_bus = FlatBus()
    shadow = Z80(shadow_bus)
    for _ in range(300):
        shadow_bus.memory[:] = bus.memory
        shadow.set_state(cpu.get_state())
        cpu.step()
        shadow.step()
        assert shadow.get_state() == cpu.get_state()


def test_singlestep_sample_from_conformance(conformance):
    # One file end to end through the public API, as a smoke test of the
    # contract (the full suite is tests/z80/test_singlestep.py).
    tests = json.load(gzip.open(conformance / "singlestep" / "ed_b1.json.gz"))   # CPIR
    for case in tests[:20]:
        bus = FlatBus()
        for addr, value in case["initial"]["ram"]:
            bus.memory[addr] = value
        cpu = Z80(bus)
        cpu.set_state({name: case["initial"][name] for name in FIELDS})
        taken = cpu.step()
        got = cpu.get_state()
        for name in FIELDS:
            assert got[name] == case["final"][name], f"{case['name']}: {name}"
        assert taken == len(case["cycles"]), case["name"]


def test_register_views_are_read_only():
    cpu, _bus = make_cpu(b"", a=0x12)
    assert cpu.a == 0x12 and cpu.pc == ORG
    with pytest.raises(AttributeError, match="set_state"):
        cpu.pc = 0x2000
    assert cpu.pc == ORG
    cpu.tstates = 500                   # tstates and halted are settable
    cpu.halted = True
    assert cpu.get_state()["tstates"] == 500 and cpu.halted


def test_ignored_prefixes_leave_the_q_latch_alone():
    # SingleStepTests dd_37: SCF after a DD prefix sees the Q of the
    # instruction before the prefix; a chain of prefixes behaves the same.
    # CP 28H with A = 0 writes F with 5/3 set (from the operand); SCF then
    # takes 5/3 from (Q ^ F) | A = 0.  Had a prefix cleared Q: F | A = 28H.
    for prefixes in (b"", b"\xDD", b"\xDD\xFD", b"\xFD\xFD\xDD"):
        code = bytes([0xFE, 0x28]) + prefixes + bytes([0x37])
        cpu, _bus = make_cpu(code, a=0x00)
        while cpu.get_state()["pc"] < ORG + len(code):
            cpu.step()
        assert cpu.get_state()["f"] & 0x28 == 0, code.hex()
