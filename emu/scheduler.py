"""A T-state event scheduler: the machine's only notion of "when".

Events are kept in a heap keyed on their absolute T-state.  The machine runs
the CPU with ``cpu.run(until=scheduler.next_tstate())`` and then fires every
event that is due; the CPU never stops mid-instruction, so an event is seen
at the first instruction boundary at or after its T-state.  A periodic event
is rescheduled from its *scheduled* T-state (not from the boundary where it
was seen), so it never drifts.  Ties fire in the order they were scheduled,
which keeps runs deterministic.
"""

from __future__ import annotations

import heapq
import itertools
from typing import Callable

EventCallback = Callable[[int], None]


class EventScheduler:
    """Events at absolute T-states; ``callback(tstate)`` gets the scheduled T-state."""

    def __init__(self) -> None:
        self._heap: list[tuple[int, int, str, EventCallback, int | None]] = []
        self._order = itertools.count()

    def schedule(self, tstate: int, name: str, callback: EventCallback,
                 period: int | None = None) -> None:
        """Fire ``callback`` at ``tstate`` (and every ``period`` T-states after, if given)."""
        if period is not None and period <= 0:
            raise ValueError(f"event {name!r}: period must be positive, got {period}")
        heapq.heappush(self._heap, (tstate, next(self._order), name, callback, period))

    def cancel(self, name: str) -> None:
        """Drop every pending event called ``name``."""
        self._heap = [entry for entry in self._heap if entry[2] != name]
        heapq.heapify(self._heap)

    def next_tstate(self) -> int | None:
        """The T-state of the earliest pending event, or None."""
        return self._heap[0][0] if self._heap else None

    def pending(self) -> list[tuple[int, str]]:
        """(tstate, name) of the pending events, earliest first."""
        return [(entry[0], entry[2]) for entry in sorted(self._heap)]

    def fire_due(self, now: int) -> int:
        """Fire, in order, every event scheduled at or before ``now``; returns how many fired."""
        fired = 0
        while self._heap and self._heap[0][0] <= now:
            tstate, _, name, callback, period = heapq.heappop(self._heap)
            if period is not None:
                heapq.heappush(self._heap, (tstate + period, next(self._order), name, callback, period))
            callback(tstate)
            fired += 1
        return fired
