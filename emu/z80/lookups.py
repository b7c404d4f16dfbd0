"""16-bit wraps and words as table lookups: the tables and their names, kept
once for the handlers (emu/z80/handlers.py, the WRAP and WORD macros) and
for a compiled block (emu/z80/ir.py, lookup_forms).

``x + n mod 10000h`` is ``PLUSn[x]`` (``MINUSn[x]`` for x - n), an item of
a tuple of the 65,536 words rotated by n; ``hi << 8 | lo`` is
``WORDS[hi][lo]``, 256 rows of 256 words.  Why: an item of these tuples is
an int made once, where ``(pc + 1) & 0xFFFF`` or ``h << 8 | l`` makes new
int objects (CPython keeps only -5..256), and every instruction moves PC.
On ZEXDOC's first 2 M T-states the closure engine runs 1.26x as fast with
the wraps alone (docs/z80-core.md, "Wraps and words as lookups").
"""

from __future__ import annotations

_ALL = tuple(range(0x10000))

#: Wrap table name -> the words rotated: PLUSn[x] == (x + n) & 0xFFFF.
WRAP_TABLES: dict[str, tuple] = {
    **{f"PLUS{n}": _ALL[n:] + _ALL[:n] for n in (1, 2, 3, 4)},
    **{f"MINUS{n}": _ALL[-n:] + _ALL[:-n] for n in (1, 2)},
}
#: The words by their bytes: WORDS[hi][lo] == hi << 8 | lo.
WORDS: tuple = tuple(_ALL[high << 8:(high + 1) << 8] for high in range(256))
#: WORDS's name where generated code reads it.
WORDS_NAME = "WORDS"
#: Every table by the name generated code reads it by (for a namespace).
TABLES: dict[str, tuple] = {**WRAP_TABLES, WORDS_NAME: WORDS}


def wrap_name(sign: str, n: int) -> str:
    """The name of the table for ``x + n`` (``sign`` "+") or ``x - n``
    ("-"), whether or not WRAP_TABLES holds it."""
    return f"{'PLUS' if sign == '+' else 'MINUS'}{n}"
