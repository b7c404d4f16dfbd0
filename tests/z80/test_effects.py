"""emu.z80.effects against the Zilog manual (UM0080), instruction by instruction.

Each expectation below is read off the manual's description of the
instruction ("The contents of register B are added to the Accumulator ...
the result is stored in the Accumulator"; the condition bits affected), not
off the templates: what it reads, what it writes, whether it touches memory
or a port.  Reads are the state's value from before the instruction; the
program counter is read and written by every instruction that falls through.
"""

from __future__ import annotations

import pytest

from emu.z80 import effects
from emu.z80.effects import EFFECTS

FLAGS = "F"


def _e(table: str, opcode: int) -> effects.Effects:
    return EFFECTS[(table, opcode)]


def test_add_a_b_reads_a_and_b_writes_a_and_the_flags():
    e = _e("base", 0x80)
    assert {"A", "B"} <= e.reads and FLAGS not in e.reads
    assert {"A", FLAGS, "Q"} <= e.writes and "B" not in e.writes
    assert not (e.memory_reads or e.memory_writes or e.port_reads or e.port_writes or e.calls_out)


def test_out_c_a_reads_b_c_and_a_and_writes_a_port():
    e = _e("ed", 0x79)
    assert {"A", "B", "C"} <= e.reads
    assert e.port_writes and not e.port_reads and not (e.memory_reads or e.memory_writes)
    assert e.calls_out
    assert not e.writes & {"A", "B", "C", FLAGS}       # OUT affects no flags


def test_ld_a_hl_reads_h_l_and_memory():
    e = _e("base", 0x7E)
    assert {"H", "L"} <= e.reads
    assert e.memory_reads and not e.memory_writes
    assert "A" in e.writes and FLAGS not in e.writes   # LD affects no flags


def test_ld_hl_n_writes_memory():
    e = _e("base", 0x36)
    assert {"H", "L"} <= e.reads and e.memory_writes and not e.memory_reads


def test_push_and_pop():
    push = _e("base", 0xC5)           # PUSH BC: (SP-1) <- B, (SP-2) <- C
    assert {"B", "C", "SP"} <= push.reads and "SP" in push.writes and push.memory_writes
    pop = _e("base", 0xE1)            # POP HL: L <- (SP), H <- (SP+1)
    assert {"H", "L", "SP"} <= pop.writes and pop.memory_reads and not {"H", "L"} & pop.reads


def test_in_a_n_reads_a_port_with_a_on_the_high_address_lines():
    e = _e("base", 0xDB)
    assert "A" in e.reads and "A" in e.writes and e.port_reads and FLAGS not in e.writes


def test_ldir_moves_memory_and_counts_bc():
    e = _e("ed", 0xB0)
    assert {"B", "C", "D", "E", "H", "L"} <= e.reads & e.writes
    assert e.memory_reads and e.memory_writes


def test_the_flag_readers():
    assert FLAGS in _e("base", 0x3F).reads             # CCF: the carry complemented
    assert {"Q", FLAGS, "A"} <= _e("base", 0x37).reads  # SCF: bits 3, 5 from Q, F and A (undocumented)
    assert FLAGS in _e("base", 0x20).reads             # JR NZ,e tests Z
    assert FLAGS not in _e("base", 0x18).reads         # JR e tests nothing


def test_djnz_counts_b():
    e = _e("base", 0x10)
    assert "B" in e.reads and "B" in e.writes and FLAGS not in e.writes


def test_exchanges():
    e = _e("base", 0x08)              # EX AF,AF'
    assert {"A", "F", "AF'"} <= e.reads and {"A", "F", "AF'"} <= e.writes
    e = _e("base", 0xD9)              # EXX
    assert {"BC'", "DE'", "HL'", "B", "C", "D", "E", "H", "L"} <= e.writes


def test_ld_a_r_and_ld_a_i():
    assert "R" in _e("ed", 0x5F).reads and "A" in _e("ed", 0x5F).writes
    assert {"I", "IFF"} <= _e("ed", 0x57).reads       # P/V <- IFF2


def test_what_may_end_a_run():
    stops = {key for key, e in EFFECTS.items() if e.stops}
    assert ("base", 0xFB) in stops and ("base", 0x76) in stops          # EI, HALT
    assert ("ed", 0x45) in stops and ("ed", 0x4D) in stops              # RETN, RETI
    assert ("base", 0xF3) not in stops and ("base", 0xC9) not in stops  # DI, RET


def test_call_and_ret():
    call = _e("base", 0xCD)           # CALL nn: (SP-1), (SP-2) <- PC; PC <- nn
    assert {"PC", "SP"} <= call.writes and call.memory_writes and "WZ" not in call.reads
    ret = _e("base", 0xC9)
    assert {"PC", "SP"} <= ret.writes and ret.memory_reads


def test_indexed_forms_read_the_index_register():
    assert {"IX"} <= _e("ix", 0x7E).reads and _e("ix", 0x7E).memory_reads    # LD A,(IX+d)
    assert "IX" in _e("ix", 0xCB).reads                # DD CB: the prefix works out IX+d
    assert {"IX"} <= _e("ix", 0xE9).reads and "PC" in _e("ix", 0xE9).writes  # JP (IX)


def test_an_ignored_prefix_has_the_effects_of_what_it_runs():
    assert _e("ix", 0x80).reads >= {"A", "B"} and "A" in _e("ix", 0x80).writes  # DD 80: ADD A,B


@pytest.mark.parametrize("table", ["base", "cb", "ed", "ix", "iy", "ixcb", "iycb"])
def test_every_slot_has_effects_in_the_known_names(table):
    names = set(effects.CELL_NAMES.values())
    for opcode in range(256):
        e = EFFECTS[(table, opcode)]
        assert e.reads <= names and e.writes <= names
        if e.calls_out:
            assert e.memory_reads or e.memory_writes or e.port_reads or e.port_writes


def test_of_template_is_order_sensitive():
    e = effects.of_template("wz = ARG16(1)\npc = wz\nreturn TSTATES")
    assert "WZ" not in e.reads and {"WZ", "PC"} <= e.writes
    e = effects.of_template("if f & 0x40:\n    wz = 1\nv = wz\nreturn TSTATES")
    assert "WZ" in e.reads           # set on one way only: the old value may be read
