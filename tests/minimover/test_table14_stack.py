"""Table 14, the trainer (IX-C): "starting with position 0 and ten blocks on
the table, the user can control the arm to stack the ten blocks.  Then,
telling the program to move back to position 0 will cause the blocks to be
unstacked and returned to their initial position; telling the computer to go
to the final position will stack them once again."

The lesson (positions, key script, world, INPUT lines) comes from the arm's
geometry (emu/minimover/stacking.py); the program is examples/table14_fixed.bas
run by the interpreter, every @ command on ARMBASIC's Z-80 routines and the
Table 17 driver, and the result is read off the world's boxes."""

import json
from pathlib import Path

import pytest

from emu.basic import Interpreter
from emu.minimover import stacking
from emu.minimover.basic_arm import open_host
from emu.minimover.basic_runner import parse_start
from peripherals.world import load_world_file

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def run_lesson(tmp_path, boxes, *, engine="blocks", inputs=None):
    plan = stacking.plan(boxes)
    world = tmp_path / "world.json"
    world.write_text(plan.world_json())
    it = Interpreter(inputs=list(plan.inputs if inputs is None else inputs),
                     max_statements=1_000_000)
    it.load_text((EXAMPLES / "table14_fixed.bas").read_text())
    host = open_host(keys=plan.keys, world=str(world), pose=parse_start(plan.start),
                     engine=engine)
    it.host = host
    snapshots = []        # (command, registers, boxes) after every @ command
    for name in ("step", "set"):
        original = getattr(host, name)

        def wrapped(*args, _original=original, _name=name):
            out = _original(*args)
            regs, motors = host.session.registers, host.arm_model.positions
            # the arm is where the registers say: motors 1-5 at the registers,
            # the hand's motor also paid out the elbow's steps (asm/armbasic.asm)
            assert motors == regs[:5] + (regs[5] + regs[2],)
            snapshots.append((_name, regs, host.session.boxes()))
            return out
        setattr(host, name, wrapped)
    result = it.run()
    return plan, result, host, snapshots


def _by_name(boxes):
    return {b["name"]: b for b in boxes}


def check_lesson(plan, result, host, snapshots):
    n = len(plan.positions)
    assert result.stop == "input"                   # every INPUT line was used
    sets = [s for s in snapshots if s[0] == "set"]
    steps = [s for s in snapshots if s[0] == "step"]
    assert len(sets) == n and len(steps) == 2 * n
    taught = [p.registers for p in plan.positions]
    # the key script teaches every position to the step
    assert [s[1] for s in sets] == taught
    # M 0 walks back through every position to 0, M n forward again, to the step
    assert [s[1] for s in steps[:n]] == taught[-2::-1] + [(0,) * 6]
    assert [s[1] for s in steps[n:]] == taught
    arm = host.arm_model
    assert arm.slipped_steps == [0] * 6 and arm.stalled_steps == [0] * 6
    start = _by_name(json.loads(plan.world_json())["boxes"])

    def stacked(boxes):
        got = _by_name(boxes)
        for level, name in enumerate(plan.order):
            box = got[name]
            assert not box["held"]
            assert box["z"] == pytest.approx(plan.levels[level], abs=1e-6), name
            assert (box["x"], box["y"]) == pytest.approx(plan.stack_xy, abs=0.01), name
            assert box["rotation_deg"] % 360 == pytest.approx(0, abs=0.1)
        # one column: each box rests on the one below it
        tops = [got[name]["top"] for name in plan.order]
        bottoms = [got[name]["z"] for name in plan.order]
        assert bottoms[1:] == pytest.approx(tops[:-1], abs=1e-9)

    def unstacked(boxes):
        got = _by_name(boxes)
        for name, box in start.items():
            for field in ("x", "y", "z"):
                assert got[name][field] == pytest.approx(box[field], abs=1e-9), (name, field)
            assert got[name]["rotation_deg"] % 360 == pytest.approx(box["rotation_deg"] % 360,
                                                                    abs=1e-6)

    stacked(sets[-1][2])          # taught: the boxes stand in a stack
    unstacked(steps[n - 1][2])    # M 0: each back where it stood
    stacked(steps[-1][2])         # M n: stacked once again


def test_table14_stacks_two_boxes_unstacks_and_restacks_them(tmp_path):
    check_lesson(*run_lesson(tmp_path, 2))


@pytest.mark.slow
def test_table14_stacks_ten_boxes_unstacks_and_restacks_them(tmp_path):
    """IX-C's claim itself: ten boxes, 80 positions, about 8 minutes of
    emulated arm time (docs/programs.md)."""
    check_lesson(*run_lesson(tmp_path, 10))


def test_the_examples_lesson_files_are_the_generators():
    plan = stacking.plan(10)
    assert (EXAMPLES / "table14_stack.keys").read_text() == plan.keys + "\n"
    assert (EXAMPLES / "table14_stack.inputs").read_text().splitlines() == plan.inputs
    assert json.loads((EXAMPLES / "table14_stack_world.json").read_text()) == \
        json.loads(plan.world_json())
    world = load_world_file(str(EXAMPLES / "table14_stack_world.json"))
    assert len(world.boxes) == 10 and all(b.z == 0 for b in world.boxes)
    assert len(plan.positions) == 80 <= 100        # the trainer's DIM A(6,100)


def test_every_vertical_move_has_both_joints_turning_one_way():
    """The property the exact reverse rests on (emu/minimover/stacking.py): between
    a position above a box and the one down at it, the shoulder and elbow
    registers both change, in the directions that lower the hand."""
    plan = stacking.plan(10)
    regs = [p.registers for p in plan.positions]
    for up, down in zip(regs[0::8], regs[1::8]):
        assert up[0] == down[0] and down[1] > up[1] and down[2] < up[2]


def test_the_lesson_runs_the_same_on_both_engines(tmp_path):
    """The tests above run the @ commands on the block engine (the faster);
    the closure engine gives the same run to the T-state and the step."""
    runs = []
    for engine in ("closures", "blocks"):
        plan, result, host, snapshots = run_lesson(tmp_path, 1, engine=engine,
                                                   inputs=["S"] * 3 + ["M", "1"])
        events = host.arm_model.step_events
        runs.append(([(c.command, c.start_tstate, c.tstates, c.registers_after)
                      for c in host.session.commands],
                     events[["tstate", "motor", "moved", "stalled", "slipped"]].tolist(),
                     [s[1:] for s in snapshots], result.output))
    assert runs[0] == runs[1]
    # three @SETs, each with its @READ, then M 1: two @STEPs back
    assert [c[0].split()[0] for c in runs[0][0]] == ["@SET", "@READ"] * 3 + ["@STEP"] * 2


#: the command docs/programs.md gives for the ten-box lesson
DOC_COMMAND = ["basic", "examples/table14_fixed.bas", "--world",
               "examples/table14_stack_world.json", "--start", "7.5,0,1.25,-90,0,1",
               "--keys-file", "examples/table14_stack.keys", "--input-file",
               "examples/table14_stack.inputs", "--tstates", "1200000000",
               "--engine", "blocks", "--json"]


def test_the_documented_command_is_the_lessons():
    doc = (EXAMPLES.parent / "docs" / "programs.md").read_text()
    text = " ".join(doc.replace("\\\n", " ").split())
    assert "mm5 " + " ".join(DOC_COMMAND) in text
    assert stacking.plan(10).start == DOC_COMMAND[DOC_COMMAND.index("--start") + 1]


@pytest.mark.slow
def test_the_documented_command_stacks_the_ten_boxes(capsys, monkeypatch):
    from emu.cli import main
    monkeypatch.chdir(EXAMPLES.parent)
    assert main(DOC_COMMAND) == 0
    report = json.loads(capsys.readouterr().out)
    plan = stacking.plan(10)
    assert report["stop"] == "input" and len(report["commands"]) == 4 * 80
    boxes = _by_name(report["state"]["boxes"])
    for level, name in enumerate(plan.order):
        assert boxes[name]["z"] == pytest.approx(plan.levels[level], abs=1e-6)
        assert (boxes[name]["x"], boxes[name]["y"]) == pytest.approx(plan.stack_xy, abs=0.01)
