"""Assembler expressions: numbers, symbols, ``$``, operators, relocation.

A value is an :class:`Value`: an integer plus the segment it is relative to
(ABSOLUTE, CODE or DATA -- M80's absolute, code-relative ``'`` and
data-relative ``"`` modes, reference notes section 4) and whether it is known
yet (a forward reference in pass 1 is not).

Relocation follows the M80 rules: a relocatable value plus or minus an
absolute one stays relocatable; the difference of two values in the same
segment is absolute; anything else involving a relocatable value is an error.

Syntax: decimal ``200``, hex ``0C8H`` / ``$C8`` / ``0xC8``, binary ``1010B``
/ ``0b1010``, octal ``17O`` / ``17Q``, characters ``'A'`` (``''`` inside is
one quote); ``$`` alone is the location counter; operators, from loosest to
tightest: ``OR XOR | ^``, ``AND &``, the comparisons ``EQ NE LT LE GT GE``,
``SHL SHR << >>``, ``+ -``, ``* / MOD %``, then unary ``- + NOT ~ HIGH LOW``
and parentheses.  (M80 binds ``SHL``/``SHR`` as tightly as ``*``; here, as in
C and zmac, ``1 SHL 2+1`` is ``1 SHL 3``: write the parentheses.)

M80's 16-bit arithmetic where it shows: ``/``, ``MOD`` and ``SHR`` work on
the 16-bit unsigned values of their operands, so ``(NOT 0) SHR 8`` is 00FFH
and ``(-7) MOD 2`` is 1, as M80 and pasmo give them; and as in M80 a leading
minus negates the whole term after it, so ``-7/2`` is ``-(7/2)`` = -3 while
``(-7)/2`` is 0FFF9H/2 = 7FFCH.  The
comparisons also compare 16-bit unsigned values and give 0FFFFH (-1) for
true and 0 for false (M80); ``NUL`` is true when nothing follows it (``IF
NUL arg`` in a macro).  Digits are ASCII only (emu/common/numbers.py).
"""

from __future__ import annotations

from dataclasses import dataclass

from emu.common.numbers import parse_int

ABSOLUTE, CODE, DATA = 0, 1, 2
SEGMENT_MARK = {ABSOLUTE: " ", CODE: "'", DATA: '"'}
SEGMENT_NAME = {ABSOLUTE: "absolute", CODE: "code-relative", DATA: "data-relative"}

IDENT_START = set("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_?@.")
IDENT_CHARS = IDENT_START | set("0123456789")
HEX_DIGITS = set("0123456789ABCDEFabcdef")
ASCII_DIGITS = set("0123456789")
ALNUM = IDENT_CHARS - set("_?@.")

COMPARISONS = {"EQ", "NE", "LT", "LE", "GT", "GE"}
WORD_OPERATORS = {"MOD", "AND", "OR", "XOR", "SHL", "SHR", "NOT", "HIGH", "LOW"} | COMPARISONS
BINARY_LEVELS = (
    {"OR", "XOR", "|", "^"},
    {"AND", "&"},
    COMPARISONS,
    {"SHL", "SHR", "<<", ">>"},
    {"+", "-"},
    {"*", "/", "MOD", "%"},
)
UNARY = {"-", "+", "NOT", "~", "HIGH", "LOW"}
ADDITIVE = BINARY_LEVELS.index({"+", "-"})


class ExprError(Exception):
    """A bad expression; ``col`` is the 0-based column in the source line."""

    def __init__(self, col: int, message: str):
        super().__init__(message)
        self.col = col
        self.message = message


@dataclass(frozen=True)
class Value:
    value: int
    segment: int = ABSOLUTE
    known: bool = True


UNKNOWN = Value(0, ABSOLUTE, False)


@dataclass(frozen=True)
class Token:
    kind: str   # "num", "name", "op", "(", ")", "$", "end"
    text: str
    col: int
    value: int = 0


def is_af_quote(text: str, i: int) -> bool:
    """Is the quote at text[i] the prime of AF' (EX AF,AF'), not a string?"""
    return (i >= 2 and text[i - 2:i].upper() == "AF"
            and (i == 2 or text[i - 3] not in IDENT_CHARS))


def string_end(text: str, i: int) -> int | None:
    """Index after the string that starts at text[i] (a doubled quote inside
    is one quote), or None if the line ends before the string does."""
    quote = text[i]
    j = i + 1
    while j < len(text):
        if text[j] == quote:
            if j + 1 < len(text) and text[j + 1] == quote:
                j += 2
                continue
            return j + 1
        j += 1
    return None


def strip_comment(text: str, unterminated=None) -> str:
    """The line without its comment (from the first ``;`` outside a string).

    A string left open runs to the end of the line; ``unterminated(i)`` is
    called first with its column when given (the assembler raises there, the
    macro reader lets the assembler report it later)."""
    # Nothing before the first ';' or quote can end the line: start there.
    i = min((at for at in (text.find(";"), text.find("'"), text.find('"')) if at >= 0),
            default=len(text))
    while i < len(text):
        ch = text[i]
        if ch == ";":
            return text[:i]
        if ch in "'\"" and not is_af_quote(text, i):
            end = string_end(text, i)
            if end is None:
                if unterminated is not None:
                    unterminated(i)
                return text
            i = end
            continue
        i += 1
    return text


def parse_number(text: str, col: int) -> int:
    """One numeric literal (the token text), or ExprError (emu.common.numbers.parse_int)."""
    try:
        return parse_int(text)
    except ValueError as exc:
        if "too long" in str(exc):
            raise ExprError(col, f"bad number: {exc}") from None
        raise ExprError(col, f"bad number '{text}'") from None


def tokenize(text: str, base_col: int = 0) -> list[Token]:
    tokens: list[Token] = []
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        col = base_col + i
        if ch in " \t":
            i += 1
            continue
        if ch in ASCII_DIGITS:
            j = i
            while j < n and text[j] in ALNUM:
                j += 1
            tokens.append(Token("num", text[i:j], col, parse_number(text[i:j], col)))
            i = j
            continue
        if ch == "$":
            j = i + 1
            while j < n and text[j] in HEX_DIGITS:
                j += 1
            if j > i + 1 and not (j < n and text[j] in IDENT_CHARS):
                tokens.append(Token("num", text[i:j], col, parse_number(text[i:j], col)))
            else:
                j = i + 1
                tokens.append(Token("$", "$", col))
            i = j
            continue
        if ch in IDENT_START:
            j = i
            while j < n and text[j] in IDENT_CHARS:
                j += 1
            word = text[i:j].upper()
            if word == "NUL":  # M80: true when the rest of the operand is empty
                empty = not text[j:].strip()
                tokens.append(Token("num", word, col, -1 if empty else 0))
                break
            kind = "op" if word in WORD_OPERATORS else "name"
            tokens.append(Token(kind, word, col))
            i = j
            continue
        if ch in "'\"":
            j = i + 1
            chars = []
            while True:
                if j >= n:
                    raise ExprError(col, "unterminated character constant")
                if text[j] == ch:
                    if j + 1 < n and text[j + 1] == ch:
                        chars.append(ch)
                        j += 2
                        continue
                    break
                chars.append(text[j])
                j += 1
            if not 1 <= len(chars) <= 2:
                raise ExprError(col, "a character constant holds one or two characters")
            value = 0
            for c in chars:
                if ord(c) > 255:
                    raise ExprError(col, f"character {c!r} is not 8-bit")
                value = value << 8 | ord(c)
            tokens.append(Token("num", text[i:j + 1], col, value))
            i = j + 1
            continue
        if text.startswith(("<<", ">>"), i):
            tokens.append(Token("op", text[i:i + 2], col))
            i += 2
            continue
        if ch in "+-*/%&|^~":
            tokens.append(Token("op", ch, col))
            i += 1
            continue
        if ch in "()":
            tokens.append(Token(ch, ch, col))
            i += 1
            continue
        raise ExprError(col, f"unexpected character {ch!r} in expression")
    tokens.append(Token("end", "", base_col + n))
    return tokens


class Evaluator:
    """Recursive-descent evaluation of one expression.

    ``lookup(name) -> Value | None`` resolves symbols (None = undefined);
    ``location`` is the Value of ``$``; ``final`` says whether an undefined
    symbol is an error (pass 2) or an unknown value (pass 1).
    """

    def __init__(self, lookup, location: Value, final: bool):
        self.lookup = lookup
        self.location = location
        self.final = final

    def evaluate(self, text: str, base_col: int = 0) -> Value:
        if not text.strip():
            raise ExprError(base_col, "missing expression")
        self.tokens = tokenize(text, base_col)
        self.pos = 0
        value = self._binary(0)
        tok = self.tokens[self.pos]
        if tok.kind != "end":
            raise ExprError(tok.col, f"unexpected '{tok.text}' in expression")
        return value

    def _next(self) -> Token:
        tok = self.tokens[self.pos]
        self.pos += 1
        return tok

    def _binary(self, level: int) -> Value:
        if level == len(BINARY_LEVELS):
            return self._unary()
        left = self._signed_term() if level == ADDITIVE else self._binary(level + 1)
        while True:
            tok = self.tokens[self.pos]
            if tok.kind == "op" and tok.text in BINARY_LEVELS[level]:
                self.pos += 1
                right = self._signed_term() if level == ADDITIVE else self._binary(level + 1)
                left = self._apply(tok, left, right)
            else:
                return left

    def _signed_term(self) -> Value:
        """M80: a leading minus negates the whole multiplicative term after
        it, so ``-7/2`` is ``-(7/2)`` = -3 while ``(-7)/2`` divides 0FFF9H."""
        tok = self.tokens[self.pos]
        if tok.kind == "op" and tok.text in ("-", "+"):
            self.pos += 1
            operand = self._signed_term()
            if tok.text == "+":
                return operand
            self._require_absolute(tok, operand)
            return Value(-operand.value, ABSOLUTE, operand.known)
        return self._binary(ADDITIVE + 1)

    def _unary(self) -> Value:
        tok = self.tokens[self.pos]
        if tok.kind == "op" and tok.text in UNARY:
            self.pos += 1
            operand = self._unary()
            if tok.text == "+":
                return operand
            self._require_absolute(tok, operand)
            v = operand.value
            result = {"-": -v, "NOT": ~v, "~": ~v, "HIGH": (v >> 8) & 0xFF,
                      "LOW": v & 0xFF}[tok.text]
            return Value(result, ABSOLUTE, operand.known)
        return self._primary()

    def _primary(self) -> Value:
        tok = self._next()
        if tok.kind == "num":
            return Value(tok.value)
        if tok.kind == "$":
            return self.location
        if tok.kind == "name":
            value = self.lookup(tok.text)
            if value is None:
                if self.final:
                    raise ExprError(tok.col, f"undefined symbol {tok.text}")
                return UNKNOWN
            return value
        if tok.kind == "(":
            value = self._binary(0)
            close = self._next()
            if close.kind != ")":
                raise ExprError(close.col, "missing ')'")
            return value
        if tok.kind == "end":
            raise ExprError(tok.col, "expression ends too early")
        raise ExprError(tok.col, f"unexpected '{tok.text}' in expression")

    @staticmethod
    def _require_absolute(tok: Token, *values: Value) -> None:
        for v in values:
            if v.known and v.segment != ABSOLUTE:
                raise ExprError(tok.col, f"operator {tok.text} needs absolute values, "
                                         f"not a {SEGMENT_NAME[v.segment]} one")

    def _apply(self, tok: Token, a: Value, b: Value) -> Value:
        known = a.known and b.known
        op = tok.text
        if op == "+":
            if known and a.segment != ABSOLUTE and b.segment != ABSOLUTE:
                raise ExprError(tok.col, "cannot add two relocatable values")
            seg = a.segment if a.segment != ABSOLUTE else b.segment
            return Value(a.value + b.value, seg, known)
        if op == "-":
            if known and b.segment != ABSOLUTE:
                if a.segment != b.segment:
                    raise ExprError(tok.col, f"cannot subtract a {SEGMENT_NAME[b.segment]} "
                                             f"value from a {SEGMENT_NAME[a.segment]} one")
                return Value(a.value - b.value, ABSOLUTE, known)
            return Value(a.value - b.value, a.segment, known)
        if op in COMPARISONS:
            # absolute values, or two addresses in the same segment (like "-")
            if known and a.segment != b.segment:
                raise ExprError(tok.col, f"cannot compare a {SEGMENT_NAME[a.segment]} value "
                                         f"with a {SEGMENT_NAME[b.segment]} one")
            x, y = a.value & 0xFFFF, b.value & 0xFFFF
            truth = {"EQ": x == y, "NE": x != y, "LT": x < y, "LE": x <= y,
                     "GT": x > y, "GE": x >= y}[op]
            return Value(-1 if truth else 0, ABSOLUTE, known)
        self._require_absolute(tok, a, b)
        x, y = a.value, b.value
        if op in ("/", "MOD", "%"):
            x, y = x & 0xFFFF, y & 0xFFFF  # M80: 16-bit unsigned
            if y == 0:
                if not known:
                    return Value(0, ABSOLUTE, False)
                raise ExprError(tok.col, "division by zero")
            return Value(x // y if op == "/" else x % y, ABSOLUTE, known)
        if op in ("SHL", "<<", "SHR", ">>"):
            if y < 0 or y > 64:
                if not known:
                    return Value(0, ABSOLUTE, False)
                raise ExprError(tok.col, f"shift count {y} out of range 0..64")
            if op in ("SHL", "<<"):
                return Value(x << y, ABSOLUTE, known)
            return Value((x & 0xFFFF) >> y, ABSOLUTE, known)  # M80: 16-bit unsigned
        result = {"*": lambda: x * y, "AND": lambda: x & y, "&": lambda: x & y,
                  "OR": lambda: x | y, "|": lambda: x | y,
                  "XOR": lambda: x ^ y, "^": lambda: x ^ y}[op]()
        if abs(result) > 1 << 64:
            raise ExprError(tok.col, "value too large")
        return Value(result, ABSOLUTE, known)
