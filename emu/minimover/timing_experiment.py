"""The timing experiment: VII-A's "Delay = 1.2 + 0.03 D (milliseconds)"
measured on the original Table 17 bytes (the library side of ``mm5 timing``).

Every figure is *measured*: the @STEP runner (emu/minimover/armbasic.py) runs the
driver on the emulated Model I, the card latches each pattern and the arm
model records a step event with the T-state of the write strobe; a step
period is the difference of two consecutive step events of one motor
(:func:`emu.minimover.driver_model.step_intervals`).  Beside each measurement stands the
static count of docs/driver.md (T_pass = 1367 + 151 s + 26 K T-states for s
motors stepping in the pass and K delay-loop turns), which the measurement is
checked against, and the manual's 1.2 + 0.03 D ms.

:func:`measure_all` makes five measurements:

1. a sweep of D (CONT = cont_for_delay(D)) for 1..6 motors stepping on every
   pass (equal step counts), and the least-squares line through the periods
   of each s, to set beside 1.2 + 0.03 D (needs two or more D values);
2. a sweep of CONT with one motor: the line 1518 + 26 K;
3. the period against the number of motors stepping in the pass (151 T each);
4. Figure 29's @STEP 50,21,3: the base's two intervals;
5. Table 3: the rate each of ARMBASIC's delays 20 / 50 / 100 gives, against
   the load's no-slip rate 525 / 370 / 230 half-steps/s, and how many steps
   the arm model loses when a lifting motor (the shoulder) moves at it.

``progress(done, total)``, when given, is called after each measurement.
"""

from __future__ import annotations

from typing import Callable, Sequence

from emu.minimover import driver_model as dm
from emu.trs80.clock import CLOCK_HZ, tstates_to_ms
from peripherals.minimover import MOTOR_COUNT, SHOULDER, TABLE_3

DEFAULT_DELAYS = (0, 10, 20, 30, 50, 75, 100, 150, 200, 500, 1000)
DEFAULT_CONTS = (1, 2, 5, 10, 23, 64, 126, 228, 433, 1000, 10000, 65535, 0)
DEFAULT_STEPS = 8                 # steps per motor per measurement: 7 intervals
MIN_STEPS, MAX_STEPS = 2, 1000
#: The Figure 29 example's D; the motor-count measurement runs at its CONT.
FIGURE_29_DELAY = 50
FIGURE_29_STEPS = (21, 3)
TABLE_3_STEPS = 40
#: Motors taken for "s motors stepping": the shoulder first (it lifts, so its
#: rate depends on the load, V-B), then elbow, wrists, hand, base.
LIFT_ORDER = (1, 2, 3, 4, 5, 0)
#: CONT = 0 runs the delay loop 65536 times: 3 steps are enough for 2 intervals.
CONT_ZERO_STEPS = 3


def measurement_count(delays: Sequence[int], conts: Sequence[int]) -> int:
    """How many measurements :func:`measure_all` makes (for a progress line)."""
    return len(delays) * MOTOR_COUNT + len(conts) + MOTOR_COUNT + 2 \
        + len(TABLE_3) * (MOTOR_COUNT + 2)


def motor_intervals(call, motor: int) -> list[int]:
    """T-states between consecutive step events of ``motor`` in one call."""
    return dm.step_intervals(call.events["tstate"][call.events["motor"] == motor])


def _step_runner(*args, **kwargs):
    """A StepRunner (emu.minimover.armbasic)."""
    # start-up: `mm5 --help` imports this module for the sweep's defaults; the
    # machine (numpy, the CPU) is imported only when a measurement runs
    from emu.minimover.armbasic import StepRunner

    return StepRunner(*args, **kwargs)


class Bench:
    """One runner per load condition, calls alternating in sign so the arm
    goes back and forth instead of walking into an end stop."""

    def __init__(self, arm_number: int, load_address=None):
        self.arm_number = arm_number
        self.load_address = load_address
        self._runners = {}
        self._sign = {}

    def call(self, counts, cont, load="none"):
        if load not in self._runners:
            self._runners[load] = _step_runner(self.arm_number, load_address=self.load_address,
                                             load_condition=load)
            self._sign[load] = 1
        runner = self._runners[load]
        sign = self._sign[load]
        self._sign[load] = -sign
        return runner.call_driver([sign * n for n in counts], cont)

    @property
    def default_runner(self):
        return self._runners.get("none")


def equal_vector(motors_stepping: int, steps: int, order=range(6)) -> list[int]:
    vector = [0] * 6
    for motor in list(order)[:motors_stepping]:
        vector[motor] = steps
    return vector


def measure_period(bench, cont: int, motors_stepping: int, steps: int) -> dict:
    """Equal counts on ``motors_stepping`` motors: every pass has the same s, so
    every interval of motor 0 is one pass."""
    call = bench.call(equal_vector(motors_stepping, steps), cont)
    intervals = motor_intervals(call, 0)
    static = dm.pass_tstates(cont, motors_stepping)
    distinct = sorted(set(intervals))
    return {"cont": cont, "motors_stepping": motors_stepping,
            "intervals": len(intervals), "distinct_tstates": distinct,
            "tstates": distinct[0] if len(distinct) == 1 else None,
            "ms": tstates_to_ms(distinct[0]) if len(distinct) == 1 else None,
            "static_tstates": static, "agrees": distinct == [static]}


def measure_all(delays: Sequence[int] = DEFAULT_DELAYS, conts: Sequence[int] = DEFAULT_CONTS,
                steps: int = DEFAULT_STEPS, arm_number: int = 1,
                progress: Callable[[int, int], None] | None = None) -> dict:

    total = measurement_count(delays, conts)
    done = 0

    def tick():
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total)

    bench = Bench(arm_number)
    # 1. D sweep, 1..6 motors
    delay_rows = []
    for d in delays:
        cont = dm.cont_for_delay(d)
        row = {"delay": d, "cont": cont, "manual_ms": dm.manual_delay_ms(d), "by_motors": {}}
        for s in range(1, 7):
            row["by_motors"][s] = measure_period(bench, cont, s, steps)
            tick()
        delay_rows.append(row)
    fits = {}
    for s in range(1, 7):
        xs = [r["delay"] for r in delay_rows if r["by_motors"][s]["ms"] is not None]
        ys = [r["by_motors"][s]["ms"] for r in delay_rows if r["by_motors"][s]["ms"] is not None]
        if len(set(xs)) >= 2:
            intercept, slope = dm.linear_fit(xs, ys)
            residuals = [y - (intercept + slope * x) for x, y in zip(xs, ys)]
            manual = [y - dm.manual_delay_ms(x) for x, y in zip(xs, ys)]
            fits[s] = {"intercept_ms": intercept, "slope_ms_per_d": slope,
                       "max_fit_residual_us": 1000 * max(abs(r) for r in residuals),
                       "max_manual_difference_us": 1000 * max(abs(m) for m in manual)}
    # 2. CONT sweep, one motor (CONT 0 runs the loop 65536 times: 3 steps)
    cont_rows = []
    for cont in conts:
        n = CONT_ZERO_STEPS if cont == 0 else steps
        cont_rows.append(measure_period(bench, cont, 1, n))
        tick()
    ks = [dm.delay_loop_iterations(r["cont"]) for r in cont_rows if r["tstates"] is not None]
    ts = [r["tstates"] for r in cont_rows if r["tstates"] is not None]
    cont_fit = None
    if len(set(ks)) >= 2:
        intercept, slope = dm.linear_fit(ks, ts)
        cont_fit = {"intercept_tstates": intercept, "slope_tstates_per_turn": slope}
    # 3. motors per pass at a fixed CONT
    motor_cont = dm.cont_for_delay(FIGURE_29_DELAY)
    motor_rows = []
    for s in range(1, MOTOR_COUNT + 1):
        motor_rows.append(measure_period(bench, motor_cont, s, steps))
        tick()
    motor_fit = None
    pts = [(r["motors_stepping"], r["tstates"]) for r in motor_rows if r["tstates"] is not None]
    if len(pts) >= 2:
        intercept, slope = dm.linear_fit([p[0] for p in pts], [p[1] for p in pts])
        motor_fit = {"intercept_tstates": intercept, "slope_tstates_per_motor": slope}
    # 4. Figure 29, on a fresh machine (PHASE 0, the arm at its start pose)
    fresh = _step_runner(arm_number)
    fig29 = fresh.step(FIGURE_29_DELAY, *FIGURE_29_STEPS)
    tick()
    fig29_intervals = motor_intervals(fig29, 0)
    histogram = {}
    for value in fig29_intervals:
        histogram[value] = histogram.get(value, 0) + 1
    first_write = _step_runner(arm_number).step(0, 1)
    tick()
    # 5. Table 3
    table3 = []
    for load, (rate, d) in TABLE_3.items():
        cont = dm.cont_for_delay(d)
        threshold = CLOCK_HZ / rate
        entry = {"delay": d, "cont": cont, "load": load, "table_3_rate": rate,
                 "min_interval_tstates": threshold, "by_motors": {}}
        for s in range(1, 7):
            counts = equal_vector(s, TABLE_3_STEPS, LIFT_ORDER)
            call = bench.call(counts, cont, load)
            tick()
            shoulder = motor_intervals(call, SHOULDER)
            period = shoulder[0] if shoulder and len(set(shoulder)) == 1 else None
            entry["by_motors"][s] = {
                "period_tstates": period,
                "steps_per_second": CLOCK_HZ / period if period else None,
                "shoulder_slipped": call.slipped[SHOULDER],
                "shoulder_made": abs(call.steps_made[SHOULDER]),
                "slipped_all_motors": sum(call.slipped)}
        # The smallest D at which a lone motor keeps to the rate, found from
        # the static period and confirmed by measuring it and D - 1.
        lowest = next(d for d in range(0, dm.max_delay(1) + 1)
                      if dm.pass_tstates(dm.cont_for_delay(d), 1) * rate >= CLOCK_HZ)
        confirm = {}
        for d_try in (lowest - 1, lowest):
            if d_try < 0:
                tick()
                continue
            call = bench.call(equal_vector(1, TABLE_3_STEPS, LIFT_ORDER),
                              dm.cont_for_delay(d_try), load)
            tick()
            confirm[d_try] = {"period_tstates": motor_intervals(call, SHOULDER)[0],
                              "shoulder_slipped": call.slipped[SHOULDER]}
        entry["lowest_no_slip_delay"] = lowest
        entry["lowest_no_slip_check"] = confirm
        table3.append(entry)
    runner = bench.default_runner
    return {
        "arm": arm_number,
        "load_address": runner.load_address,
        "steps_per_measurement": steps,
        "clock_hz": CLOCK_HZ,
        "delay_sweep": delay_rows,
        "delay_fits": fits,
        "cont_sweep": cont_rows,
        "cont_fit": cont_fit,
        "motor_count": {"cont": motor_cont, "delay": FIGURE_29_DELAY, "rows": motor_rows,
                        "fit": motor_fit},
        "figure_29": {"command": fig29.command, "cont": fig29.cont,
                      "base_intervals": sorted(histogram.items()),
                      "shoulder_passes": fig29.passes_stepped(1),
                      "tstates": fig29.tstates},
        "first_latch_write": {"command": first_write.command, "cont": first_write.cont,
                              "t": int(first_write.event_t()[0]),
                              "static": dm.latch_schedule(
                                  [1, 0, 0, 0, 0, 0], first_write.cont,
                                  phase_bytes=first_write.phase_before,
                                  code_address=runner.load_address,
                                  port=runner.port).events[0].tstate},
        "table_3": table3,
        "model": {"pass_fixed_tstates": dm.pass_fixed_tstates(),
                  "step_extra_tstates": dm.step_extra_tstates(),
                  "delay_iteration_tstates": dm.delay_iteration_tstates(),
                  "stepping_path_tstates": dm.stepping_path_tstates(),
                  "idle_path_tstates": dm.idle_path_tstates(),
                  "cont_rule": dm.cont_rule_text(1)},
    }


def all_agree(results) -> tuple[int, int]:
    rows = [m for r in results["delay_sweep"] for m in r["by_motors"].values()]
    rows += results["cont_sweep"] + results["motor_count"]["rows"]
    return sum(1 for r in rows if r["agrees"]), len(rows)
