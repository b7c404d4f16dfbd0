"""The arm model's per-latch speed-ups change nothing: every scenario of
arm_scenarios.py (free-space sweeps, table-top stalls, gripping, carrying,
stacking and releasing boxes, slips at too fast a rate, end-stop and
grip-spring stalls, back-driving, bad writes) gives, to the bit, the records
the code gave before them (data/arm_records.json, written by
make_arm_records.py from commit 5a7e485's arm model): every step-event field,
every latch write, the StepCall / @CLOSE fields, the arm's and the boxes'
final state, the error messages."""

import json
import os

import arm_scenarios
import pytest

RECORDS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "arm_records.json")


@pytest.fixture(scope="module")
def recorded():
    with open(RECORDS, encoding="utf-8") as f:
        return json.load(f)


@pytest.mark.parametrize("name", sorted(arm_scenarios.SCENARIOS))
def test_scenario_records_unchanged(recorded, name):
    assert arm_scenarios.run(name) == recorded[name]


@pytest.mark.slow
def test_full_range_move_records_unchanged(recorded):
    assert arm_scenarios.run("free_full_range") == recorded["free_full_range"]


# -- the fast path against the reference path, on generated moves ---------------------------

import math  # noqa: E402

import numpy as np  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from peripherals import kinematics as kin  # noqa: E402
from peripherals.arm import ArmPose, MiniMoverArm  # noqa: E402
from peripherals.minimover import PHASE_TABLE  # noqa: E402
from peripherals.world import Box, World  # noqa: E402

# The moves (arm_setups draws them): (motor, half-steps per write: 1-3 either way or 4 = the opposite state, T-states
# between writes, writes, free the motor and back-drive it afterwards by this many)
moves = st.lists(st.tuples(st.integers(0, 5), st.sampled_from([1, -1, 1, -1, 2, -2, 3, -3, 4]),
                           st.sampled_from([1500, 3000, 3380, 3379, 5000, 8000, 20000]),
                           st.integers(1, 80), st.sampled_from([0, 0, 0, 3, -5])),
                 min_size=1, max_size=14)


@st.composite
def arm_setups(draw):
    """A start pose near the table top and a world: no table, the table alone, or
    the table with a box between the fingers (centred on the fingertip point,
    narrower than the opening across the grip) and perhaps another nearby."""
    x = draw(st.floats(4.0, 9.0))
    y = draw(st.floats(-3.0, 3.0))
    z = draw(st.floats(0.05, 2.5))
    pitch = draw(st.sampled_from([-90.0, -90.0, -60.0, -30.0]))
    roll = draw(st.sampled_from([0.0, 0.0, 20.0, -45.0]))
    opening = draw(st.floats(0.4, 2.5))
    kind = draw(st.sampled_from(["free", "table", "box", "boxes"]))
    boxes = []
    if kind in ("box", "boxes"):
        base_deg = math.degrees(math.atan2(y, x))
        across = draw(st.floats(0.1, 0.9)) * opening
        boxes.append(Box("A", x, y, draw(st.floats(0.2, 1.5)), across,
                         z + draw(st.floats(0.05, 1.0)), base_deg))
    if kind == "boxes":
        boxes.append(Box("B", x + draw(st.floats(1.5, 3.0)), y + draw(st.floats(-2.0, 2.0)),
                         1.0, 1.0, draw(st.floats(0.2, 1.5)), draw(st.floats(0.0, 90.0))))
    kwargs = dict(pose=ArmPose.from_fingertip(x, y, z, pitch, roll, hand_opening_in=opening),
                  load=draw(st.sampled_from(["none", "half", "rated"])),
                  object_width_in=draw(st.sampled_from([0.0, 0.0, 0.3])))
    program = draw(moves)
    if boxes and draw(st.booleans()):
        # close on box A first (and squeeze a little), then lift it: a carry
        close = math.ceil((opening - boxes[0].size_y) * kin.HAND_STEPS_PER_INCH)
        program = [(5, -1, 5000, close + draw(st.integers(0, 30)), 0),
                   (1, -1, 5000, draw(st.integers(10, 80)), 0)] + program
    return kind, boxes, kwargs, program


def _build(kind, boxes, kwargs, reference):
    import copy
    world = None if kind == "table" else World(table=False) if kind == "free" else \
        World(copy.deepcopy(boxes))
    try:
        return MiniMoverArm(world=world, reference=reference, **kwargs), None
    except ValueError as exc:
        return None, str(exc)


def _drive(arm, program) -> list:
    phase, t, errors = [0] * 6, 0, []
    for motor, jump, gap, count, back in program:
        for _ in range(count):
            t += gap
            phase[motor] = (phase[motor] + jump) % 8
            arm.on_latch(motor, PHASE_TABLE[phase[motor]], t)
        if back:
            t += gap
            arm.on_latch(motor, 0, t)
            try:
                arm.back_drive(motor, back, t)
            except ValueError as exc:
                errors.append(str(exc))
            phase[motor] = arm.rotor_states[motor]
    return errors


def _everything(arm, errors) -> dict:
    return {"events": arm.step_events.tobytes(), "latch": arm.latch_log.tobytes(),
            "state": arm.state(), "rotors": arm.rotor_states, "boxes": arm.world.box_states(),
            "carried": None if arm.world.carried is None else arm.world.carried.name,
            "errors": errors}


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(arm_setups())
def test_fast_path_matches_the_reference_path(setup):
    kind, boxes, kwargs, program = setup
    fast, fast_error = _build(kind, boxes, kwargs, reference=False)
    ref, ref_error = _build(kind, boxes, kwargs, reference=True)
    assert fast_error == ref_error
    if ref is None:
        return
    assert _everything(fast, _drive(fast, program)) == _everything(ref, _drive(ref, program))


def test_the_bound_is_used_and_the_reference_asks_the_world():
    """Far above the table the fast path asks the world nothing; the reference
    path asks it at every half-step (so the comparison above compares something)."""
    calls = {"fast": 0, "reference": 0}

    class Counting(World):
        def penetration(self, g):
            calls[self.which] += 1
            return super().penetration(g)

    for which in calls:
        world = Counting()
        world.which = which
        arm = MiniMoverArm(world=world, reference=which == "reference",
                           pose=ArmPose.from_fingertip(6, 0, 8.0, -90, 0))
        calls[which] = 0
        for k in range(1, 40):
            arm.on_latch(0, PHASE_TABLE[k % 8], 5000 * k)
        assert arm.steps_made[0] == 39
    assert calls == {"fast": 0, "reference": 39}
    # and the bound holds: nothing of the hand is lower than it says
    arm = MiniMoverArm(pose=ArmPose.from_fingertip(6, 0, 3.0, -30, 40, hand_opening_in=3.0))
    g = arm.hand_geometry()
    lowest = min(g.wrist[2], g.centre[2], g.fingertips[0][2], g.fingertips[1][2])
    assert arm._lowest_hand_z(arm._pos) <= lowest
    assert lowest - arm._lowest_hand_z(arm._pos) < kin.HAND_LENGTH_IN + 1.5
    assert np.isfinite(lowest)
