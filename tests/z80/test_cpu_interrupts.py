"""Interrupts, NMI, HALT and the EI delay of the Z-80 core.

T-state counts are the Zilog Z80 CPU User Manual's (UM0080, "Interrupt
Response"): NMI 11 T (5,3,3), IM 0 with RST p on the bus 13 T (an INTA M1
with two wait states, 6, then 3,3), IM 1 13 T, IM 2 19 T (7,3,3,3,3); a
halted CPU executes NOP M1 cycles of 4 T.
"""

from __future__ import annotations

import pytest

from emu.z80.bus import FlatBus
from emu.z80.cpu import Z80

ORG = 0x0100
STACK = 0xF000

EI, DI, NOP, HALT = 0xFB, 0xF3, 0x00, 0x76
RETI = (0xED, 0x4D)
RETN = (0xED, 0x45)
LD_A_I = (0xED, 0x57)


def make_cpu(code: bytes, **state) -> tuple[Z80, FlatBus]:
    bus = FlatBus()
    bus.load(ORG, code)
    cpu = Z80(bus)
    cpu.set_state({"pc": ORG, "sp": STACK, "tstates": 0, **state})
    return cpu, bus


def stacked_word(cpu: Z80, bus: FlatBus) -> int:
    sp = cpu.get_state()["sp"]
    return bus.memory[sp] | bus.memory[(sp + 1) & 0xFFFF] << 8


@pytest.mark.parametrize("mode, int_data, target, tstates", [
    (0, 0xCF, 0x0008, 13),   # IM 0, RST 08H on the data bus
    (0, 0xFF, 0x0038, 13),   # IM 0, the floating bus reads FF = RST 38H
    (1, 0x00, 0x0038, 13),   # IM 1 ignores the data bus
])
def test_maskable_interrupt_im0_im1(mode, int_data, target, tstates):
    cpu, bus = make_cpu(bytes([NOP] * 4), im=mode, iff1=1, iff2=1)
    cpu.int_data = int_data
    cpu.int_line = True
    taken = cpu.step()
    state = cpu.get_state()
    assert taken == tstates, f"IM {mode} response took {taken} T, Zilog manual says {tstates}"
    assert state["pc"] == target
    assert state["sp"] == STACK - 2 and stacked_word(cpu, bus) == ORG, "return address not pushed"
    assert (state["iff1"], state["iff2"]) == (0, 0)
    assert state["wz"] == target


def test_maskable_interrupt_im2_reads_vector_at_i_and_data_bus():
    cpu, bus = make_cpu(bytes([NOP] * 4), im=2, iff1=1, iff2=1, i=0x40)
    bus.memory[0x4020] = 0x34
    bus.memory[0x4021] = 0x12
    cpu.int_data = 0x20
    cpu.int_line = True
    assert cpu.step() == 19
    state = cpu.get_state()
    assert state["pc"] == 0x1234
    assert stacked_word(cpu, bus) == ORG
    assert cpu.tstates == 19


def test_interrupt_response_increments_r():
    cpu, _bus = make_cpu(bytes([NOP]), im=1, iff1=1, iff2=1, r=0x05)
    cpu.int_line = True
    cpu.step()
    assert cpu.get_state()["r"] == 0x06


def test_no_interrupt_while_disabled():
    cpu, _bus = make_cpu(bytes([NOP] * 64), im=1, iff1=0, iff2=0)
    cpu.int_line = True
    assert cpu.run(100) == "until"
    assert cpu.tstates == 100 and cpu.get_state()["pc"] == ORG + 25


def test_ei_delays_acceptance_by_one_instruction():
    # EI / NOP / NOP with /INT already low: the NOP after EI still runs.
    cpu, bus = make_cpu(bytes([EI, NOP, NOP]), im=1)
    cpu.int_line = True
    assert cpu.step() == 4          # EI
    assert cpu.get_state()["ei"] == 1
    assert cpu.step() == 4          # NOP: no interrupt directly after EI
    assert cpu.get_state()["pc"] == ORG + 2
    assert cpu.step() == 13         # now the IM 1 response
    assert cpu.get_state()["pc"] == 0x38
    assert stacked_word(cpu, bus) == ORG + 2


def test_ei_delay_also_holds_in_run():
    cpu, bus = make_cpu(bytes([EI, NOP, NOP, NOP]), im=1)
    cpu.int_line = True
    bus.memory[0x38] = HALT
    assert cpu.run(10_000) == "halt"
    assert stacked_word(cpu, bus) == ORG + 2, "interrupt must follow the instruction after EI"
    assert cpu.tstates == 4 + 4 + 13 + 4   # EI, NOP, response, HALT at 0038h


def test_repeated_ei_keeps_blocking():
    cpu, _bus = make_cpu(bytes([EI, EI, EI, NOP]), im=1)
    cpu.int_line = True
    for expected_pc in (ORG + 1, ORG + 2, ORG + 3, ORG + 4):
        assert cpu.step() == 4
        assert cpu.get_state()["pc"] == expected_pc
    assert cpu.step() == 13


def test_int_line_is_level_triggered():
    # Handler at 38h: EI / RETI.  With /INT held low the CPU re-enters the
    # handler after each RETI; released, it returns to the main program.
    cpu, bus = make_cpu(bytes([NOP] * 8), im=1, iff1=1, iff2=1)
    bus.memory[0x38:0x3B] = bytes([EI, *RETI])
    cpu.int_line = True
    assert cpu.step() == 13             # accept
    assert cpu.step() == 4              # EI
    assert cpu.step() == 14             # RETI (not interrupted: EI delay)
    assert cpu.get_state()["pc"] == ORG
    assert cpu.step() == 13             # still low: accepted again
    assert cpu.get_state()["pc"] == 0x38
    cpu.int_line = False
    cpu.step()                          # EI
    cpu.step()                          # RETI
    assert cpu.step() == 4              # NOP of the main program
    assert cpu.get_state()["pc"] == ORG + 1


def test_halt_then_int_wakes_and_pushes_address_after_halt():
    cpu, bus = make_cpu(bytes([EI, HALT, NOP]), im=1)
    bus.memory[0x38] = HALT
    assert cpu.run(1000) == "halt"
    assert cpu.halted and cpu.tstates == 8
    assert cpu.get_state()["pc"] == ORG + 2, "PC rests after the HALT"
    # While halted each step is a NOP M1 cycle: 4 T, R counts it.
    r_before = cpu.get_state()["r"]
    assert [cpu.step() for _ in range(3)] == [4, 4, 4]
    assert cpu.get_state()["r"] == (r_before + 3) & 0x7F
    assert cpu.get_state()["pc"] == ORG + 2
    cpu.int_line = True
    assert cpu.step() == 13
    assert not cpu.halted
    assert cpu.get_state()["pc"] == 0x38
    assert stacked_word(cpu, bus) == ORG + 2


def test_halted_run_waits_in_4t_cycles_until_the_deadline():
    cpu, _bus = make_cpu(bytes([HALT]), im=1)
    assert cpu.run(100) == "halt" and cpu.tstates == 4
    r_before = cpu.get_state()["r"]
    assert cpu.run(103) == "until"
    assert cpu.tstates == 104, "HALT NOP cycles are 4 T each; run stops at the first boundary >= until"
    assert cpu.get_state()["r"] == (r_before + 25) & 0x7F
    assert cpu.halted


def test_halted_run_is_woken_by_int_raised_before_the_call():
    cpu, bus = make_cpu(bytes([EI, HALT]), im=1)
    bus.memory[0x38] = HALT
    assert cpu.run(1000) == "halt"
    cpu.int_line = True
    assert cpu.run(2000) == "halt"      # woke, ran to the HALT at 0038h
    assert cpu.get_state()["pc"] == 0x39
    assert cpu.tstates == 8 + 13 + 4


def test_nmi_timing_and_iff_handling():
    cpu, bus = make_cpu(bytes([NOP] * 4), im=1, iff1=1, iff2=1)
    bus.memory[0x66:0x68] = bytes(RETN)
    cpu.nmi()
    assert cpu.step() == 11, "NMI response is 11 T (Zilog manual)"
    state = cpu.get_state()
    assert state["pc"] == 0x66 and stacked_word(cpu, bus) == ORG
    assert (state["iff1"], state["iff2"]) == (0, 1), "NMI clears IFF1 and keeps IFF2"
    assert cpu.step() == 14                     # RETN
    state = cpu.get_state()
    assert state["pc"] == ORG and state["iff1"] == 1, "RETN copies IFF2 back to IFF1"


def test_nmi_is_an_edge_and_ignores_iff1():
    cpu, _bus = make_cpu(bytes([NOP] * 8), iff1=0, iff2=0)
    cpu.nmi()
    assert cpu.step() == 11
    assert cpu.get_state()["pc"] == 0x66
    assert cpu.step() == 4, "one edge, one NMI"


def test_nmi_wakes_halt():
    cpu, bus = make_cpu(bytes([HALT, NOP]))
    assert cpu.run(100) == "halt"
    cpu.nmi()
    assert cpu.step() == 11
    assert not cpu.halted
    assert stacked_word(cpu, bus) == ORG + 1


def test_nmi_raised_by_a_port_write_is_taken_at_the_next_boundary():
    cpu_box = []

    class NmiOnWrite(FlatBus):
        def io_write(self, port, value, tstate):
            super().io_write(port, value, tstate)
            cpu_box[0].nmi()

    bus = NmiOnWrite()
    bus.load(ORG, bytes([0xD3, 0x10, NOP, NOP]))   # OUT (10H),A
    bus.memory[0x66] = HALT
    cpu = Z80(bus)
    cpu_box.append(cpu)
    cpu.set_state({"pc": ORG, "sp": STACK})
    assert cpu.run(1000) == "halt"
    assert stacked_word(cpu, bus) == ORG + 2, "NMI accepted right after the OUT"
    assert cpu.tstates == 11 + 11 + 4


def test_interrupt_after_ld_a_i_reads_pv_clear():
    # NMOS erratum ("The Undocumented Z80 Documented", LD A,I): an interrupt
    # accepted straight after LD A,I / LD A,R leaves P/V = 0 although IFF2 = 1.
    cpu, _bus = make_cpu(bytes([EI, *LD_A_I, NOP]), im=1, i=0x80)
    cpu.step()                          # EI
    cpu.step()                          # LD A,I: P/V = IFF2 = 1
    assert cpu.get_state()["f"] & 0x04
    assert cpu.get_state()["p"] == 1
    cpu.int_line = True
    assert cpu.step() == 13
    assert not cpu.get_state()["f"] & 0x04

    # Without the interrupt the flag stays set.
    cpu, _bus = make_cpu(bytes([EI, *LD_A_I, NOP]), im=1, i=0x80)
    cpu.step()
    cpu.step()
    cpu.step()
    assert cpu.get_state()["f"] & 0x04


def test_im0_executes_a_single_byte_instruction_from_the_bus():
    # IM 0 with a non-RST byte: the instruction runs with two extra wait
    # states in the INTA M1 (Zilog manual, Mode 0); INC A is 4 T -> 6 T.
    cpu, _bus = make_cpu(bytes([NOP] * 4), im=0, iff1=1, iff2=1, a=0x41)
    cpu.int_data = 0x3C                 # INC A
    cpu.int_line = True
    assert cpu.step() == 6
    state = cpu.get_state()
    assert state["a"] == 0x42 and state["pc"] == ORG and state["sp"] == STACK
    assert (state["iff1"], state["iff2"]) == (0, 0)


def test_no_interrupt_between_chained_prefixes():
    # DD DD 21 nn nn: the first DD is ignored (4 T) but the CPU is inside an
    # instruction: neither INT nor NMI is taken until LD IX,nn completes
    # (z80.info "Decoding Z80 opcodes": NONI).
    cpu, bus = make_cpu(bytes([0xDD, 0xDD, 0x21, 0x34, 0x12, NOP]), im=1, iff1=1, iff2=1)
    assert cpu.step() == 4              # ignored DD
    cpu.nmi()
    cpu.int_line = True
    assert cpu.step() == 14             # DD 21 34 12: LD IX,1234H
    assert cpu.get_state()["ix"] == 0x1234
    assert cpu.step() == 11             # then the NMI
    assert stacked_word(cpu, bus) == ORG + 5


def test_run_does_not_interrupt_a_prefix_chain():
    code = bytes([0xFD] * 6 + [0x21, 0x78, 0x56, HALT])
    cpu, bus = make_cpu(code, im=1, iff1=1, iff2=1)
    bus.memory[0x38] = HALT
    cpu.int_line = True
    cpu.step()                          # accepted at once: not after a prefix
    assert cpu.get_state()["pc"] == 0x38
    cpu, bus = make_cpu(code, im=1, iff1=1, iff2=1)
    bus.memory[0x38] = HALT
    cpu.step()                          # first FD, ignored
    cpu.int_line = True
    assert cpu.run(10_000) == "halt"
    assert stacked_word(cpu, bus) == ORG + 9, "interrupt only after LD IY,nn"
    assert cpu.get_state()["iy"] == 0x5678


def test_run_past_its_deadline_does_nothing_even_with_an_interrupt_pending():
    cpu, _bus = make_cpu(bytes([NOP] * 4), im=1, iff1=1, iff2=1, tstates=500)
    cpu.int_line = True
    assert cpu.run(400) == "until"
    assert cpu.tstates == 500 and cpu.get_state()["pc"] == ORG
    assert cpu.run(501) == "until"
    assert cpu.get_state()["pc"] == 0x38 and cpu.tstates == 513
