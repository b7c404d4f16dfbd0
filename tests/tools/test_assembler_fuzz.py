"""Fuzz: random and mutated source only ever gives a Program or one UserError line."""

from __future__ import annotations

import re

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import asm
from emu.common.errors import UserError
from tools.assemble import Program, assemble_source

DRIVER_LINES = asm.source_path().read_text(encoding="utf-8").splitlines()[:163]
ALPHABET = "ABCDEHLIXYZNPMRFSTJOUQWK0123456789 ,()+-*/'\"$;:=\t.#?@_&|^~<>%\\x"
TOKENS = ["LD", "JR", "DJNZ", "EQU", "DEFB", "DEFS", "DEFW", "ORG", "END", "REL", "DATA",
          "(IX+", "(IY-", ")", "(C)", "AF'", "A", "HL", "(HL)", ",", "$", "0FFH", "'", '"',
          "SET", "BIT", "IM", "RST", "38H", "-", "+", "*", "MOD", "SHL", "(", "ENTRY", "DEFL",
          "  ", "\t", ":", ";", "PORT", "MAX", "ST1", "65536", "-129", "0B", "$C8", "0x"]
MESSAGE = re.compile(r"^[^\n]+:\d+:\d+: [^\n]+$")


def _check(source: str):
    try:
        result = assemble_source(source, filename="fuzz.asm")
    except UserError as exc:
        lines = str(exc).split("\n")
        if len(lines) > 1:  # every error of the source, then the count
            assert lines[-1] == f"{len(lines) - 1} errors", repr(exc)
            lines = lines[:-1]
        for line in lines:
            assert MESSAGE.match(line), f"not a FILE:LINE:COL message: {line!r} in {exc!r}"
        return
    assert isinstance(result, Program)
    assert isinstance(result.code, bytes)
    result.listing_text()
    if result.data_size == 0 or result.data_org >= result.org:
        result.flat_image()


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.text(alphabet=ALPHABET, max_size=40), max_size=6))
def test_random_lines(lines):
    _check("\n".join(lines))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.lists(st.sampled_from(TOKENS), max_size=8).map("".join), max_size=6))
def test_random_token_lines(lines):
    _check("\n".join(" " + line for line in lines))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, len(DRIVER_LINES) - 1), st.data())
def test_mutated_driver(index, data):
    lines = list(DRIVER_LINES)
    line = lines[index]
    for _ in range(data.draw(st.integers(1, 3))):
        pos = data.draw(st.integers(0, len(line)))
        action = data.draw(st.sampled_from(["insert", "delete", "replace"]))
        char = data.draw(st.sampled_from(ALPHABET))
        if action == "insert":
            line = line[:pos] + char + line[pos:]
        elif action == "delete":
            line = line[:pos] + line[pos + 1:]
        else:
            line = line[:pos] + char + line[pos + 1:]
    lines[index] = line
    _check("\n".join(lines))


def test_deep_nesting_is_an_error_not_a_crash():
    _check(" LD A," + "(" * 3000 + "1" + ")" * 3000)
    _check(" LD A," + "-" * 3000 + "1")
    _check(" DEFB " + "9" * 5000)
