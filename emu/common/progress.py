"""A progress line on stderr for long work (conformance suites, CP/M runs,
timing sweeps), shown only when stderr is a terminal and the user did not ask
for ``--quiet``.

Why our own and not tqdm or rich: both would do it, but either would be the
project's second runtime dependency for one line of text, and what we count
is not an iterable but emulated T-states or finished measurements reported
from inside a run loop.  This is one class: ``update(done)`` redraws
``label: done/total (pct%)`` at most ten times a second, ``close()`` wipes the
line so the command's own output starts on a clean line.

The redraw throttle reads the wall clock; that is the display's business only,
never the emulation's (emulated time is T-states).
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

#: Seconds between redraws.
REDRAW_SECONDS = 0.1


def wanted(stream: TextIO | None = None, quiet: bool = False) -> bool:
    """True when a progress line belongs on ``stream`` (default stderr)."""
    stream = sys.stderr if stream is None else stream
    if quiet:
        return False
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def _count(value: float) -> str:
    """1234567 -> '1.23e6' for big counts, plain digits for small ones."""
    return f"{value:.3g}" if value >= 1e5 else f"{int(value)}"


class Progress:
    """``with Progress("ZEXDOC", total, unit=" T") as p: ... p.update(done)``."""

    def __init__(self, label: str, total: float, *, unit: str = "",
                 stream: TextIO | None = None, quiet: bool = False,
                 enabled: bool | None = None) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = wanted(self.stream, quiet) if enabled is None else enabled
        self.label = label
        self.total = total
        self.unit = unit
        self._last_draw = None
        self._width = 0

    def update(self, done: float, note: str = "") -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if self._last_draw is not None and now - self._last_draw < REDRAW_SECONDS \
                and done < self.total:
            return
        self._last_draw = now
        pct = f" ({100.0 * done / self.total:.0f}%)" if self.total else ""
        text = (f"{self.label}: {_count(done)}/{_count(self.total)}{self.unit}{pct}"
                + (f" {note}" if note else ""))
        self._write("\r" + text + " " * max(0, self._width - len(text)))
        self._width = len(text)

    def close(self) -> None:
        if self.enabled and self._width:
            self._write("\r" + " " * self._width + "\r")
            self._width = 0

    def _write(self, text: str) -> None:
        try:
            self.stream.write(text)
            self.stream.flush()
        except (OSError, ValueError):
            self.enabled = False

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
