"""Value Change Dump (IEEE 1364 VCD) files: one writer for every VCD the tools make.

A :class:`Signal` is a name, a width, a kind (``wire``, ``reg`` or ``event``)
and its changes ``(tstate, value)`` in T-state order; :func:`write_vcd`
merges any number of them into one file, in nanoseconds of emulated time
(``$timescale 1 ns``; the T-state to ns conversion rounds once, from the
exact clock fraction).  What it guarantees, so GTKWave and PulseView open
every file it writes:

* ``#time`` lines strictly increase; changes at the same T-state share one;
* a signal's value at time 0 is in ``$dumpvars`` (changes at T-state 0 fold
  into it), so no change precedes the first ``#time``;
* an end time is written only when it lies after the last change (an end at
  or before it adds nothing: the file simply ends at its last change);
* a value that does not change is not written again (VCD records changes);
  events (``kind="event"``) are written every time: a marker, no value.

Values: an int (written in binary for width > 1), or None for a bus not
driven (``z``).  :func:`read_vcd` reads such a file back (tests use it).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Iterable

from emu.common.files import atomic_write


def tstate_to_ns(tstate: int, clock_hz: Fraction) -> int:
    """Nanoseconds of emulated time at ``tstate``, rounded once (exact clock)."""
    return round(Fraction(tstate) * 1_000_000_000 / Fraction(clock_hz))


def identifier(index: int) -> str:
    """VCD identifier codes: printable ASCII 33..126, base-94 digits."""
    chars = []
    index += 1
    while index:
        index, digit = divmod(index - 1, 94)
        chars.append(chr(33 + digit))
    return "".join(chars)


@dataclass
class Signal:
    """One VCD variable and its changes, in T-state order."""

    name: str
    width: int = 1
    kind: str = "wire"                 # wire | reg | event
    initial: int | None = 0            # value at time 0 (ignored for events)
    changes: list = field(default_factory=list)   # (tstate, value)
    scope: str = ""                    # sub-scope name, "" for the top

    def value_text(self, value, ident: str) -> str:
        if self.kind == "event":
            return "1" + ident
        if self.width == 1:
            return ("z" if value is None else str(value & 1)) + ident
        if value is None:
            return "bz " + ident
        return f"b{value:b} {ident}"


def write_vcd(path, signals: Iterable[Signal], clock_hz, *, top: str = "minimover5",
              version: str = "MiniMover-5 emulator", end_tstate: int | None = None,
              comment: str = "") -> None:
    """Write ``signals`` as one VCD file at ``path`` (whole, or not at all)."""
    signals = list(signals)
    clock_hz = Fraction(clock_hz)
    idents = [identifier(k) for k in range(len(signals))]
    # values at time 0: the initial values, overridden by changes at T-state 0
    now_values = [s.initial for s in signals]
    for k, s in enumerate(signals):
        for tstate, value in s.changes:
            if tstate_to_ns(tstate, clock_hz) > 0:
                break
            if s.kind != "event":
                now_values[k] = value

    def stream(k, changes):
        for t, v in changes:
            yield t, k, v

    def merged():
        return heapq.merge(*(stream(k, s.changes) for k, s in enumerate(signals)))

    def fill(f):
        f.write(f"$version {version} $end\n")
        f.write(f"$comment times are nanoseconds of emulated time from T-state 0; "
                f"1 T-state = {clock_hz.denominator}/{clock_hz.numerator} s"
                f"{'; ' + comment if comment else ''} $end\n")
        f.write("$timescale 1 ns $end\n")
        f.write(f"$scope module {top} $end\n")
        scope = ""
        for s, ident in zip(signals, idents):
            if s.scope != scope:
                if scope:
                    f.write("$upscope $end\n")
                if s.scope:
                    f.write(f"$scope module {s.scope} $end\n")
                scope = s.scope
            f.write(f"$var {s.kind} {s.width} {ident} {s.name} $end\n")
        if scope:
            f.write("$upscope $end\n")
        f.write("$upscope $end\n$enddefinitions $end\n")
        f.write("#0\n$dumpvars\n")
        for s, ident, value in zip(signals, idents, now_values):
            if s.kind != "event":
                f.write(s.value_text(value, ident) + "\n")
        f.write("$end\n")
        last = 0           # the last #time written
        seen = 0           # the latest time of any change so far
        current = list(now_values)
        lines: list[str] = []
        for tstate, k, value in merged():
            ns = tstate_to_ns(tstate, clock_hz)
            if ns < seen:
                raise ValueError(f"{signals[k].name}: changes are not in T-state order")
            seen = ns
            s = signals[k]
            if s.kind != "event":
                if value == current[k]:
                    continue
                current[k] = value
            if ns == 0:
                continue            # folded into $dumpvars (a marker at 0 has no time)
            if ns != last:
                if lines:
                    f.write("\n".join(lines) + "\n")
                    lines = []
                f.write(f"#{ns}\n")
                last = ns
            lines.append(s.value_text(value, idents[k]))
        if lines:
            f.write("\n".join(lines) + "\n")
        if end_tstate is not None:
            end_ns = tstate_to_ns(end_tstate, clock_hz)
            if end_ns > last:
                f.write(f"#{end_ns}\n")

    atomic_write(path, fill)


def read_vcd(path) -> dict:
    """Parse a VCD (as :func:`write_vcd` writes them).

    Returns {"timescale": str, "signals": {name: [(time, value), ...]},
    "widths": {name: width}, "kinds": {name: kind}, "times": [every #time]};
    a signal's first entry is its ``$dumpvars`` value at time 0; a value is an
    int, -1 for x/z, and 1 for an event.  Names in a sub-scope are
    ``scope.name``.  Raises ValueError on malformed structure (no
    $enddefinitions, non-increasing times, unknown identifiers).
    """
    with open(path, encoding="utf-8") as f:
        tokens = f.read().split()
    i = 0
    timescale = None
    ids: dict[str, str] = {}
    widths: dict[str, int] = {}
    kinds: dict[str, str] = {}
    scopes: list[str] = []
    while True:
        if i >= len(tokens):
            raise ValueError(f"{path}: no $enddefinitions")
        tok = tokens[i]
        if tok == "$enddefinitions":
            if tokens[i + 1] != "$end":
                raise ValueError(f"{path}: $enddefinitions without $end")
            i += 2
            break
        if tok in ("$version", "$comment", "$date", "$timescale"):
            j = tokens.index("$end", i)
            if tok == "$timescale":
                timescale = " ".join(tokens[i + 1:j])
            i = j + 1
        elif tok == "$scope":
            if tokens[i + 3] != "$end":
                raise ValueError(f"{path}: bad $scope")
            scopes.append(tokens[i + 2])
            i += 4
        elif tok == "$upscope":
            if not scopes:
                raise ValueError(f"{path}: unbalanced $scope/$upscope")
            scopes.pop()
            i += 2
        elif tok == "$var":
            kind, width, ident, name, end = tokens[i + 1:i + 6]
            if end != "$end" or not width.isdigit():
                raise ValueError(f"{path}: unsupported $var {tokens[i:i + 6]}")
            full = ".".join(scopes[1:] + [name])
            ids[ident] = full
            widths[full] = int(width)
            kinds[full] = kind
            i += 6
        else:
            raise ValueError(f"{path}: unexpected {tok!r} in the header")
    if scopes:
        raise ValueError(f"{path}: unbalanced $scope/$upscope")
    signals: dict[str, list[tuple[int, int]]] = {name: [] for name in ids.values()}
    times: list[int] = []
    now = None
    while i < len(tokens):
        tok = tokens[i]
        i += 1
        if tok.startswith("#"):
            t = int(tok[1:])
            if now is not None and t <= now:
                raise ValueError(f"{path}: time #{t} does not increase")
            now = t
            times.append(t)
            continue
        if tok in ("$dumpvars", "$end"):
            continue
        if tok[0] in "bB":
            bits, ident = tok[1:], tokens[i]
            i += 1
            value = -1 if any(ch not in "01" for ch in bits) else int(bits, 2)
        elif tok[0] in "01xXzZ":
            bits, ident = tok[0], tok[1:]
            value = int(bits) if bits in "01" else -1
        else:
            raise ValueError(f"{path}: unexpected {tok!r}")
        if now is None:
            raise ValueError(f"{path}: value change before the first #time")
        if ident not in ids:
            raise ValueError(f"{path}: unknown identifier {ident!r}")
        signals[ids[ident]].append((now, value))
    return {"timescale": timescale, "signals": signals, "widths": widths, "kinds": kinds,
            "times": times}
