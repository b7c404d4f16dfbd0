"""Arm-model scenarios whose full records pin the arm's behaviour exactly.

Each scenario drives a MiniMover-5 arm model (peripherals/arm.py) with its
world (peripherals/world.py) -- through the Z-80 driver (StepRunner,
ArmSession) or straight through ``on_latch`` -- and returns its
*fingerprint*: every step event (all EVENT_DTYPE fields), every latch write,
the StepCall / CommandResult fields, the arm's and the world's final state and
the error messages, as SHA-256 digests of their exact bytes beside a few
readable counters.

``make_arm`` builds every arm of a scenario, so the same scenario can run on
the arm's fast path and on its reference path (test_arm_fast_path.py).
``python tests/peripherals/make_arm_records.py`` writes
tests/peripherals/data/arm_records.json from these scenarios: the records of
the code as it stood before the per-latch speed-ups (derived data, never
edited by hand), which test_arm_fast_path.py compares against.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import replace

import numpy as np

from peripherals.arm import DEFAULT_POSE, TABLE13_START_POSE, ArmPose, MiniMoverArm
from peripherals.minimover import PHASE_TABLE
from peripherals.world import Box, World, build_world, parse_box_spec


def _digest(*parts) -> str:
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, np.ndarray):
            h.update(repr(part.dtype.descr).encode())
            h.update(np.ascontiguousarray(part).tobytes())
        else:
            h.update(json.dumps(part, sort_keys=True, default=repr).encode())
        h.update(b"|")
    return h.hexdigest()


def arm_fingerprint(arm) -> dict:
    events = arm.step_events
    return {
        "events": int(len(events)),
        "latches": int(len(arm.latch_log)),
        "positions": list(arm.positions),
        "steps_made": list(arm.steps_made),
        "slipped": list(arm.slipped_steps),
        "stalled": list(arm.stalled_steps),
        "indeterminate": list(arm.indeterminate_events),
        "grip_switch_closed": bool(arm.grip_switch_closed),
        "events_digest": _digest(events),
        "latch_digest": _digest(arm.latch_log),
        "state_digest": _digest(arm.state(), list(arm.energised), list(arm.rotor_states)),
        "boxes": _digest(arm.world.box_states(), arm.world.carried is not None
                         and arm.world.carried.name),
    }


def call_fingerprint(call) -> dict:
    """A StepCall (emu/minimover/armbasic.py) or an ARMBASIC CommandResult."""
    out = {"tstates": call.tstates, "start": call.start_tstate,
           "events_digest": _digest(call.events), "latch_digest": _digest(call.latch_writes),
           "steps_made": list(call.steps_made), "slipped": list(call.slipped),
           "stalled": list(call.stalled)}
    for name in ("phase_before", "phase_after", "del_words", "unclaimed_writes"):
        if hasattr(call, name):
            out[name] = _digest(getattr(call, name))
    for name in ("ended_by", "registers_after"):
        if hasattr(call, name):
            out[name] = _digest(getattr(call, name))
    return out


def _error(fn) -> str:
    try:
        fn()
    except (ValueError, Exception) as exc:       # the message is the record
        return f"{type(exc).__name__}: {exc}"
    return "no error"


# -- driving the arm through the Z-80 driver ----------------------------------------------

def _runner(make_arm, **kwargs):
    from emu.minimover.armbasic import StepRunner
    return StepRunner(1, arm=make_arm(**kwargs))


def _session(make_arm, **kwargs):
    from emu.minimover.arm_session import ArmSession
    return ArmSession(world=kwargs.get("world"), arm_factory=lambda number: make_arm(**kwargs))


def free_full_range(make_arm):
    """benchmarks/bench_step.py's move: two @STEPs over every motor's range, free space."""
    r = _runner(make_arm, pose=TABLE13_START_POSE, world=World(table=False))
    calls = [r.step(50, -1400, 900, -300, 300, -300, 0), r.step(50, 2800, -2500, 1100, -600, 600, 500)]
    return {"calls": [call_fingerprint(c) for c in calls], "arm": arm_fingerprint(r.arm)}


def free_part_range(make_arm):
    """A shorter sweep in free space: every motor, both directions."""
    r = _runner(make_arm, pose=TABLE13_START_POSE, world=World(table=False))
    calls = [r.step(50, -300, 200, -100, 80, -80, 40), r.step(50, 500, -400, 200, -150, 150, -90)]
    return {"calls": [call_fingerprint(c) for c in calls], "arm": arm_fingerprint(r.arm)}


def table_hits(make_arm):
    """Moves that run the fingertips and the wrist into the table top (stalls)."""
    r = _runner(make_arm)
    moves = [(50, 0, 300), (50, 200, 0, 0, 0, 0, -40), (50, -400, 50, 60),
             (50, 0, -100, 0, 120, -120), (30, 0, 0, 0, -200, -200, 60),
             (50, 100, 100, -100, 0, 0, 0)]
    calls = [r.step(*m) for m in moves]
    return {"calls": [call_fingerprint(c) for c in calls], "arm": arm_fingerprint(r.arm)}


def table13_start_on_table(make_arm):
    """Table 13's start pose: fingertips on the table top, hand pointing down."""
    r = _runner(make_arm, pose=TABLE13_START_POSE)
    moves = [(50, 300, 0, 0, 0, 0, 100), (50, 0, 20, -20, 0, 0, -300), (50, -600, -60, 0, 40, 40)]
    calls = [r.step(*m) for m in moves]
    return {"calls": [call_fingerprint(c) for c in calls], "arm": arm_fingerprint(r.arm)}


def _steps_to(arm, x, y, z, pitch=-90.0, roll=0.0):
    from peripherals import kinematics as kin
    now = arm.joint_angles_deg()
    want = kin.backward_solution(x, y, z, pitch, roll)
    return [round(kin.degrees_to_steps(j, want[j] - now[j])) for j in range(5)]


def box_grip_carry_stack(make_arm):
    """tests/peripherals/test_world.py's carry: close on box A, lift, turn, stack on B, release."""
    world = build_world([parse_box_spec("A=5,0,0.8,0.8,0.4"),
                         parse_box_spec("B=5,-3,1,1,0.5,30")])
    s = _session(make_arm, world=world,
                 pose=ArmPose.from_fingertip(5, 0, 1.0, -90, 0, hand_opening_in=1.2))
    arm = s.current_arm
    out = [call_fingerprint(s.step(50, *_steps_to(arm, 5, 0, 0.2)))]
    out.append(call_fingerprint(s.close(50)))
    out.append(call_fingerprint(s.step(50, *_steps_to(arm, 5, 0, 2.0))))
    out.append(call_fingerprint(s.step(50, *_steps_to(arm, 5, -3, 2.0, -90, 45))))
    out.append(call_fingerprint(s.step(50, *_steps_to(arm, 5, -3, 0.7, -90, 45))))
    out.append(call_fingerprint(s.step(50, 0, 0, 0, 0, 0, 100)))
    out.append(call_fingerprint(s.step(50, 0, 0, 0, 0, 0, -200)))     # squeeze nothing
    return {"calls": out, "arm": arm_fingerprint(arm), "world": s.boxes()}


def box_release_in_air_and_regrip(make_arm):
    world = build_world([parse_box_spec("A=5,0,0.8,0.8,0.4"),
                         parse_box_spec("C=7,2,0.6,1.2,0.7,-20")])
    s = _session(make_arm, world=world,
                 pose=ArmPose.from_fingertip(5, 0, 1.0, -90, 0, hand_opening_in=1.2))
    arm = s.current_arm
    out = [call_fingerprint(s.step(50, *_steps_to(arm, 5, 0, 0.2)))]
    out.append(call_fingerprint(s.close(50)))
    out.append(call_fingerprint(s.step(50, 0, 0, 0, 0, 0, -80)))      # squeeze: the spring
    out.append(call_fingerprint(s.step(50, *_steps_to(arm, 6, 2, 2.0))))
    out.append(call_fingerprint(s.step(50, 0, 0, 0, 0, 0, 200)))      # open: drops
    out.append(call_fingerprint(s.step(50, *_steps_to(arm, 7, 2, 0.5, -90, 20))))  # onto C
    out.append(call_fingerprint(s.close(50)))
    return {"calls": out, "arm": arm_fingerprint(arm), "world": s.boxes()}


def narrow_hand_on_box_top(make_arm):
    world = build_world([parse_box_spec("A=5,0,1.5,1.5,0.4")])
    s = _session(make_arm, world=world, pose=ArmPose.from_fingertip(5, 0, 1.0, -90, 0))
    arm = s.current_arm
    out = [call_fingerprint(s.step(50, *_steps_to(arm, 5, 0, 0.2))),
           call_fingerprint(s.step(50, 60, 0, 0, 30, 30, 0))]
    return {"calls": out, "arm": arm_fingerprint(arm), "world": s.boxes()}


def slipping_too_fast(make_arm):
    """D too small for the load (Table 3): steps slip."""
    out = []
    for load, delay in (("rated", 50), ("half", 20), ("none", 0)):
        r = _runner(make_arm, load=load, world=World(table=False), pose=TABLE13_START_POSE)
        calls = [r.step(delay, 200, -150, 100, 60, -60, 80), r.step(delay + 200, -50, 50, 0, 0, 0, -30)]
        out.append({"calls": [call_fingerprint(c) for c in calls], "arm": arm_fingerprint(r.arm)})
    return out


def end_stop_stalls(make_arm):
    """Table 2's stops: base past 90, the elbow bend, wrist roll, the hand 3 in open,
    the grip spring's travel (object width)."""
    out = []
    r = _runner(make_arm, world=World(table=False), pose=replace(DEFAULT_POSE, base_deg=85.0))
    calls = [r.step(50, 150), r.step(50, 0, -400), r.step(50, 0, 0, 300), r.step(50, 0, 0, 0, 400, -400),
             r.step(50, 0, 0, 0, 0, 0, 700), r.step(50, 0, 0, 0, 0, 0, -1100)]
    out.append({"calls": [call_fingerprint(c) for c in calls], "arm": arm_fingerprint(r.arm)})
    r = _runner(make_arm, world=World(table=False), object_width_in=0.5)
    calls = [r.step(50, 0, 0, 0, 0, 0, -400), r.step(80, 0, 0, 0, 0, 0, 30)]
    out.append({"calls": [call_fingerprint(c) for c in calls], "arm": arm_fingerprint(r.arm)})
    return out


def direct_latches(make_arm):
    """on_latch straight: free / hold, two- and three-state jumps, the opposite state
    (indeterminate), slips at short intervals, back-driving, bad writes."""
    arm = make_arm(pose=TABLE13_START_POSE)
    t = 0
    errors = []
    for motor in range(6):
        for k, (jump, gap) in enumerate(((1, 4000), (2, 4000), (3, 9000), (4, 9000), (1, 500),
                                         (-1, 4000), (-3, 8000), (0, 100), (-2, 4000))):
            state = arm.rotor_states[motor]
            t += gap
            arm.on_latch(motor, PHASE_TABLE[(state + jump) % 8], t)
        t += 100
        arm.on_latch(motor, 0, t)                                # free
        errors.append(_error(lambda: arm.back_drive((motor + 1) % 6, 3, t)))
        errors.append(_error(lambda: arm.back_drive(motor, -5 if motor % 2 else 7, t)))
    errors.append(_error(lambda: arm.on_latch(0, 0x3, t)))
    errors.append(_error(lambda: arm.on_latch(7, 0x1, t)))
    errors.append(_error(lambda: arm.on_latch(1, 0x1, t - 1)))
    errors.append(_error(lambda: arm.back_drive(1, 2.5, t)))
    errors.append(_error(lambda: arm.back_drive(1, 20000, t + 5)))     # to the stop
    return {"arm": arm_fingerprint(arm), "errors": errors}


def start_pose_errors(make_arm):
    return [_error(lambda: make_arm(world=World([Box("A", 5, 0, 0.5, 0.5, 2.0)]),
                                    pose=ArmPose.from_fingertip(5, 0.3, 1.0, -90, 0))),
            _error(lambda: make_arm(pose=ArmPose(shoulder_deg=170))),
            _error(lambda: make_arm(pose=ArmPose.from_fingertip(5, 0, -0.5, -90, 0)))]


SCENARIOS = {f.__name__: f for f in (
    free_part_range, table_hits, table13_start_on_table, box_grip_carry_stack,
    box_release_in_air_and_regrip, narrow_hand_on_box_top, slipping_too_fast,
    end_stop_stalls, direct_latches, start_pose_errors)}
#: Long: about a second on the fast path (mark slow where it runs on the reference path).
LONG_SCENARIOS = {"free_full_range": free_full_range}


def run(name: str, make_arm=MiniMoverArm):
    fn = SCENARIOS.get(name) or LONG_SCENARIOS[name]
    return json.loads(json.dumps(fn(make_arm), default=repr))
