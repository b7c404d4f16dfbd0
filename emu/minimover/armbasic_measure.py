"""Measurements of ARMBASIC's timing on the emulated machine (docs/armbasic.md).

* :func:`set_step_period` -- the T-states between steps in @SET with one key
  (or a key that drives two motors) held, at a given D;
* :func:`close_step_period` -- @CLOSE's time per closing step;
* :func:`heartbeat_effect` -- a long @STEP with the Expansion Interface's
  40 Hz interrupt on and a stand-in handler of a given length at 0038H;
* :func:`table3_verdict` -- Table 3's delays under the derived D -> CONT rule
  and under CONT = 2 D + 24, beside the rates Table 2's joint speeds imply.

Everything is measured from latch-write T-states of runs on the emulated Z-80.
"""

from __future__ import annotations

import math

from emu.minimover import driver_model as dm
from emu.minimover.arm_session import ArmSession, heartbeat_handler
from emu.trs80.clock import CLOCK_HZ, HEARTBEAT_TSTATES

#: Table 3 (V-C): load, maximum no-slip half-steps per second, ARMBASIC delay.
TABLE_3 = (("none", 525, 20), ("half", 370, 50), ("rated", 230, 100))

#: Table 2 joint speeds (rad/s, or in/s for the hand): (full load, no load),
#: and half-steps per radian (Table 6: steps per revolution / 2 pi; hand 309/in).
TABLE_2_SPEEDS = {
    "base": (0.37, 0.42, 5893 / (2 * math.pi)),
    "shoulder": (0.15, 0.36, 5893 / (2 * math.pi)),
    "elbow": (0.23, 0.82, 3465 / (2 * math.pi)),
    "wrist roll": (1.31, 2.02, 1280 / (2 * math.pi)),
    "wrist pitch": (1.31, 2.02, 1280 / (2 * math.pi)),
    "hand": (None, 0.80, 309.0),
}


def alternative_cont(delay: int) -> int:
    """The machine-friendly rule CONT = 2 D + 24 (docs/driver.md section 7)."""
    return 2 * delay + 24


def _single_period(intervals: list[int]) -> int:
    values = sorted(set(intervals))
    if not values:
        raise ValueError("no step intervals measured")
    return min(values, key=lambda v: (-intervals.count(v), v))


def set_step_period(delay: int, key: str = "1", hold_ms: int = 200) -> dict:
    """Hold ``key`` in @SET for ``hold_ms``: the steady step period of each
    motor it drives (T-states and ms) and the number of motors."""

    session = ArmSession()
    result = session.set(delay, keys=f"{key}@0-{hold_ms} 0@{hold_ms + 50}")
    out = {"delay": delay, "key": key, "cont": result.cont, "motors": {}}
    for motor in range(6):
        intervals = result.motor_intervals(motor)
        if intervals:
            period = _single_period(intervals)
            out["motors"][motor] = period
    periods = set(out["motors"].values())
    out["period_tstates"] = max(periods)
    out["period_ms"] = out["period_tstates"] / CLOCK_HZ * 1000.0
    out["manual_ms"] = dm.manual_delay_ms(delay)
    return out


def close_step_period(delay: int) -> dict:
    """@CLOSE from 1 in open: the steady time per closing step."""

    session = ArmSession()
    result = session.close(delay)
    period = _single_period(result.motor_intervals(5))
    return {"delay": delay, "cont": result.cont, "steps": -result.steps_commanded[5],
            "period_tstates": period, "period_ms": period / CLOCK_HZ * 1000.0,
            "manual_ms": dm.manual_delay_ms(delay),
            "inches_per_second": CLOCK_HZ / period / 309.0, "ms": result.ms}


def heartbeat_effect(handler_tstates: int, delay: int = 50, steps: int = 400,
                     load: str = "none") -> dict:
    """One motor (the right wrist, which lifts the load: Table 3's rate for
    ``load``) stepping ``steps`` times at D with the 40 Hz
    interrupt on and a handler of ``handler_tstates`` (13 T acceptance
    included) at 0038H, against the same run with interrupts off."""
    _, exact = heartbeat_handler(handler_tstates)
    runs = {}
    for name, h in (("off", None), ("on", handler_tstates)):
        session = ArmSession(load_condition=load, heartbeat_handler_tstates=h)
        session.step(delay, 0, 0, 0, -steps)      # theta4 up: the hand pitches and rolls up
        call = session.step_calls[-1]
        intervals = call.intervals(3)
        runs[name] = {"tstates": call.tstates, "intervals": intervals,
                      "slipped": call.slipped[3], "stalled": call.stalled[3],
                      "ticks": len(session.machine.heartbeat_ticks)}
    off, on = runs["off"], runs["on"]
    base = _single_period(off["intervals"])
    longer = [v for v in on["intervals"] if v != base]
    return {
        "handler_tstates": exact, "delay": delay, "steps": steps, "load": load,
        "period_tstates": base,
        "run_tstates_off": off["tstates"], "run_tstates_on": on["tstates"],
        "extra_tstates": on["tstates"] - off["tstates"],
        "ticks": on["ticks"], "periods_lengthened": len(longer),
        "longest_period_tstates": max(on["intervals"]),
        "shortest_period_tstates": min(on["intervals"]),
        "mean_slowdown_percent": 100.0 * (on["tstates"] - off["tstates"]) / off["tstates"],
        "slipped_off": off["slipped"], "slipped_on": on["slipped"],
        "stalled": off["stalled"] + on["stalled"],
        "expected_extra_per_tick": exact,
        "tick_period_tstates": HEARTBEAT_TSTATES,
    }


def table3_verdict() -> list[dict]:
    """For each Table 3 row: the one-motor period and rate under both D -> CONT
    rules, whether it keeps to Table 3's rate, and the rates Table 2 implies."""
    rows = []
    for load, rate, delay in TABLE_3:
        entry = {"load": load, "table3_rate": rate, "delay": delay, "rules": {}}
        for rule, cont in (("derived", dm.cont_for_delay(delay)),
                           ("2D+24", alternative_cont(delay))):
            period = dm.pass_tstates(cont, 1)
            entry["rules"][rule] = {"cont": cont, "period_tstates": period,
                                    "rate": CLOCK_HZ / period,
                                    "keeps_to_table3": period * rate >= CLOCK_HZ}
            lowest = next(d for d in range(0, 5000)
                          if dm.pass_tstates(dm.cont_for_delay(d) if rule == "derived"
                                             else alternative_cont(d), 1) * rate >= CLOCK_HZ)
            entry["rules"][rule]["lowest_no_slip_delay"] = lowest
        rows.append(entry)
    return rows


def table2_rates() -> dict:
    """Table 2's joint speeds as half-steps per second (full load, no load)."""
    out = {}
    for joint, (full, none, per_unit) in TABLE_2_SPEEDS.items():
        out[joint] = (None if full is None else full * per_unit, none * per_unit)
    return out


__all__ = ["set_step_period", "close_step_period", "heartbeat_effect", "table3_verdict",
           "table2_rates", "alternative_cont", "TABLE_3"]
