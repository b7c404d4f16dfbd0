"""The record of an arm run: step events, latch writes, and their exports.

Exports (all written whole or not at all: a temporary file in the target's
folder, then ``os.replace``):

* CSV and .npz of the step events (one row per event, joint state after it);
* a VCD of the six motor latches -- 24 one-bit winding wires, six 4-bit
  latch vectors and a step marker per motor, in nanoseconds of emulated time
  -- for GTKWave / PulseView (written by emu/common/vcd.py).

:func:`read_events_csv` and :func:`read_vcd` read the files back (tests and
tools use them; they are deliberately small, not general parsers).
"""

from __future__ import annotations

import csv
from fractions import Fraction
from typing import Iterable, Sequence

import numpy as np

from emu.common.files import atomic_write
from emu.common.vcd import Signal
from emu.common.vcd import read_vcd as read
from emu.common.vcd import write_vcd as write
from peripherals.minimover import MOTOR_IDENTIFIERS

#: The motors as identifiers (CSV columns, VCD wires): peripherals/minimover.py.


# One row per step event.  ``pattern`` is the winding mask the write set;
# ``requested`` the signed half-steps from the rotor's state to it (4 = the
# opposite state, indeterminate); ``moved`` the half-steps the rotor made.
EVENT_DTYPE = np.dtype([
    ("tstate", np.int64),
    ("seconds", np.float64),
    ("motor", np.int8),
    ("direction", np.int8),          # sign of requested; 0 when indeterminate
    ("previous_pattern", np.uint8),
    ("pattern", np.uint8),
    ("requested", np.int8),
    ("moved", np.int8),
    ("slipped", np.bool_),
    ("stalled", np.bool_),
    ("indeterminate", np.bool_),
    ("manual", np.bool_),            # back-driven by hand while free
    # joint state after the event
    ("pos_base", np.int32), ("pos_shoulder", np.int32), ("pos_elbow", np.int32),
    ("pos_wrist_right", np.int32), ("pos_wrist_left", np.int32), ("pos_hand", np.int32),
    ("theta1_deg", np.float64), ("theta2_deg", np.float64), ("theta3_deg", np.float64),
    ("theta4_deg", np.float64), ("theta5_deg", np.float64),
    ("pitch_deg", np.float64), ("roll_deg", np.float64),
    ("hand_opening_in", np.float64), ("grip_spring_steps", np.float64),
    ("grip_switch_closed", np.bool_),
])

LATCH_DTYPE = np.dtype([
    ("tstate", np.int64),
    ("seconds", np.float64),
    ("motor", np.int8),
    ("energised", np.uint8),
])


# ---------------------------------------------------------------- CSV / NPZ

def _csv_cell(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    if isinstance(value, (float, np.floating)):
        return repr(float(value))      # shortest round-tripping form
    return str(int(value))


def write_events_csv(path, events: np.ndarray) -> None:
    names = events.dtype.names

    def fill(f):
        w = csv.writer(f, lineterminator="\n")
        w.writerow(names)
        for row in events:
            w.writerow([_csv_cell(row[n]) for n in names])

    atomic_write(path, fill)


def read_events_csv(path, dtype: np.dtype = EVENT_DTYPE) -> np.ndarray:
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader)
        if tuple(header) != dtype.names:
            raise ValueError(f"{path}: CSV header does not match the event record")
        rows = []
        for row in reader:
            cells = []
            for name, cell in zip(header, row):
                kind = dtype[name].kind
                cells.append(float(cell) if kind == "f" else
                             bool(int(cell)) if kind == "b" else int(cell))
            rows.append(tuple(cells))
    return np.array(rows, dtype=dtype)


def write_npz(path, **arrays: np.ndarray) -> None:
    # np.savez given a file object writes to it as is (no ".npz" appended).
    atomic_write(path, lambda f: np.savez(f, **arrays), binary=True)


# ---------------------------------------------------------------- VCD

WINDING_NAMES = ("phi1", "phi2", "phi3", "phi4")     # latch bits 0..3, Figure 20


def vcd_identifier(index: int) -> str:
    """Short printable VCD identifier code for signal ``index`` (0..93)."""
    return chr(33 + index)


def tstate_to_ns(tstate: int, clock_hz: Fraction) -> int:
    """Emulated time of ``tstate`` in whole nanoseconds (nearest)."""
    return round(Fraction(tstate) * 10**9 / clock_hz)


def vcd_signals(latch_writes: Iterable[tuple[int, int, int]], initial: Sequence[int] = (0,) * 6,
                step_events=None) -> list:
    """The arm's VCD signals (emu/common/vcd.py ``Signal``): per motor its four
    winding lines (``base_phi1`` ..), its 4-bit latch as a vector
    (``base_latch``: the energised mask, bit 0 = phi1, so PulseView and
    GTKWave show the Table 16 patterns as numbers), and a marker
    (``base_step``, an event) at every step event of ``step_events``."""

    windings = [[Signal(f"{m}_{w}", initial=(initial[k] >> bit) & 1)
                 for bit, w in enumerate(WINDING_NAMES)] for k, m in enumerate(MOTOR_IDENTIFIERS)]
    latches = [Signal(f"{m}_latch", width=4, kind="reg", initial=initial[k] & 0x0F)
               for k, m in enumerate(MOTOR_IDENTIFIERS)]
    markers = [Signal(f"{m}_step", kind="event", initial=None) for m in MOTOR_IDENTIFIERS]
    last = None
    for tstate, motor, energised in latch_writes:
        if last is not None and tstate < last:
            raise ValueError("latch writes are not in T-state order")
        last = tstate
        for bit in range(4):
            windings[motor][bit].changes.append((tstate, (energised >> bit) & 1))
        latches[motor].changes.append((tstate, energised & 0x0F))
    if step_events is not None:
        for tstate, motor in zip(step_events["tstate"].tolist(), step_events["motor"].tolist()):
            markers[motor].changes.append((tstate, 1))
    return [w for row in windings for w in row] + latches + markers


def write_vcd(path, latch_writes: Iterable[tuple[int, int, int]], clock_hz: Fraction,
              initial: Sequence[int] = (0,) * 6, end_tstate: int | None = None,
              step_events=None, extra_signals: Sequence = ()) -> None:
    """Write the six motor latches as a VCD (signals: :func:`vcd_signals`).

    ``latch_writes``: (tstate, motor, energised mask) in T-state order;
    ``initial``: the six masks before the first write (all free by default).
    ``$timescale 1 ns``, times = emulated ns from T-state 0.  Writes that
    change nothing produce no value change (VCD records changes); writes at
    the same T-state share one ``#time``; an ``end_tstate`` at or before the
    last change adds no time (emu/common/vcd.py).  ``extra_signals`` (e.g. the bus
    pins of emu/z80/vcd.py) go into the same file.
    """

    signals = vcd_signals(latch_writes, initial, step_events) + list(extra_signals)
    write(path, signals, clock_hz, version="MiniMover-5 emulator arm model (peripherals.arm)",
          end_tstate=end_tstate)


def read_vcd(path) -> dict:
    """Parse a VCD written by :func:`write_vcd` (emu.common.vcd.read_vcd)."""

    return read(path)
