"""The table-top world: the table stops the hand, boxes are gripped, carried,
released and stacked (peripherals/world.py), driven through ARMBASIC."""

import json

import pytest

from emu.common.errors import UserError
from emu.minimover.arm_session import ArmSession
from peripherals import kinematics as kin
from peripherals.arm import ArmPose, MiniMoverArm
from peripherals.world import Box, World, build_world, load_world_file, parse_box_spec


def steps_to(session, x, y, z, pitch=-90.0, roll=0.0):
    """The @STEP joint counts J1..J5 from the arm's pose to a Cartesian point."""
    now = session.current_arm.joint_angles_deg()
    want = kin.backward_solution(x, y, z, pitch, roll)
    return [round(kin.degrees_to_steps(j, want[j] - now[j])) for j in range(5)]


def test_the_table_stalls_a_hand_driven_down():
    s = ArmSession()
    call = s.step(50, 0, 300)              # shoulder down: the fingertips meet Z = 0
    assert call.stalled[1] > 0
    assert s.pose()["fingertip_in"]["z"] >= 0.0
    assert s.pose()["fingertip_in"]["z"] < 0.01


def test_readme_demo_ends_above_the_table():
    s = ArmSession()
    call = s.step(50, 21, 3)
    assert call.stalled == [0] * 6
    assert s.pose()["fingertip_in"]["z"] > 0.0


@pytest.fixture
def world_session():
    world = build_world([parse_box_spec("A=5,0,0.8,0.8,0.4"),
                         parse_box_spec("B=5,-3,1,1,0.5,30")])
    return ArmSession(world=world,
                      pose=ArmPose.from_fingertip(5, 0, 1.0, -90, 0, hand_opening_in=1.2))


def test_close_on_a_box_grips_it_at_its_width(world_session):
    s = world_session
    s.step(50, *steps_to(s, 5, 0, 0.2))
    result = s.close(50)
    assert result.ended_by is None
    assert s.pose()["grip_switch_closed"]
    assert s.pose()["hand_opening_in"] == pytest.approx(0.8, abs=1 / 309)
    assert result.steps_commanded[5] == -round(0.4 * 309)   # 1.2 in -> 0.8 in
    assert s.boxes()[0]["held"]


def test_carry_and_stack(world_session):
    s = world_session
    s.step(50, *steps_to(s, 5, 0, 0.2))
    s.close(50)
    s.step(50, *steps_to(s, 5, 0, 2.0))
    a = s.boxes()[0]
    assert a["held"] and a["z"] > 1.5                    # lifted with the hand
    s.step(50, *steps_to(s, 5, -3, 2.0, -90, 45))
    a = s.boxes()[0]
    assert (a["x"], a["y"]) == (pytest.approx(5, abs=0.05), pytest.approx(-3, abs=0.05))
    # roll +45 turns the grip line clockwise seen from above (Figure 32)
    base_deg = kin.backward_solution(5, -3, 2, -90, 45)[0]
    assert (a["rotation_deg"] - (base_deg - 45) + 180) % 360 - 180 == pytest.approx(0, abs=0.5)
    # Lowering onto B: the carried box stops on B's top (the motors stall).
    call = s.step(50, *steps_to(s, 5, -3, 0.7, -90, 45))
    assert sum(call.stalled) > 0
    s.step(50, 0, 0, 0, 0, 0, 100)                       # open: release
    a, b = s.boxes()
    assert not a["held"]
    assert a["z"] == pytest.approx(b["top"])             # stacked on B


def test_release_in_the_air_drops_to_the_table(world_session):
    s = world_session
    s.step(50, *steps_to(s, 5, 0, 0.2))
    s.close(50)
    s.step(50, *steps_to(s, 6, 2, 2.0))
    s.step(50, 0, 0, 0, 0, 0, 100)
    a = s.boxes()[0]
    assert not a["held"] and a["z"] == 0.0


def test_a_narrow_hand_stalls_on_the_box_top():
    world = build_world([parse_box_spec("A=5,0,1.5,1.5,0.4")])
    s = ArmSession(world=world, pose=ArmPose.from_fingertip(5, 0, 1.0, -90, 0))
    call = s.step(50, *steps_to(s, 5, 0, 0.2))
    assert sum(call.stalled) > 0
    assert s.pose()["fingertip_in"]["z"] >= 0.4 - 0.01


@pytest.mark.parametrize("boxes, match", [
    (["A=5,0,1,1,1", "B=5.5,0,1,1,1,0,0"], "overlaps"),
    (["A=5,0,1,1,1,0,2"], "floats"),
    (["A=5,0,1,0,1"], "size y"),
    (["A=5,0,1,1,1", "A=8,0,1,1,1"], "two boxes"),
])
def test_bad_worlds(boxes, match):
    with pytest.raises(UserError, match=match):
        build_world([parse_box_spec(b, index=i) for i, b in enumerate(boxes)])


def test_boxes_given_without_z_stack():
    w = build_world([parse_box_spec("A=5,0,1,1,1"), parse_box_spec("B=5.2,0,1,1,0.5")])
    assert w.boxes[1].z == 1.0


@pytest.mark.parametrize("text", ["5,0,1", "5,0,x,1,1", "=5,0,1,1,1", "5,0,1,1,1,nan"])
def test_bad_box_specs(text):
    with pytest.raises(UserError, match="--box"):
        parse_box_spec(text)


def test_world_file(tmp_path):
    path = tmp_path / "w.json"
    path.write_text(json.dumps({"boxes": [{"name": "A", "x": 6, "y": 2, "size": [1, 1, 1]},
                                          {"x": 6, "y": 2, "size": [1, 1, 1]}]}))
    w = load_world_file(str(path))
    assert [b.z for b in w.boxes] == [0.0, 1.0]
    toml = tmp_path / "w.toml"
    toml.write_text('[[boxes]]\nname = "C"\nx = 6\ny = -2\nsize = [1, 2, 0.5]\n'
                    'rotation_deg = 30\n')
    assert load_world_file(str(toml)).boxes[0].rotation_deg == 30
    bad = tmp_path / "bad.json"
    bad.write_text('{"boxes": [{"x": 1}]}')
    with pytest.raises(UserError, match="box 1: missing"):
        load_world_file(str(bad))


def test_start_pose_inside_a_box_is_refused():
    world = World([Box("A", 5, 0, 0.5, 0.5, 2.0)])
    with pytest.raises(ValueError, match="inside a box"):
        MiniMoverArm(world=world, pose=ArmPose.from_fingertip(5, 0.3, 1.0, -90, 0))


# -- world_from: the --world FILE and --box SPEC options of every command ----

def test_world_from_nothing_is_the_bare_table():
    from peripherals.world import world_from
    assert world_from(None, ()) is None


def test_world_from_a_file_then_boxes_numbered_after_it(tmp_path):
    import json

    from peripherals.world import world_from
    path = tmp_path / "w.json"
    path.write_text(json.dumps({"boxes": [{"name": "A", "x": 6, "y": 2, "size": [1, 1, 1]}]}))
    world = world_from(str(path), ["7,-3,1,1,1"])
    assert [b.name for b in world.boxes][0] == "A" and len(world.boxes) == 2
    # a spec box standing on the file's box is stacked on it
    stacked = world_from(str(path), ["6,2,1,1,1"])
    assert stacked.boxes[1].z == stacked.boxes[0].top


def test_world_from_a_bad_box_names_the_option():
    from emu.common.errors import UserError
    from peripherals.world import world_from
    with pytest.raises(UserError, match="--box"):
        world_from(None, ["1,2,3"])
