"""The Z-80's bus pins as VCD signals, from the cycle-level engine.

:class:`BusRecorder` is a sink for :meth:`emu.z80.cycles.CycleEngine.run`
(or called with each step's ``(start, states)``): it turns the per-T-state
bus states into value changes of

* ``A0`` .. ``A15`` and ``D0`` .. ``D7``, one wire per pin (PulseView's VCD
  import reads one-bit signals), and the same as the vectors ``A`` (16 bits)
  and ``D`` (8 bits) for GTKWave; ``D`` is ``z`` where the data bus is not
  driven;
* the strobes at their electrical levels (active low, so 0 = asserted):
  ``nM1``, ``nMREQ``, ``nIORQ``, ``nRD``, ``nWR``, ``nRFSH``.

Timing is that of the engine: one sample per T-state, the SingleStepTests
"simplified" strobes (emu/z80/cycles.py): /MREQ with /RD or /WR for one
T-state, /IORQ in T3 of an I/O cycle, /M1 in T1-T2 of an opcode fetch,
/RFSH in T3-T4 with MREQ then (the refresh /MREQ is shown as asserted here,
as it is on the pin).  ``signals()`` gives them as emu/common/vcd.py ``Signal``s,
to write alone (:func:`write_bus_vcd`) or beside other signals (the arm's
latches: ``mm5 step --vcd F --bus``).
"""

from __future__ import annotations

from emu.common.vcd import Signal, write_vcd
import numpy as np

STROBES = ("nM1", "nMREQ", "nIORQ", "nRD", "nWR", "nRFSH")


class BusRecorder:
    """Collects the bus states of the steps it is given (a CycleEngine sink);
    :meth:`signals` turns them into value changes (numpy, at the end)."""

    def __init__(self, scope: str = "z80") -> None:
        self.scope = scope
        self._segments: list = []      # [start, states list], contiguous steps joined
        self.first = None              # T-state of the first recorded state
        self.last = None               # T-state after the last recorded state

    def __call__(self, start: int, states) -> None:
        if self.first is None:
            self.first = start
        if self._segments and self.last == start:
            self._segments[-1][1].extend(states)
        else:
            self._segments.append([start, list(states)])
        self.last = start + len(states)

    def signals(self) -> list:

        scope = self.scope
        address = [Signal(f"A{k}", scope=scope) for k in range(16)]
        data = [Signal(f"D{k}", scope=scope, initial=None) for k in range(8)]
        a_vector = Signal("A", width=16, kind="reg", scope=scope)
        d_vector = Signal("D", width=8, kind="reg", initial=None, scope=scope)
        strobes = [Signal(name, scope=scope, initial=1) for name in STROBES]
        if not self._segments:
            return address + data + [a_vector, d_vector] + strobes
        t = np.concatenate([np.arange(start, start + len(states), dtype=np.int64)
                            for start, states in self._segments])
        rows = [row for _start, states in self._segments for row in states]
        addr = np.fromiter((r[0] for r in rows), dtype=np.int64, count=len(rows))
        dat = np.fromiter((-1 if r[1] is None else r[1] for r in rows), dtype=np.int64,
                          count=len(rows))
        pins = np.frombuffer("".join(r[2] for r in rows).encode("ascii"),
                             dtype=np.uint8).reshape(len(rows), 6)
        rfsh = pins[:, 5] == ord("f")
        levels = [pins[:, 4] != ord("1"),                        # nM1
                  ~((pins[:, 2] == ord("m")) | rfsh),            # nMREQ (refresh too)
                  pins[:, 3] != ord("i"),                        # nIORQ
                  pins[:, 0] != ord("r"),                        # nRD
                  pins[:, 1] != ord("w"),                        # nWR
                  ~rfsh]                                         # nRFSH

        def changes(values, initial):
            values = np.asarray(values, dtype=np.int64)
            before = np.concatenate(([initial], values[:-1]))
            idx = np.flatnonzero(values != before)
            return list(zip(t[idx].tolist(), values[idx].tolist()))

        for k in range(16):
            address[k].changes = changes((addr >> k) & 1, 0)
        a_vector.changes = changes(addr, 0)
        for k in range(8):
            bits = np.where(dat < 0, -1, (dat >> k) & 1)
            data[k].changes = [(when, None if v < 0 else v) for when, v in changes(bits, -1)]
        d_vector.changes = [(when, None if v < 0 else v) for when, v in changes(dat, -1)]
        for k, level in enumerate(levels):
            strobes[k].changes = changes(level.astype(np.int64), 1)
        return address + data + [a_vector, d_vector] + strobes


def write_bus_vcd(path, recorder: BusRecorder, clock_hz, end_tstate: int | None = None) -> None:
    """The bus pins alone as one VCD (``mm5 run/trace --vcd``)."""
    write_vcd(path, recorder.signals(), clock_hz, version="MiniMover-5 emulator Z-80 bus (emu.z80.cycles)",
              end_tstate=recorder.last if end_tstate is None else end_tstate,
              comment="one sample per T-state; strobes active low (SingleStepTests simplified timing)")
