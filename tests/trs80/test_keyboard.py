"""Keyboard matrix at 3800H-3BFFH (issue 5 point 1): bit i of the address selects row i,
the selected rows are OR'd, a pressed key reads 1, the Model I layout."""

import pytest

from emu.common.errors import UserError
from emu.trs80.memory_map import Model1Memory

# The Model I layout (trs80-model1-notes.md, from the MAME and xtrs key tables):
# key -> (row address, data bit).
MANUAL_LAYOUT = {
    "@": (0x3801, 0), "A": (0x3801, 1), "G": (0x3801, 7),
    "H": (0x3802, 0), "O": (0x3802, 7), "P": (0x3804, 0), "W": (0x3804, 7),
    "X": (0x3808, 0), "Z": (0x3808, 2),
    "0": (0x3810, 0), "7": (0x3810, 7), "8": (0x3820, 0), "/": (0x3820, 7),
    "ENTER": (0x3840, 0), "CLEAR": (0x3840, 1), "BREAK": (0x3840, 2), "SPACE": (0x3840, 7),
    "SHIFT": (0x3880, 0),
}


def test_no_key_pressed_reads_zero_everywhere():
    bus = Model1Memory()
    assert set(bus.memory[0x3800:0x3C00]) == {0}


@pytest.mark.parametrize("key", sorted(MANUAL_LAYOUT))
def test_each_key_is_at_its_row_and_column(key):
    bus = Model1Memory()
    bus.keyboard.press(key)
    row_addr, bit = MANUAL_LAYOUT[key]
    assert bus.memory[row_addr] == 1 << bit, f"{key}: row {row_addr:04X}H reads {bus.memory[row_addr]:02X}H"
    for other in (0x3801, 0x3802, 0x3804, 0x3808, 0x3810, 0x3820, 0x3840, 0x3880):
        if other != row_addr:
            assert bus.memory[other] == 0, f"{key} shows up in row {other:04X}H"
    assert bus.memory[0x38FF] == 1 << bit, "38FFH selects every row"
    bus.keyboard.release(key)
    assert bus.memory[row_addr] == 0


def test_selected_rows_are_ored_and_the_page_is_mirrored():
    bus = Model1Memory()
    bus.keyboard.press("A", "H", "ENTER")      # rows 0, 1, 6; bits 1, 0, 0
    assert bus.memory[0x3803] == 0b11           # rows 0 and 1
    assert bus.memory[0x3841] == 0b11           # rows 0 and 6
    assert bus.memory[0x3842] == 0b01
    assert bus.memory[0x3800] == 0              # no row selected
    for mirror in (0x3900, 0x3A00, 0x3B00):
        assert bus.memory[mirror:mirror + 256] == bus.memory[0x3800:0x3900]
    assert bus.keyboard.pressed() == ["A", "H", "ENTER"]
    bus.keyboard.release_all()
    assert bus.memory[0x38FF] == 0


def test_unknown_key_is_one_clear_error():
    bus = Model1Memory()
    with pytest.raises(UserError, match="unknown Model I key 'F1'"):
        bus.keyboard.press("F1")


def test_letters_are_case_insensitive():
    lower, upper = Model1Memory(), Model1Memory()
    lower.keyboard.press("a", "enter")
    upper.keyboard.press("A", "ENTER")
    assert lower.memory[0x3800:0x3C00] == upper.memory[0x3800:0x3C00]
    assert lower.memory[0x3801] == 1 << 1 and lower.keyboard.pressed() == ["A", "ENTER"]
