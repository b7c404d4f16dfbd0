"""The MiniMover-5 interface card (issue 5 points 5-9) against the manual's own numbers:
VI-B port tables, VI-C Table 4, VI-D and II-C (15 / 143), VI-E and Table 16, IX-E, X-B."""

import pytest

from emu.common.errors import UserError
from emu.trs80.iobus import IOBus
from peripherals.minimover_card import (MOTOR_NAMES, PHASE_TABLE, MiniMoverCard, describe_pattern,
                                        energised_windings, parse_card_spec)

# VI-B, the two address tables, in decimal as printed.
VI_B_FIRST_SET = {152: "Base Motor", 153: "Shoulder Motor", 154: "Elbow Motor",
                  155: "Wrist Right Motor", 156: "Wrist Left Motor", 157: "Hand Motor",
                  158: "Auxiliary 4-bit Output", 159: "Auxiliary 4-bit Input"}
VI_B_SECOND_SET = {184: "Base Motor", 185: "Shoulder Motor", 186: "Elbow Motor",
                   187: "Wrist Right Motor", 188: "Wrist Left Motor", 189: "Hand Motor",
                   190: "Auxiliary 4-bit Output", 191: "Auxiliary 4-bit Input"}
# Table 16 as printed: 1, 5, 4, 6, 2, 0AH, 8, 9.
TABLE_16 = [0x1, 0x5, 0x4, 0x6, 0x2, 0xA, 0x8, 0x9]


class ArmSpy:
    def __init__(self):
        self.calls = []
        self.grip_switch_closed = False

    def on_latch(self, motor, energised, tstate):
        self.calls.append((motor, energised, tstate))


@pytest.mark.parametrize("card, table", [
    (MiniMoverCard(), VI_B_FIRST_SET),
    (MiniMoverCard.for_jumper("E1-E2"), VI_B_FIRST_SET),
    (MiniMoverCard.for_jumper("E1-E3"), VI_B_SECOND_SET),
    (MiniMoverCard.for_arm(2), VI_B_SECOND_SET),
])
def test_vi_b_jumper_settings_answer_the_printed_ports(card, table):
    assert card.ports() == sorted(table)
    motor_ports = sorted(table)[:6]
    for motor, port in enumerate(motor_ports):
        assert table[port].lower().startswith(MOTOR_NAMES[motor]), (port, MOTOR_NAMES[motor])
        card.io_write(port, 0x5, 1000 + port)
        assert card.motor_latches[motor] == 0x5, f"OUT {port} did not reach the {MOTOR_NAMES[motor]} latch"
    card.io_write(sorted(table)[6], 0x3, 0)
    assert card.aux_output == 0x3


@pytest.mark.parametrize("spec, base", [("1", 0x98), ("2", 0xB8), ("E1-E3", 0xB8),
                                        ("0x40", 0x40), ("B8H", 0xB8), ("184", 0xB8), ("$F0", 0xF0)])
def test_card_specs(spec, base):
    assert parse_card_spec(spec) == base


@pytest.mark.parametrize("base", [0x99, 0x9F, 0xBC, 0x01, 0x100, -8])
def test_a_base_the_jumper_cannot_produce_is_one_clear_error(base):
    with pytest.raises(UserError) as info:
        MiniMoverCard(base)
    assert "\n" not in str(info.value)
    with pytest.raises(UserError):
        parse_card_spec(f"{base:X}H")


def test_bad_card_spec_and_jumper_and_arm_number():
    with pytest.raises(UserError, match="--card 'three'"):
        parse_card_spec("three")
    with pytest.raises(UserError, match="E1-E2"):
        MiniMoverCard.for_jumper("E2-E3")
    with pytest.raises(UserError, match="arm number 3"):
        MiniMoverCard.for_arm(3)


def test_rewired_card_any_base_with_low_three_bits_zero():
    card = MiniMoverCard(0x40)
    assert card.ports() == list(range(0x40, 0x48)) and card.jumper is None


def test_vi_c_latch_holds_d0_d3_until_the_next_out_and_stamps_the_strobe():
    card = MiniMoverCard()
    card.io_write(0x9A, 0xF6, 5_000)      # only D0-D3 are latched
    assert card.motor_latches[2] == 0x6
    card.io_write(0x98, 0x01, 6_000)      # another port leaves the elbow alone
    assert card.motor_latches[2] == 0x6
    card.io_write(0x9A, 0x02, 7_000)
    assert card.motor_latches[2] == 0x2
    assert [(t, m, p) for t, m, p, _ in card.latch_events] == [(5_000, 2, 6), (6_000, 0, 1), (7_000, 2, 2)]


def test_table_4_aux_output_pins_inverted_on_odd_true_on_even():
    card = MiniMoverCard()
    card.io_write(0x9E, 0b0101, 0)        # D0 = 1, D1 = 0, D2 = 1, D3 = 0
    pins = card.aux_output_pins()
    # Pin 1/3/5/7: Data Out bit 0..3 (the complement of what was written, VI-C);
    # pin 2/4/6/8: "Inverted" outputs, which carry the data as written.
    assert [pins[p] for p in (1, 3, 5, 7)] == [0, 1, 0, 1]
    assert [pins[p] for p in (2, 4, 6, 8)] == [1, 0, 1, 0]
    assert card.aux_output_events == [(0, 0b0101)]


def test_vi_e_table_16_patterns_never_set_both_windings_of_a_pair():
    assert list(PHASE_TABLE) == TABLE_16
    for pattern in TABLE_16:
        assert not (pattern & 0x3 == 0x3 or pattern & 0xC == 0xC), pattern
        assert energised_windings(pattern) == pattern, f"{pattern:X}H must drive exactly its bits"
        assert "Table 16" in describe_pattern(pattern)


@pytest.mark.parametrize("pattern, energised", [
    (0x3, 0x0), (0xC, 0x0), (0xF, 0x0), (0x7, 0x4), (0xB, 0x8), (0xD, 0x1), (0xE, 0x2),
])
def test_vi_e_nand_gating_outside_table_16_is_reported_with_the_real_windings(pattern, energised):
    arm = ArmSpy()
    card = MiniMoverCard(arm=arm)
    card.io_write(0x9D, pattern, 321)
    assert card.energised(5) == energised
    assert arm.calls == [(5, energised, 321)]
    (tstate, motor, latched, on, text), = card.anomalies
    assert (tstate, motor, latched, on) == (321, 5, pattern, energised)
    assert "not in Table 16" in text and "hand" in text


def test_all_off_is_free_and_back_drivable_and_not_an_anomaly():
    card = MiniMoverCard()
    card.io_write(0x98, 0x0A, 0)
    assert not card.motor_free(0)
    card.io_write(0x98, 0x00, 10)
    assert card.motor_free(0) and card.anomalies == []
    assert "back-driven" in describe_pattern(0)


def test_arm_is_told_every_motor_latch_write_even_unchanged():
    arm = ArmSpy()
    card = MiniMoverCard(0xB8, arm=arm)
    for motor, t in ((0, 100), (0, 200), (5, 300)):
        card.io_write(0xB8 + motor, 0x9, t)
    card.io_write(0xBE, 0x9, 400)           # aux output: not a motor
    assert arm.calls == [(0, 0x9, 100), (0, 0x9, 200), (5, 0x9, 300)]


def test_vi_d_and_ii_c_aux_input_15_open_143_grip_closed():
    card = MiniMoverCard()
    assert card.io_read(159, 0) == 15
    card.grip_switch = True
    assert card.io_read(159, 0) == 143
    arm = ArmSpy()
    card.arm = arm                          # an attached arm's switch wins
    assert card.io_read(159, 0) == 15
    arm.grip_switch_closed = True
    assert card.io_read(159, 0) == 143
    second = MiniMoverCard.for_arm(2)
    assert second.io_read(191, 0) == 15


def test_vi_d_user_inputs_bits_4_to_6_read_1_when_switched_to_ground():
    card = MiniMoverCard()
    card.set_user_input(4, True)
    card.set_user_input(6, True)
    assert card.io_read(159, 0) == 0x0F | 0x10 | 0x40
    card.set_user_input(4, False)
    assert card.io_read(159, 0) == 0x4F
    card.user_inputs = 0x70
    assert card.io_read(159, 0) == 0x7F
    with pytest.raises(UserError, match="bits 4-6"):
        card.set_user_input(7, True)
    with pytest.raises(UserError, match="bits 4-6"):
        card.user_inputs = 0x80


def test_ports_other_than_the_input_read_open_bus_and_out_to_input_latches_nothing():
    card = MiniMoverCard()
    assert card.io_read(0x98, 0) == 0xFF
    card.io_write(0x9F, 0x0A, 55)
    assert card.ignored_writes == [(55, 0x0A)] and card.motor_latches == [0] * 6


def test_ix_e_two_cards_one_per_jumper_on_one_bus():
    bus = IOBus()
    first, second = MiniMoverCard.for_arm(1), MiniMoverCard.for_arm(2)
    bus.attach(first, first.ports())
    bus.attach(second, second.ports())
    bus.io_write(152, 0x1, 10)
    bus.io_write(189, 0x9, 20)
    assert first.motor_latches == [1, 0, 0, 0, 0, 0]
    assert second.motor_latches == [0, 0, 0, 0, 0, 9]
    second.grip_switch = True
    assert (bus.io_read(159, 30), bus.io_read(191, 40)) == (15, 143)
    with pytest.raises(UserError, match="claimed by both"):
        bus.attach(MiniMoverCard(0x98), MiniMoverCard(0x98).ports())


def test_section_x_parallel_mode_latches_on_the_rising_edge_of_bit_7():
    arm = ArmSpy()
    card = MiniMoverCard.parallel(0x0A, arm=arm)      # X-C: Cromemco J1 is port 0AH
    assert card.ports() == [0x0A]
    # X-B: pattern in bits 0-3, motor number in bits 4-6, bit 7 clear; then set bit 7.
    shoulder_pattern_1 = (2 << 4) | 0x1               # "pattern one to motor number 2"
    card.io_write(0x0A, shoulder_pattern_1, 100)
    assert card.motor_latches == [0] * 6, "bit 7 low: no strobe yet"
    card.io_write(0x0A, 0x80 | shoulder_pattern_1, 111)
    assert card.motor_latches[1] == 0x1 and arm.calls == [(1, 0x1, 111)]
    card.io_write(0x0A, 0x80 | (2 << 4) | 0x5, 122)   # bit 7 stays high: no new edge
    assert card.motor_latches[1] == 0x1
    card.io_write(0x0A, (6 << 4) | 0x9, 133)
    card.io_write(0x0A, 0x80 | (6 << 4) | 0x9, 144)   # motor 6 (110) is the hand
    assert card.motor_latches[5] == 0x9
    card.io_write(0x0A, 0x00, 150)
    card.io_write(0x0A, 0x80 | (7 << 4) | 0x1, 160)   # 7 is no motor
    assert card.unmapped_strobes == [(160, 0xF1)]


def test_section_x_inverting_port_and_uninverted_inputs():
    card = MiniMoverCard.parallel(0x0B, inverting_port=True)
    card.io_write(0x0B, ~((1 << 4) | 0x4) & 0xFF, 0)            # inverted port, bit 7 low
    card.io_write(0x0B, ~(0x80 | (1 << 4) | 0x4) & 0xFF, 10)
    assert card.motor_latches[0] == 0x4, "motor 1 is the base"
    # X-A: IC19 is replaced by jumpers: the pulled-up inputs arrive uninverted.
    assert card.io_read(0x0B, 0) == 0xFF
    card.grip_switch = True
    assert card.io_read(0x0B, 0) == 0x7F


def test_state_summary_for_json():
    card = MiniMoverCard()
    card.io_write(0x98, 0x0A, 0)
    state = card.state()
    assert state["motor_latches"]["base"] == 0x0A and state["windings_energised"]["base"] == 0x0A
    assert state["ports"] == list(range(152, 160)) and state["jumper"] == "E1-E2"
    assert state["aux_input"] == 15


def test_vi_e_gating_exhaustively_over_all_16_latch_values():
    """Never both windings of a pair; a pattern without a clash drives exactly its bits;
    an anomaly is reported exactly for the values that are neither Table 16 nor all-off."""
    for pattern in range(16):
        card = MiniMoverCard()
        card.io_write(0x98, pattern, 0)
        on = card.energised(0)
        assert on & 0x3 != 0x3 and on & 0xC != 0xC, f"{pattern:X}H: both windings of a pair on"
        clash_free = pattern & 0x3 != 0x3 and pattern & 0xC != 0xC
        assert (on == pattern) == clash_free, f"{pattern:X}H -> {on:X}H"
        expected_anomaly = pattern != 0 and pattern not in TABLE_16
        assert bool(card.anomalies) == expected_anomaly, f"{pattern:X}H anomaly report wrong"
    # The clash-free values are exactly Table 16 plus all-off.
    assert sorted(p for p in range(16) if p & 3 != 3 and p & 0xC != 0xC) == sorted(TABLE_16 + [0])


def _card_record(card, arm):
    return (card.latch_events, card.anomalies, card.ignored_writes, card.unmapped_strobes,
            card.aux_output_events, card.motor_latches, card.aux_output, arm.calls)


@pytest.mark.parametrize("make", [lambda arm: MiniMoverCard(0x98, arm=arm),
                                  lambda arm: MiniMoverCard(0x98, arm=arm, record=False),
                                  lambda arm: MiniMoverCard.parallel(0x98, arm=arm),
                                  lambda arm: MiniMoverCard.parallel(0x98, arm=arm,
                                                                     inverting_port=True)],
                         ids=["trs80", "trs80-unrecorded", "parallel", "parallel-inverting"])
def test_writes_through_the_bus_equal_writes_to_the_card(make):
    """The bus calls each port's writer the card resolved at attach (io_writer):
    every value to every port, in both modes, leaves the records that the
    card's own io_write leaves."""
    direct_arm, bus_arm = ArmSpy(), ArmSpy()
    direct, on_bus = make(direct_arm), make(bus_arm)
    bus = IOBus()
    bus.attach(on_bus, on_bus.ports())
    t = 0
    for value in range(256):
        for port in on_bus.ports():
            for written in (value ^ 0x80, value):     # bit 7 both ways: Section X's strobe
                t += 7
                direct.io_write(port, written, t)
                bus.io_write(0x3400 | port, written, t)
    assert bus.unclaimed_writes == []
    assert _card_record(on_bus, bus_arm) == _card_record(direct, direct_arm)
    assert len(bus_arm.calls) > 0
