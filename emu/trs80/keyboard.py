"""The Model I keyboard matrix at 3800H-3BFFH.

The keyboard is eight rows of eight keys.  Reading address 3800H+m drives the
row lines selected by address bits A0-A7 (bit i selects row i) and returns the
OR of the selected rows on D0-D7, one data bit per column; a pressed key reads
1 (TRS-80 Model I Technical Reference Manual, keyboard section: "All of the
horizontal address lines are made to go high at the same time as KYBD* goes
low.  If the CPU detects a logical '1' on one of the data lines, there is a key
pressed").  Only A0-A7 are decoded, so 3900H-3BFFH mirror 3800H-38FFH.

The layout (row, column) is the Model I's, as tabulated in
shared/reference/trs80-model1-notes.md (rows 0-3 letters, row 4 and 5 digits
and punctuation, row 6 the control keys, row 7 SHIFT).  Shifted symbols are
the same key as their unshifted partner plus SHIFT, so keys are named by their
unshifted legend; ``press("!")`` is not offered -- press "SHIFT" and "1".

The matrix is *materialised*: whenever the key state changes, the 1024 bytes
at 3800H-3BFFH are recomputed into the machine's memory, so the CPU reads them
on its direct fast path like any other memory.
"""

from __future__ import annotations

from emu.common.errors import UserError

KEYBOARD_START = 0x3800
KEYBOARD_END = 0x3C00  # exclusive
ROWS = 8

#: Key names by (row, column): the Model I layout.  Row 3 columns 3-7 have no
#: key on the Model I.
LAYOUT: tuple[tuple[str | None, ...], ...] = (
    ("@", "A", "B", "C", "D", "E", "F", "G"),
    ("H", "I", "J", "K", "L", "M", "N", "O"),
    ("P", "Q", "R", "S", "T", "U", "V", "W"),
    ("X", "Y", "Z", None, None, None, None, None),
    ("0", "1", "2", "3", "4", "5", "6", "7"),
    ("8", "9", ":", ";", ",", "-", ".", "/"),
    ("ENTER", "CLEAR", "BREAK", "UP", "DOWN", "LEFT", "RIGHT", "SPACE"),
    ("SHIFT", None, None, None, None, None, None, None),
)

#: key name -> (row, column)
KEY_POSITIONS: dict[str, tuple[int, int]] = {
    name: (row, column)
    for row, names in enumerate(LAYOUT)
    for column, name in enumerate(names)
    if name is not None
}


def key_position(name: str) -> tuple[int, int]:
    """(row, column) of a key by its name (case-insensitive for letters and control keys)."""
    key = name.upper() if len(name) > 1 or name.isalpha() else name
    if key == " ":
        key = "SPACE"
    try:
        return KEY_POSITIONS[key]
    except KeyError:
        known = " ".join(KEY_POSITIONS)
        raise UserError(f"unknown Model I key {name!r}; the keys are: {known}") from None


def matrix_byte(rows: list[int], address_low: int) -> int:
    """What a read of 3800H+address_low returns: the OR of the rows whose address bit is set."""
    value = 0
    for row in range(ROWS):
        if address_low & (1 << row):
            value |= rows[row]
    return value


class Keyboard:
    """Key state and its image in memory (``memory[3800H:3C00H]``)."""

    def __init__(self, memory: bytearray) -> None:
        self._memory = memory
        self.rows = [0] * ROWS  # bit c of rows[r] = key (r, c) is down
        self._materialise()

    def press(self, *names: str) -> None:
        """Hold down the named keys (e.g. ``press("SHIFT", "A")``)."""
        for name in names:
            row, column = key_position(name)
            self.rows[row] |= 1 << column
        self._materialise()

    def release(self, *names: str) -> None:
        """Let go of the named keys."""
        for name in names:
            row, column = key_position(name)
            self.rows[row] &= ~(1 << column)
        self._materialise()

    def release_all(self) -> None:
        self.rows = [0] * ROWS
        self._materialise()

    def pressed(self) -> list[str]:
        """Names of the keys now held down, in matrix order."""
        return [LAYOUT[row][column]
                for row in range(ROWS) for column in range(8)
                if self.rows[row] & (1 << column)]

    def _materialise(self) -> None:
        page = bytes(matrix_byte(self.rows, low) for low in range(256))
        # A8-A9 are not decoded: 3900H-3BFFH mirror 3800H-38FFH.
        self._memory[KEYBOARD_START:KEYBOARD_END] = page * 4
