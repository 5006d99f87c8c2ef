"""The Action Manager on the simulated cell, in process: pick by name and by type, place with slot
capacities, preemption mid-pick and mid-place, a missed grasp, every bad input with its own code
and nothing changed, YAML and Python actions added by configuration alone."""

import threading
import time

import numpy as np
import pytest
from conftest import ROOT, arm_speed, demo_stack

from manipulation_framework.actions.manager import load_actions
from manipulation_framework.actions.world_file import world_state_to_dict
from manipulation_framework.actions.world_state import BoxState
from manipulation_framework.model.codes import Code
from manipulation_framework.model.errors import ConfigError
from manipulation_framework.model.geometry import Pose, transform
from manipulation_framework.model.shapes import Box
from manipulation_framework.model.world_model import Location, WorldObject
from manipulation_framework.model.yaml_file import read_yaml
from manipulation_framework.scene.objects import make_object
from manipulation_framework.skills.base import SkillStatus

CONFIG = ROOT / "config"
MISSION = CONFIG / "cells" / "ur10" / "mission.yaml"
ACTIONS = CONFIG / "cells" / "ur10" / "actions.yaml"


@pytest.fixture
def stack(ur10_cell, tmp_path):
    s = demo_stack(ur10_cell, tmp_path)
    yield s
    s.close()


def contents(stack):
    """What the scene holds (the robot's joints aside: skills copy them in before they plan)."""
    s = stack.scene.snapshot()
    return {k: id(v) for k, v in s.world.items()}, {k: id(v) for k, v in s.attached.items()}, s.allowed


def unchanged(stack, call, code, *words):
    """`call` returns a failed result with `code` whose message names `words`; the world model and the
    scene stay as they were."""
    world, scene = world_state_to_dict(stack.world.snapshot()), contents(stack)
    result = call()
    assert result.code == code, f"{result.code.name}: {result.message}"
    assert not result and result.status is SkillStatus.FAILED
    for word in words:
        assert word.lower() in result.message.lower(), result.message
    assert world_state_to_dict(stack.world.snapshot()) == world
    assert contents(stack) == scene
    return result


def test_pick_by_name_then_by_type_and_place_into_single_and_infinite_slots(stack):
    run = stack.actions.run
    picked = run("pick", {"object_names": ["cube_1"]})
    assert picked, picked.message
    assert (picked.object, picked.object_type, picked.box) == ("cube_1", "cube", "box_a")
    assert picked.grasp.startswith("cube_1/grasp") and picked.planning_time > 0 and picked.path_length > 0
    held = stack.world.snapshot().held()
    assert held.object.name == "cube_1" and not held.box
    assert "cube_1" in stack.scene.snapshot().attached and stack.cell.world.held().name == "cube_1"
    phases = [o.skill for o in picked.skills]
    assert phases == ["gripper", "move_to", "move_to", "gripper", "move_to"]

    placed = run("place", {"slots_group_names": ["tray"]})
    assert placed, placed.message
    state = stack.world.snapshot()
    assert placed.slot in state.groups["tray"] and state.slots[placed.slot].objects == ("cube_1",)
    assert state.objects["cube_1"].slot == placed.slot and state.held() is None
    # the scene holds it where the gripper let go, at the slot, and the simulated object agrees
    slot_pose = state.slots[placed.slot].slot.location.pose.matrix()
    in_scene = stack.scene.get_object("cube_1").pose
    assert np.linalg.norm(in_scene[:3, 3] - slot_pose[:3, 3]) < 0.002
    assert np.linalg.norm(stack.cell.world.get("cube_1").pose[:3, 3] - in_scene[:3, 3]) < 0.002

    bolt = run("pick", {"object_types": ["bolt"], "box_names": ["box_b"]})
    assert bolt and bolt.object in ("bolt_2", "bolt_3") and bolt.box == "box_b", bolt.message
    onto = run("place", {"slots_group_names": ["conveyor"]})
    assert onto and onto.slot == "conveyor", onto.message
    state = stack.world.snapshot()
    assert bolt.object not in state.objects and state.slots["conveyor"].placed == 1 and state.slots["conveyor"].free
    assert bolt.object not in stack.scene.object_ids()  # carried away: no longer an obstacle
    assert arm_speed(stack) < 0.01


def test_a_full_group_is_FULL_and_a_bin_slot_takes_its_capacity(ur10_cell, tmp_path):
    world = read_yaml(MISSION)["world"]
    tray = world["slots_groups"][0]["slots"]
    # two of the tray's single slots already hold a cube; the third becomes a bin of two
    world["objects"] += [
        {"name": f"old_{k}", "type": "cube", "slot": tray[k]["name"], "pose": tray[k]["location"]["pose"]}
        for k in (0, 1)
    ]
    world["objects"] = [o for o in world["objects"] if o["name"] not in ("cube_2", "bolt_1")]
    tray[2]["size"] = 2
    stack = demo_stack(ur10_cell, tmp_path, world=world)
    try:
        for _ in range(2):
            assert stack.actions.run("pick", {"object_types": ["cube"]})
            placed = stack.actions.run("place", {"slots_group_names": ["tray"]})
            assert placed and placed.slot == "tray_2", placed.message
        bin_slot = stack.world.snapshot().slots["tray_2"]
        assert len(bin_slot.objects) == 2 and bin_slot.placed == 2 and not bin_slot.free
        assert not set(bin_slot.objects) & set(stack.scene.object_ids())  # in a bin: counted, not obstacles
        assert stack.actions.run("pick", {"object_types": ["bolt"]})
        unchanged(stack, lambda: stack.actions.run("place", {"slots_group_names": ["tray"]}), Code.FULL, "tray")
        assert stack.world.snapshot().held() is not None  # still held: the place was refused before moving
        assert stack.actions.run("place", {"slot_names": ["conveyor"]})
    finally:
        stack.close()


def cancel_when(stack, name, params, phase):
    """Runs an action, cancels it once it reports `phase` and the arm moves; its result and the phases."""
    cancel, phases, out = threading.Event(), [], {}

    def watch(p):
        phases.append(p)

    worker = threading.Thread(target=lambda: out.update(r=stack.actions.run(name, params, cancel, watch)))
    worker.start()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (phases and phases[-1] == phase and arm_speed(stack) > 0.05):
        time.sleep(0.005)
    cancel.set()
    worker.join(60)
    return out["r"], phases


def test_preemption_mid_pick_and_mid_place_stops_the_arm_and_keeps_the_world_consistent(stack):
    before = stack.world.snapshot()
    result, phases = cancel_when(stack, "pick", {"object_names": ["cube_1"]}, "going to the approach")
    assert result.status is SkillStatus.PREEMPTED and result.code == Code.PREEMPTED, result.message
    assert "going to the approach" in result.message and phases[:3] == [
        "opening the gripper",
        "choosing the grasp",
        "going to the approach",
    ]
    time.sleep(0.3)
    assert arm_speed(stack) < 0.01
    state = stack.world.snapshot()
    assert state.objects == before.objects and state.held() is None and not stack.scene.snapshot().attached

    assert stack.actions.run("pick", {"object_names": ["cube_1"]})  # the same pick, from where it stopped
    result, _ = cancel_when(stack, "place", {"slots_group_names": ["tray"]}, "going to the approach")
    assert result.status is SkillStatus.PREEMPTED, result.message
    time.sleep(0.3)
    assert arm_speed(stack) < 0.01
    state = stack.world.snapshot()
    assert state.held().object.name == "cube_1" and all(not s.objects for s in state.slots.values())
    assert "cube_1" in stack.scene.snapshot().attached
    placed = stack.actions.run("place", {"slots_group_names": ["tray"]})
    assert placed, placed.message


def test_bad_input_gets_its_own_code_and_changes_nothing(stack):
    run = stack.actions.run
    unchanged(stack, lambda: run("pick", {"object_names": ["cube_9"]}), Code.INVALID_OBJECT_NAME, "cube_9", "cube_1")
    unchanged(stack, lambda: run("pick", {"object_types": ["sphere"]}), Code.NO_OBJECTS_FOUND, "sphere", "bolt")
    unchanged(stack, lambda: run("pick", {"box_names": ["box_z"]}), Code.UNKNOWN_BOX, "box_z", "box_a")
    unchanged(stack, lambda: run("pick", {"object_names": ["cube_1"], "box_names": ["box_b"]}), Code.NO_OBJECTS_FOUND)
    unchanged(stack, lambda: run("pick", {"object_names": ["cube\n1"]}), Code.INVALID_NAME, "control")
    unchanged(stack, lambda: run("pick", {"object_nmes": ["cube_1"]}), Code.INVALID_REQUEST, "object_nmes")
    unchanged(stack, lambda: run("place", {"slots_group_names": ["tray"]}), Code.NOTHING_HELD)
    unchanged(stack, lambda: run("fly", {}), Code.UNKNOWN_ACTION, "fly", "pick", "screw")
    unchanged(stack, lambda: run("screw", {}), Code.INVALID_REQUEST, "location")
    unchanged(stack, lambda: run("screw", {"location": "screw_spot", "torque": 3}), Code.INVALID_REQUEST, "torque")
    unchanged(stack, lambda: run("go_to", {"location_names": ["nowhere"]}), Code.UNKNOWN_NAME, "nowhere")
    unchanged(stack, lambda: run("go_to", {}), Code.INVALID_REQUEST, "no location")
    unchanged(
        stack, lambda: run("pick", {"object_names": ["cube_1"], "property_exec_id": "squeeze"}), Code.INVALID_REQUEST
    )
    # an empty box, and a box whose objects are out of reach
    empty = BoxState("empty", Location("empty", "world", Pose((0.5, 0.0, 0.8))))
    far = BoxState("far", Location("far", "world", Pose((3.0, 0.0, 0.8))))
    stack.world.add_boxes([empty, far])
    cube = stack.world.snapshot().objects["cube_1"].object
    stack.world.add_objects(
        "far", [(WorldObject("far_cube", "cube", cube.grasps, cube.shapes), transform(None, (3, 0, 0.82)))]
    )
    unchanged(stack, lambda: run("pick", {"box_names": ["empty"]}), Code.NO_OBJECTS_FOUND, "empty")
    unchanged(stack, lambda: run("pick", {"box_names": ["far"]}), Code.NO_REACHABLE_GRASP, "far_cube")
    unchanged(stack, lambda: run("pick", {"object_names": ["cube_1"], "tool_id": "vacuum"}), Code.NO_REACHABLE_GRASP)
    # holding: a second pick is refused; place names a slot that does not exist, or another object
    assert run("pick", {"object_names": ["cube_1"]})
    unchanged(stack, lambda: run("pick", {"object_types": ["cube"]}), Code.ALREADY_HOLDING, "cube_1")
    unchanged(stack, lambda: run("place", {"slot_names": ["tray_9"]}), Code.UNKNOWN_SLOT, "tray_9")
    unchanged(stack, lambda: run("place", {"slots_group_names": ["shelf"]}), Code.UNKNOWN_SLOT, "shelf")
    unchanged(stack, lambda: run("place", {}), Code.INVALID_REQUEST, "slots_group_names")
    unchanged(stack, lambda: run("place", {"object_name": "cube_2", "slot_names": ["tray_0"]}), Code.NOTHING_HELD)


def test_a_grasp_that_closes_on_nothing_is_GRASP_FAILED_and_nothing_is_taken(stack):
    # the world model believes in a cube the simulated world does not have
    cube = stack.world.snapshot().objects["cube_1"].object
    ghost = WorldObject("ghost", "cube", cube.grasps, cube.shapes)
    stack.world.add_objects("box_a", [(ghost, transform(None, (0.42, 0.30, 0.82)))])
    before = world_state_to_dict(stack.world.snapshot())
    result = stack.actions.run("pick", {"object_names": ["ghost"]})
    assert result.code == Code.GRASP_FAILED and "closed on nothing" in result.message, result.message
    assert world_state_to_dict(stack.world.snapshot()) == before and not stack.scene.snapshot().attached
    assert stack.cell.world.held() is None
    assert (
        stack.skills.context.joint_states.positions(["gripper_finger_joint"])[0] > 0.069
    )  # open again (70 mm a finger)
    assert [o.skill for o in result.skills][-2:] == ["gripper", "move_to"]  # opened, backed out
    assert arm_speed(stack) < 0.01


def test_a_grasp_whose_straight_line_in_is_blocked_is_not_chosen(ur10_cell, tmp_path):
    actions = {**read_yaml(ACTIONS)["actions"], "grasp_selection": "first"}  # grasp 0 is tried first
    stack = demo_stack(ur10_cell, tmp_path, actions=actions)
    try:
        # two posts beside cube_1 along x: the fingers of grasp 0 (closing along x) come down on them,
        # those of grasp 1 (turned 90 degrees) clear them; the approaches above are free
        posts = [
            make_object(f"post_{i}", [(Box((0.01, 0.01, 0.06)), np.eye(4))], transform(None, (x, 0.36, 0.83)))
            for i, x in enumerate((0.425, 0.575))
        ]
        stack.scene.add_objects(posts)
        picked = stack.actions.run("pick", {"object_names": ["cube_1"]})
        assert picked, picked.message
        assert picked.grasp == "cube_1/grasp1", picked.grasp  # grasp 0's lines were checked, not tried
        assert all(picked.skills), [o.message for o in picked.skills if not o]
        assert picked.planning_time > sum(o.planning_time for o in picked.skills)  # the checks count
        assert stack.world.snapshot().held().object.name == "cube_1"
    finally:
        stack.close()


def test_the_mission_world_survives_a_restart_with_the_object_in_the_gripper(ur10_cell, tmp_path):
    stack = demo_stack(ur10_cell, tmp_path)
    try:
        assert stack.actions.run("pick", {"object_names": ["bolt_1"]})
    finally:
        stack.close()
    again = demo_stack(ur10_cell, tmp_path)  # the same world model file: resumed
    try:
        state = again.world.snapshot()
        assert state.held().object.name == "bolt_1" and "bolt_1" not in state.boxes["box_a"].name
        assert "bolt_1" in again.scene.snapshot().attached and "bolt_1" not in again.scene.object_ids()
        assert sorted(o.object.name for o in state.in_box("box_a")) == ["cube_1", "cube_2"]
    finally:
        again.close()


def test_actions_added_by_configuration_alone_run(ur10_cell, tmp_path):
    actions = read_yaml(ACTIONS)["actions"]
    home = actions["home"]
    turned = [home[0] + 0.4, *home[1:]]
    actions["custom"]["wave"] = {
        "parameters": {"angle": 0.4},
        "steps": [
            {"phase": "out", "skill": "move_joints", "params": {"joints": turned}},
            {"phase": "pause", "skill": "wait", "params": {"duration": 0.05}},
            {"phase": "back", "skill": "move_joints", "params": {"joints": home}},
        ],
    }
    actions["python"] = {"report": "custom_action_example:ReportHeld"}
    stack = demo_stack(ur10_cell, tmp_path, actions=actions)
    try:
        phases = []
        waved = stack.actions.run("wave", {}, feedback=phases.append)
        assert waved and phases == ["out", "pause", "back"], waved.message
        assert [o.skill for o in waved.skills] == ["move_joints", "wait", "move_joints"]
        reported = stack.actions.run("report", {"prefix": "holding"})
        assert reported and reported.message == "holding nothing", reported.message
        assert "wave" in stack.actions.actions() and "report" in stack.actions.actions()
    finally:
        stack.close()


#: the keys an actions section cannot do without
BASICS = {"group": "manipulator", "links": {"link": "gripper_tcp"}}


def test_the_group_and_the_held_objects_link_are_required_by_key():
    with pytest.raises(ConfigError, match=r"actions\.group: required"):
        load_actions({"links": {"link": "gripper_tcp"}})
    with pytest.raises(ConfigError, match=r"actions\.links\.link: required"):
        load_actions({"group": "manipulator"})


@pytest.mark.parametrize(
    "custom, words",
    [
        ({"bad": {"steps": [{"skill": "teleport"}]}}, ["actions.custom.bad.steps[0].skill", "teleport", "move_to"]),
        (
            {"bad": {"steps": [{"skill": "move_to", "params": {"speed": 2}}]}},
            ["actions.custom.bad.steps[0].params", "speed", "location"],
        ),
        ({"bad": {"steps": [{"skill": "wait", "params": {"duration": "$time"}}]}}, ["$time", "parameters"]),
        ({"bad": {"steps": []}}, ["at least one step"]),
        ({"pick": {"steps": [{"skill": "wait"}]}}, ["built-in"]),
        ({"bad": {"stepz": []}}, ["stepz"]),
    ],
)
def test_a_custom_action_with_an_unknown_skill_or_parameter_is_refused_at_load(custom, words):
    with pytest.raises(ConfigError) as info:
        load_actions({**BASICS, "custom": custom}, "actions")
    for word in words:
        assert word in str(info.value), str(info.value)


def test_python_actions_must_name_an_action_class():
    with pytest.raises(ConfigError, match=r"actions.python.x: cannot load 'no_such_module:X'"):
        load_actions({**BASICS, "python": {"x": "no_such_module:X"}})
    with pytest.raises(ConfigError, match="not an Action subclass"):
        load_actions({**BASICS, "python": {"x": "json:dumps"}})
