"""The text side of MACRO-80 style macros: finding a line's keyword, splitting
a call's arguments, and substituting parameters into a body line.

The rules are those of Microsoft's MACRO-80 manual (and zmac's M80 mode), as
the ZEX sources in ../shared/conformance/zex use them:

* ``name: MACRO p1,p2`` (or ``name MACRO p1,p2``) ... ``ENDM`` defines a
  macro; ``LOCAL a,b`` in the body makes ``a`` and ``b`` stand for names that
  are new in every expansion (``..0001``, ``..0002`` ...);
* a parameter is replaced wherever it stands as a whole word outside
  strings; ``&`` joins a parameter to the text around it (``lab1&pcond``,
  ``&flag``) and is dropped; inside a string only ``&name`` / ``name&`` are
  replaced;
* an argument in ``<`` ``>`` may hold commas (``<0edh,042h>``); the brackets
  are removed; a quoted string is one argument, commas and all.

The assembler proper (tools/assemble.py) decides when lines are collected,
expanded and assembled; nothing here knows about passes or values.
"""

from __future__ import annotations

import re

from tools.expressions import IDENT_CHARS, IDENT_START
from tools.expressions import is_af_quote as _is_af_quote
from tools.expressions import string_end, strip_comment

WORD = re.compile(r"[A-Za-z_?@.][A-Za-z0-9_?@.]*")

# Directives the line reader handles before the assembler sees a statement.
CONDITIONALS = {"IF", "IFE", "IFT", "IFF", "IF1", "IF2", "IFDEF", "IFNDEF", "IFB", "IFNB",
                "IFIDN", "IFDIF", "COND", "ELSE", "ENDIF", "ENDC"}
BLOCK_OPENERS = {"MACRO", "REPT", "IRP", "IRPC"}
SYMBOL_WORDS = {"EQU", "DEFL", "ASET"}
LINE_DIRECTIVES = CONDITIONALS | BLOCK_OPENERS | {"ENDM", "EXITM", "LOCAL", "ERROR", ".ERROR",
                                                  "INCLUDE", "MACLIB", ".PRINTX", ".COMMENT"}


class MacroError(Exception):
    """A malformed macro line; ``col`` is 0-based."""

    def __init__(self, col: int, message: str):
        super().__init__(message)
        self.col = col
        self.message = message


def _string_end(text: str, i: int) -> int:
    """Index after the string that starts at text[i] (the end of the text if
    it is not closed: the assembler reports that)."""
    end = string_end(text, i)
    return len(text) if end is None else end


def keyword(text: str) -> tuple[str | None, str | None, str, int]:
    """(label, operation, operand text, operand column) of a line, read only
    as far as the line reader needs: ``LAB: OP rest`` or ``NAME MACRO rest``.
    Names are upper-cased; either may be None."""
    code = strip_comment(text).rstrip()
    label = None
    i = 0
    m = WORD.match(code)
    if m and m.end() < len(code) and code[m.end()] == ":":
        label = m.group().upper()
        i = m.end() + 1
        if i < len(code) and code[i] == ":":  # M80 "name::" (public)
            i += 1
    while i < len(code) and code[i] in " \t":
        i += 1
    m = WORD.match(code, i)
    if not m:
        return label, None, code[i:], i
    op = m.group().upper()
    j = m.end()
    if label is None:
        k = j
        while k < len(code) and code[k] in " \t":
            k += 1
        m2 = WORD.match(code, k)
        following = m2.group().upper() if m2 and k > j else ""
        if following == "MACRO" and op not in LINE_DIRECTIVES:
            label, op, j = op, "MACRO", m2.end()
        elif following in SYMBOL_WORDS or code[k:k + 1] == "=":
            return op, None, "", j   # "ERROR EQU 5": a symbol, not the directive

    rest = code[j:]
    lead = len(rest) - len(rest.lstrip())
    return label, op, rest.strip(), j + lead


def split_arguments(text: str, col: int = 0) -> list[str]:
    """The arguments of a macro call, IRP list or IFIDN pair, brackets removed."""
    args: list[str] = []
    i, n = 0, len(text)
    if not text.strip():
        return args
    while True:
        while i < n and text[i] in " \t":
            i += 1
        piece = []
        if i < n and text[i] == "<":
            depth, j = 1, i + 1
            while j < n and depth:
                if text[j] in "'\"" and not _is_af_quote(text, j):
                    j = _string_end(text, j)
                    continue
                depth += {"<": 1, ">": -1}.get(text[j], 0)
                j += 1
            if depth:
                raise MacroError(col + i, "'<' without its '>'")
            piece.append(text[i + 1:j - 1])
            i = j
        start = i
        while i < n and text[i] != ",":
            if text[i] in "'\"" and not _is_af_quote(text, i):
                i = _string_end(text, i)
                continue
            i += 1
        tail = text[start:i]
        if piece and tail.strip():
            raise MacroError(col + start, f"unexpected {tail.strip()!r} after '<...>'")
        args.append(piece[0] if piece else tail.strip())
        if i >= n:
            return args
        i += 1  # the comma


def substitute(text: str, bindings: dict[str, str]) -> str:
    """``text`` with each parameter (upper-case keys) replaced by its
    argument, the joining ``&`` removed."""
    if not bindings:
        return text
    out: list[str] = []
    i, n = 0, len(text)
    quote = None
    while i < n:
        ch = text[i]
        if quote is not None:
            if ch == quote:
                if i + 1 < n and text[i + 1] == quote:
                    out.append(ch * 2)
                    i += 2
                    continue
                quote = None
                out.append(ch)
                i += 1
                continue
            if ch == "&" and i + 1 < n and text[i + 1] in IDENT_START:
                m = WORD.match(text, i + 1)
                if m and m.group().upper() in bindings:
                    out.append(bindings[m.group().upper()])
                    i = m.end()
                    if i < n and text[i] == "&":
                        i += 1
                    continue
            if ch in IDENT_START:
                m = WORD.match(text, i)
                if m and m.end() < n and text[m.end()] == "&" and m.group().upper() in bindings:
                    out.append(bindings[m.group().upper()])
                    i = m.end() + 1
                    continue
                if m:
                    out.append(m.group())
                    i = m.end()
                    continue
            out.append(ch)
            i += 1
            continue
        if ch == ";":
            out.append(text[i:])
            break
        if ch in "'\"" and not _is_af_quote(text, i):
            quote = ch
            out.append(ch)
            i += 1
            continue
        if ch in IDENT_CHARS:
            j = i
            while j < n and text[j] in IDENT_CHARS:
                j += 1
            word = text[i:j]
            if not ch.isdigit() and word.upper() in bindings:
                if out and out[-1] == "&":
                    out.pop()
                out.append(bindings[word.upper()])
                if j < n and text[j] == "&":
                    j += 1
            else:
                out.append(word)
            i = j
            continue
        out.append(ch)
        i += 1
    return "".join(out)


def parameter_names(text: str, col: int) -> list[str]:
    """The names of ``MACRO a,b`` / ``LOCAL a,b`` (upper-cased), checked."""
    names = []
    if not text.strip():
        return names
    pos = 0
    for raw in text.split(","):
        name = raw.strip()
        if not WORD.fullmatch(name):
            raise MacroError(col + pos, f"bad parameter name {name!r}")
        names.append(name.upper())
        pos += len(raw) + 1
    return names
