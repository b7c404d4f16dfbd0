"""Section X on the emulated machine: the X-B output procedure as a Z-80 program
driving the card in its 8-bit parallel-port configuration."""

import gzip
import json

from emu.trs80.model1 import Model1
from peripherals.minimover_card import MiniMoverCard

PORT = 0x0A     # X-C: the Cromemco single card computer's J1 port


def tstates_of(conformance, name):
    with gzip.open(conformance / "singlestep" / f"{name}.json.gz") as handle:
        return len(json.load(handle)[0]["cycles"])


def test_x_b_procedure_strobes_each_pattern_on_the_rising_edge(conformance):
    machine = Model1()
    card = MiniMoverCard.parallel(PORT)
    machine.attach_card(card)
    # For motor 2 (the shoulder) and pattern 1, then motor 6 (the hand) and pattern 9:
    #   pattern in bits 0-3, bit 7 clear, motor number in bits 4-6, output;
    #   then set bit 7 and output again (X-B).
    code = bytes([
        0x3E, 0x21,     # LD A,21H      ; motor 2, pattern 1, bit 7 clear
        0xD3, PORT,     # OUT (0AH),A
        0xF6, 0x80,     # OR 80H        ; set the strobe bit
        0xD3, PORT,     # OUT (0AH),A   ; rising edge: latch
        0x3E, 0x69,     # LD A,69H      ; motor 6, pattern 9
        0xD3, PORT,     # OUT (0AH),A
        0xF6, 0x80,     # OR 80H
        0xD3, PORT,     # OUT (0AH),A
        0xDB, PORT,     # IN A,(0AH)    ; the inputs, uninverted (X-A)
        0x76,           # HALT
    ])
    machine.load(0x4200, code)
    machine.set_entry(0x4200)
    card.grip_switch = True
    assert machine.run(10_000) == "halt"
    assert card.motor_latches == [0, 1, 0, 0, 0, 9]
    # Latched at the strobe (offset 9) of the second OUT of each pair; instruction
    # lengths from SingleStepTests (LD A,n 3E, OUT (n),A D3, OR n F6).
    ld, out, or_ = (tstates_of(conformance, name) for name in ("3e", "d3", "f6"))
    first = ld + out + or_ + 9
    second = ld + out + or_ + out + ld + out + or_ + 9
    assert [(t, m, p) for t, m, p, _ in card.latch_events] == [(first, 1, 1), (second, 5, 9)]
    assert machine.cpu.get_state()["a"] == 0x7F      # grip switch closed pulls bit 7 low
