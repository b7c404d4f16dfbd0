"""The composed Model I (issue 5 points 1-4): the CPU running real programs on the map,
the I/O bus, the heartbeat and determinism.  T-states come from the conformance data."""

import gzip
import json

import pytest

from emu.common.errors import BudgetExceeded, UserError
from emu.trs80.clock import CLOCK_HZ, HEARTBEAT_TSTATES
from emu.trs80.memory_map import ROM_SIZE
from emu.trs80.model1 import Model1
from peripherals.minimover_card import MiniMoverCard

ORG = 0x4200
RESULT = 0x4300


def singlestep(conformance, name):
    with gzip.open(conformance / "singlestep" / f"{name}.json.gz") as handle:
        return json.load(handle)[0]


def tstates_of(conformance, name):
    """len(cycles) of an opcode's SingleStepTests entry = its T-states."""
    return len(singlestep(conformance, name)["cycles"])


def io_offset(conformance, name):
    """The index of the cycle whose pins contain 'i': the I/O access inside the instruction."""
    cycles = singlestep(conformance, name)["cycles"]
    offsets = [i for i, (_, _, pins) in enumerate(cycles) if pins and "i" in pins]
    assert len(offsets) == 1, f"{name}: expected one I/O cycle, got {offsets}"
    return offsets[0]


def run_program(machine, code, budget=100_000):
    machine.load(ORG, code)
    machine.set_entry(ORG)
    return machine.run(budget)


def test_clock_and_heartbeat_period_are_the_model_i_numbers():
    assert CLOCK_HZ == pytest.approx(1_774_083.33, abs=0.01)
    assert HEARTBEAT_TSTATES == 44_352
    assert HEARTBEAT_TSTATES == round(CLOCK_HZ / 40)


def test_model1_contract_attributes():
    machine = Model1()
    assert machine.memory.memory is machine.memory.memory and len(machine.memory.memory) == 65536
    assert machine.unclaimed_writes == []
    assert machine.io.device_at(0xFF) is machine.port_ff


def test_program_sees_rom_ff_ram_top_and_keyboard(conformance):
    machine = Model1(ram_kb=16)
    machine.keyboard.press("A")
    code = bytes([
        0x3E, 0x55,             # LD A,55H
        0x32, 0x00, 0x00,       # LD (0000H),A   ; ROM: ignored
        0x32, 0x00, 0x80,       # LD (8000H),A   ; above 16K: ignored
        0x32, 0x00, 0x3C,       # LD (3C00H),A   ; video RAM: 'U'
        0x3A, 0x00, 0x00,       # LD A,(0000H)
        0x32, 0x00, 0x43,       # LD (4300H),A
        0x3A, 0x00, 0x80,       # LD A,(8000H)
        0x32, 0x01, 0x43,       # LD (4301H),A
        0x3A, 0x01, 0x38,       # LD A,(3801H)   ; keyboard row 0
        0x32, 0x02, 0x43,       # LD (4302H),A
        0x76,                   # HALT
    ])
    assert run_program(machine, code) == "halt"
    mem = machine.memory.memory
    assert (mem[RESULT], mem[RESULT + 1], mem[RESULT + 2]) == (0xFF, 0xFF, 0x02)
    assert machine.render_screen().startswith("U")


def test_strobe_offsets_9_and_10_reach_the_card_latch(conformance):
    """VI-C: the latch is stamped with the write strobe's T-state: offset 9 in OUT (n),A,
    10 in OUT (C),r (SingleStepTests D3 and ED 79)."""
    out_n, out_c = io_offset(conformance, "d3"), io_offset(conformance, "ed_79")
    assert (out_n, out_c) == (9, 10)
    machine = Model1()
    card = MiniMoverCard(0x98)
    machine.attach_card(card)
    code = bytes([
        0x3E, 0x05,             # LD A,05H
        0xD3, 0x98,             # OUT (98H),A    ; base motor
        0x0E, 0x99,             # LD C,99H
        0xED, 0x79,             # OUT (C),A      ; shoulder motor
        0x76,                   # HALT
    ])
    start = machine.cpu.tstates
    run_program(machine, code)
    ld_a, out, ld_c = (tstates_of(conformance, n) for n in ("3e", "d3", "0e"))
    expected = [(start + ld_a + out_n, 0, 5, 5),
                (start + ld_a + out + ld_c + out_c, 1, 5, 5)]
    assert card.latch_events == expected


def test_in_offset_and_unclaimed_ports(conformance):
    class Spy:
        name = "spy"
        reads = []

        def io_read(self, port, tstate):
            self.reads.append((port, tstate))
            return 0x3C

        def io_write(self, port, value, tstate):
            raise AssertionError("no writes expected")

    machine = Model1()
    spy = Spy()
    machine.io.attach(spy, [0x40])
    code = bytes([
        0xDB, 0x40,             # IN A,(40H)     ; the spy
        0x32, 0x00, 0x43,       # LD (4300H),A
        0xDB, 0x50,             # IN A,(50H)     ; unclaimed: FFH
        0x32, 0x01, 0x43,       # LD (4301H),A
        0x3E, 0x09,             # LD A,09H
        0xD3, 0xC8,             # OUT (0C8H),A   ; unclaimed: recorded
        0x76,                   # HALT
    ])
    start = machine.cpu.tstates
    run_program(machine, code)
    in_n, ld_mem, ld_a = (tstates_of(conformance, n) for n in ("db", "32", "3e"))
    assert spy.reads == [(0x40, start + io_offset(conformance, "db"))]
    assert machine.memory.memory[RESULT:RESULT + 2] == b"\x3C\xFF"
    out_at = start + 2 * (in_n + ld_mem) + ld_a + io_offset(conformance, "d3")
    assert machine.unclaimed_writes == [(0xC8, 0x09, out_at)]


def test_card_on_port_ff_conflicts_with_the_model_i_itself():
    machine = Model1()
    with pytest.raises(UserError, match="FFH"):
        machine.attach_card(MiniMoverCard(0xF8))


def test_ram_and_heartbeat_options_are_checked():
    with pytest.raises(UserError, match="Expansion Interface"):
        Model1(ram_kb=48)
    with pytest.raises(UserError, match="heartbeat"):
        Model1(heartbeat=True)
    with pytest.raises(UserError, match="not offered"):
        Model1(ram_kb=32, expansion_interface=True)


def rom_with_rst38_to_4012():
    """A stand-in ROM: at 0038H "JP 4012H", the Level II RAM vector for RST 38H."""
    rom = bytearray([0xFF]) * ROM_SIZE
    rom[0x38:0x3B] = bytes([0xC3, 0x12, 0x40])     # JP 4012H
    return bytes(rom)


ISR = bytes([
    0xF5,                       # 4012 PUSH AF
    0x3A, 0xE0, 0x37,           # 4013 LD A,(37E0H) ; read + reset the latch
    0x32, 0x00, 0x43,           # 4016 LD (4300H),A
    0x21, 0x01, 0x43,           # 4019 LD HL,4301H
    0x34,                       # 401C INC (HL)     ; count ticks
    0xF1,                       # 401D POP AF
    0xFB,                       # 401E EI
    0xC9,                       # 401F RET
])
MAIN_IM1_LOOP = bytes([
    0xED, 0x56,                 # 4200 IM 1
    0xFB,                       # 4202 EI
    0x00,                       # 4203 NOP
    0x18, 0xFD,                 # 4204 JR 4203H
])


def ei_machine():
    machine = Model1(ram_kb=48, expansion_interface=True, rom=rom_with_rst38_to_4012())
    machine.load(0x4012, ISR)
    machine.load(ORG, MAIN_IM1_LOOP)
    machine.set_entry(ORG)
    return machine


def test_heartbeat_is_accepted_in_im1_at_the_first_boundary_after_44352(conformance):
    machine = ei_machine()
    machine.run_until(HEARTBEAT_TSTATES)
    assert machine.heartbeat_ticks == [HEARTBEAT_TSTATES]
    assert machine.cpu.int_line, "/INT is asserted while the latch is set"
    boundary = machine.cpu.tstates
    # The loop's instructions are NOP (4) and JR (12): the CPU stopped at the first
    # boundary at or after the tick, less than one instruction late.
    longest = max(tstates_of(conformance, "00"), tstates_of(conformance, "18"))
    assert HEARTBEAT_TSTATES <= boundary < HEARTBEAT_TSTATES + longest
    taken = machine.cpu.step()
    assert machine.cpu.get_state()["pc"] == 0x0038 and taken == 13   # RST 38H, IM 1: 13 T
    machine.run_until(HEARTBEAT_TSTATES * 3 + 1000)
    mem = machine.memory.memory
    assert mem[0x4300] == 0x80, "the ISR read bit 7 of 37E0H"
    assert mem[0x4301] == 3, "three ticks taken"
    assert machine.heartbeat_ticks == [HEARTBEAT_TSTATES * k for k in (1, 2, 3)]
    assert not machine.cpu.int_line, "reading 37E0H dropped /INT"
    assert machine.interrupt_latch.acknowledged == 3


def test_no_heartbeat_without_the_expansion_interface():
    machine = Model1(ram_kb=16, rom=rom_with_rst38_to_4012())
    machine.load(0x4012, ISR)
    machine.load(ORG, MAIN_IM1_LOOP)
    machine.set_entry(ORG)
    machine.run_until(HEARTBEAT_TSTATES * 5)
    assert machine.heartbeat_ticks == [] and machine.memory.memory[0x4301] == 0


def test_polled_heartbeat_with_interrupts_off_is_latched_until_read():
    machine = Model1(ram_kb=48, expansion_interface=True)
    code = bytes([
        0xF3,                   # 4200 DI
        0x3A, 0xE0, 0x37,       # 4201 LD A,(37E0H)
        0xE6, 0x80,             # 4204 AND 80H
        0x28, 0xF9,             # 4206 JR Z,4201H
        0x76,                   # 4208 HALT
    ])
    assert run_program(machine, code, budget=HEARTBEAT_TSTATES * 2) == "halt"
    assert HEARTBEAT_TSTATES < machine.cpu.tstates < HEARTBEAT_TSTATES + 100
    assert not machine.cpu.int_line


def test_budget_spent_is_budget_exceeded():
    machine = Model1()
    machine.load(ORG, bytes([0x18, 0xFE]))          # JR $
    machine.set_entry(ORG)
    with pytest.raises(BudgetExceeded, match="budget of 5000 spent"):
        machine.run(5000)


def test_runs_are_deterministic():
    def one_run():
        machine = ei_machine()
        card = MiniMoverCard(0x98)
        machine.attach_card(card)
        # Main loop: step the base motor through Table 16 forever, with the heartbeat on.
        machine.load(ORG, bytes([
            0xED, 0x56,             # 4200 IM 1
            0xFB,                   # 4202 EI
            0x21, 0x40, 0x42,       # 4203 LD HL,4240H (the table)
            0x06, 0x08,             # 4206 LD B,8
            0x7E,                   # 4208 LD A,(HL)
            0xD3, 0x98,             # 4209 OUT (98H),A
            0xD3, 0xC8,             # 420B OUT (0C8H),A ; also unclaimed
            0x23,                   # 420D INC HL
            0x10, 0xF8,             # 420E DJNZ 4208H
            0x18, 0xF1,             # 4210 JR 4203H
        ]))
        machine.load(0x4240, bytes([1, 5, 4, 6, 2, 0xA, 8, 9]))
        machine.set_entry(ORG)
        machine.run_until(HEARTBEAT_TSTATES * 2 + 500)
        return (card.latch_events, machine.unclaimed_writes, machine.heartbeat_ticks,
                machine.cpu.get_state(), bytes(machine.memory.memory))

    first, second = one_run(), one_run()
    assert len(first[0]) > 1000 and first[2] == [HEARTBEAT_TSTATES, 2 * HEARTBEAT_TSTATES]
    for name, a, b in zip(("latch events", "unclaimed writes", "ticks", "cpu", "memory"),
                          first, second):
        assert a == b, f"{name} differ between two identical runs"


ROUTINE = bytes([
    0x3E, 0x05,                 # 4400 LD A,05H
    0xD3, 0x98,                 # 4402 OUT (98H),A
    0xC9,                       # 4404 RET
])


@pytest.mark.parametrize("trap", [None, 0x4500])
def test_call_runs_a_routine_to_its_ret(conformance, trap):
    machine = Model1()
    card = MiniMoverCard(0x98)
    machine.attach_card(card)
    machine.load(0x4400, ROUTINE)
    if trap is not None:
        machine.load(trap, b"\x76")
    machine.set_entry(0x4200)
    before = machine.cpu.get_state()
    spent = machine.call(0x4400, 10_000, return_trap=trap)
    expected = sum(tstates_of(conformance, name) for name in ("3e", "d3", "c9"))
    assert spent == expected == machine.cpu.tstates
    after = machine.cpu.get_state()
    assert after["sp"] == before["sp"] and not after["halted"]
    assert after["pc"] == (before["pc"] if trap is None else trap)
    assert card.latch_events == [(tstates_of(conformance, "3e") + 9, 0, 5, 5)]
    # The machine carries over: a second call continues the same timeline.
    assert machine.call(0x4400, 10_000, return_trap=trap) == expected
    assert machine.cpu.tstates == 2 * expected


def test_call_errors():
    machine = Model1()
    machine.load(0x4400, bytes([0x18, 0xFE]))   # JR $: never returns
    machine.set_entry(0x4200)
    with pytest.raises(BudgetExceeded, match="before the routine at 4400H returned"):
        machine.call(0x4400, 1000)
    with pytest.raises(UserError, match="does not hold HALT"):
        machine.call(0x4400, 1000, return_trap=0x4600)


def test_32_character_mode_renders_even_columns():
    machine = Model1()
    code = bytes([
        0x3E, 0x08,             # LD A,08H
        0xD3, 0xFF,             # OUT (0FFH),A   ; port FF bit 3: 32 characters
        0x21, 0x41, 0x42,       # LD HL,4241H ("AB")
        0x22, 0x00, 0x3C,       # LD (3C00H),HL  ; 'A' at column 0, 'B' at column 1
        0x76,                   # HALT
    ])
    run_program(machine, code)
    lines = machine.render_screen().split("\n")
    assert len(lines) == 16 and len(lines[0]) == 32 and lines[0][0] == "A" and "B" not in lines[0]


def test_reset_button_is_an_nmi_to_0066():
    machine = Model1()
    machine.load(ORG, bytes([0x18, 0xFE]))          # JR $
    machine.set_entry(ORG)
    machine.run_until(100)
    machine.press_reset_button()
    machine.cpu.step()
    assert machine.cpu.get_state()["pc"] == 0x0066
