"""Speed of the composed Model I with the MiniMover-5 card (T-states per wall second).

A loop that steps the base motor through Table 16 (one OUT to the card and one
RAM write per pattern), on a 16K machine (every write goes through the memory
map's write(), so the bytes above 7FFFH stay FFH) and on a 48K EI machine
(RAM writes stored directly by the CPU; the 40 Hz heartbeat's scheduler is
running but the program keeps interrupts off).
"""

import pytest

from emu.trs80.model1 import Model1
from peripherals.minimover_card import MiniMoverCard

TSTATES_PER_ROUND = 5_000_000
LOOP = bytes([
    0x21, 0x40, 0x42,           # 4200 LD HL,4240H
    0x06, 0x08,                 # 4203 LD B,8
    0x7E,                       # 4205 LD A,(HL)
    0xD3, 0x98,                 # 4206 OUT (98H),A
    0x32, 0x00, 0x43,           # 4208 LD (4300H),A
    0x23,                       # 420B INC HL
    0x10, 0xF7,                 # 420C DJNZ 4205H
    0x18, 0xF0,                 # 420E JR 4200H
])
TABLE_16 = bytes([0x1, 0x5, 0x4, 0x6, 0x2, 0xA, 0x8, 0x9])


@pytest.mark.parametrize("ram_kb, ei", [(16, False), (48, True)])
def test_model1_card_loop(benchmark, record_speed, ram_kb, ei):
    def one_round():
        machine = Model1(ram_kb=ram_kb, expansion_interface=ei)
        machine.attach_card(MiniMoverCard(0x98))
        machine.load(0x4200, LOOP)
        machine.load(0x4240, TABLE_16)
        machine.set_entry(0x4200)
        machine.run_until(TSTATES_PER_ROUND)
        return machine

    machine = benchmark.pedantic(one_round, rounds=3, iterations=1)
    # 8 patterns per 424 T-state pass of the loop (7 x 50 + 45 + 29)
    assert len(machine.cards[0].latch_events) >= TSTATES_PER_ROUND // 424 * 8
    record_speed(benchmark, TSTATES_PER_ROUND)
