"""The world model: one place per object, all-or-nothing changes with their own codes, its YAML form,
its images in the planning scene and the Locations Manager, and its atomic file."""

import numpy as np
import pytest
from conftest import ROOT

from manipulation_framework.actions.world_file import (
    boxes_from_list,
    object_from_dict,
    slots_from_list,
    world_state_from_dict,
    world_state_to_dict,
)
from manipulation_framework.actions.world_model import WorldModel
from manipulation_framework.actions.world_state import BoxState, Retreat
from manipulation_framework.actions.world_sync import (
    DamagedWorldModelError,
    GripperLinks,
    WorldSync,
    grasp_name,
    load_world,
    open_world_model,
    slot_name,
)
from manipulation_framework.locations.manager import LocationsManager
from manipulation_framework.model.codes import Code, code_for
from manipulation_framework.model.errors import ConfigError, ManipulationError
from manipulation_framework.model.geometry import Pose, transform
from manipulation_framework.model.shapes import Box
from manipulation_framework.model.world_model import Location, Slot, WorldObject
from manipulation_framework.model.yaml_file import read_yaml
from manipulation_framework.robot.body import RobotBody
from manipulation_framework.scene.acm import default_allowed
from manipulation_framework.scene.planning_scene import PlanningScene

MISSION = ROOT / "config" / "cells" / "ur10" / "mission.yaml"


def world():
    return world_state_from_dict(read_yaml(MISSION)["world"], str(MISSION))


def refused(call, code, *words):
    with pytest.raises(ManipulationError) as info:
        call()
    assert code_for(info.value) == code, f"{code_for(info.value).name}: {info.value}"
    for word in words:
        assert word.lower() in str(info.value).lower(), str(info.value)


def cube(name, grasps=None):
    grasps = world().objects["cube_1"].object.grasps if grasps is None else grasps
    return WorldObject(name, "cube", grasps, ((Box((0.04, 0.04, 0.04)), np.eye(4)),))


def test_the_mission_world_loads_with_one_place_per_object():
    state = world()
    assert sorted(state.boxes) == ["box_a", "box_b"] and len(state.objects) == 6
    assert [o.object.name for o in state.in_box("box_a")] == ["bolt_1", "cube_1", "cube_2"]
    assert state.slots["conveyor"].slot.size < 0 and state.groups["tray"] == ("tray_0", "tray_1", "tray_2")
    assert all(len(o.object.grasps) == 4 and o.object.shapes for o in state.objects.values())
    # the form it is saved in reads back to the same world
    again = world_state_from_dict(world_state_to_dict(state))
    assert sorted(again.objects) == sorted(state.objects)
    assert np.allclose(again.objects["cube_1"].pose, state.objects["cube_1"].pose)


def test_bad_world_files_name_the_entry():
    data = read_yaml(MISSION)["world"]
    bad = dict(data, objects=[{**data["objects"][0], "box": "box_z"}])
    with pytest.raises(ConfigError, match=r"objects\[0\]\.box: unknown box 'box_z'"):
        world_state_from_dict(bad)
    bad = dict(data, objects=[{**data["objects"][0], "slot": "tray_0"}])
    with pytest.raises(ConfigError, match="one place"):
        world_state_from_dict(bad)
    with pytest.raises(ConfigError, match="unknown key"):
        world_state_from_dict({"bins": []})


def test_changes_are_all_or_nothing_with_their_own_codes():
    model = WorldModel(world())
    before = model.snapshot()
    refused(lambda: model.add_objects("box_z", [(cube("c9"), np.eye(4))]), Code.UNKNOWN_BOX, "box_z")
    refused(lambda: model.add_objects("box_a", [(cube("cube_1"), np.eye(4))]), Code.DUPLICATE_NAME, "cube_1")
    refused(
        lambda: model.add_objects("box_a", [(cube("c9"), np.eye(4)), (cube("c9"), np.eye(4))]),
        Code.DUPLICATE_NAME,
        "twice",
    )
    refused(
        lambda: model.add_objects("box_a", [(WorldObject("flat", "cube"), np.eye(4))]), Code.INVALID_OBJECT, "no shapes"
    )
    refused(lambda: model.remove_boxes(["box_a"]), Code.BOX_NOT_EMPTY, "cube_1")
    refused(lambda: model.put("cube_1", "tray_0", np.eye(4)), Code.NOTHING_HELD)
    refused(lambda: model.remove_object_from_slot("cube_1"), Code.UNKNOWN_SLOT, "not in a slot")
    assert model.snapshot() is before
    model.take("cube_1")
    refused(lambda: model.take("cube_2"), Code.ALREADY_HOLDING, "cube_1")
    refused(lambda: model.remove_objects(["cube_1"]), Code.OBJECT_ATTACHED, "gripper")
    model.put("cube_1", "tray_0", transform(None, (0.3, -0.45, 0.82)))
    state = model.snapshot()
    assert state.objects["cube_1"].slot == "tray_0" and not state.slots["tray_0"].free
    model.take("cube_2")
    refused(lambda: model.put("cube_2", "tray_0", np.eye(4)), Code.FULL, "full")
    model.put("cube_2", "conveyor", np.eye(4))  # infinite: it leaves the world, counted
    state = model.snapshot()
    assert "cube_2" not in state.objects and state.slots["conveyor"].placed == 1 and state.slots["conveyor"].free
    model.remove_object_from_slot("cube_1")
    assert state.slots["tray_0"].objects == ("cube_1",) and model.snapshot().slots["tray_0"].free


def test_a_failing_on_change_leaves_the_old_state():
    def broken(old, new):
        raise OSError("disk full")

    model = WorldModel(world(), broken)
    before = model.snapshot()
    with pytest.raises(OSError):
        model.take("cube_1")
    assert model.snapshot() is before


@pytest.fixture
def synced(ur10_cell, tmp_path):
    body = RobotBody(ur10_cell.model)
    scene = PlanningScene(body, default_allowed(body, ur10_cell.urdf, srdf=ur10_cell.disabled_collisions, samples=300))
    locations = LocationsManager(scene, ur10_cell.groups)
    path = tmp_path / "world_model.yaml"
    sync = WorldSync(
        scene, locations, GripperLinks("gripper_tcp", ("gripper_left_finger", "gripper_right_finger")), path
    )
    state = world()
    sync(world_state_from_dict({}), state)
    return WorldModel(state, sync), scene, locations, path


def test_the_world_model_is_mirrored_in_the_scene_the_locations_and_the_file(synced):
    model, scene, locations, path = synced
    assert sorted(scene.object_ids()) == sorted(model.snapshot().objects)
    names = locations.names()
    assert grasp_name("cube_1", 0) in names and slot_name("tray_0") in names and slot_name("conveyor") in names
    # taken: attached to the gripper link, its grasps kept where it was taken (the pick leaves along
    # them), the file says so
    model.take("cube_1")
    assert "cube_1" in scene.snapshot().attached and "cube_1" not in scene.object_ids()
    assert grasp_name("cube_1", 0) in locations.names()
    assert load_world(path).state.objects["cube_1"].held
    model.put("cube_1", "tray_0", transform(None, (0.3, -0.45, 0.822)))
    assert "cube_1" in scene.object_ids() and not scene.snapshot().attached
    # placed in a single slot: its grasps follow it there (a pick can take it back)
    assert np.allclose(locations.get(grasp_name("cube_1", 0)).location.pose.position, [0.3, -0.45, 0.822], atol=1e-9)
    assert np.allclose(scene.get_object("cube_1").pose[:3, 3], [0.3, -0.45, 0.822])
    saved = load_world(path).state
    assert saved.objects["cube_1"].slot == "tray_0" and saved.slots["tray_0"].placed == 1
    # a box with walls appears as a scene object; an unreachable grasp is left out, not an error
    far = transform(None, (3.0, 0.0, 0.82))
    model.add_boxes(
        [BoxState("far_box", Location("far_box", "world", Pose((3.0, 0, 0.8))), ((Box((0.2, 0.2, 0.02)), np.eye(4)),))]
    )
    far_cube = WorldObject(
        "far_cube", "cube", world().objects["cube_3"].object.grasps, ((Box((0.04, 0.04, 0.04)), np.eye(4)),)
    )
    model.add_objects("far_box", [(far_cube, far)])
    assert "box/far_box" in scene.object_ids() and "far_cube" in scene.object_ids()
    assert not any(n.startswith("far_cube/") for n in locations.names())


def test_a_slot_location_and_group_can_be_added_and_removed(synced):
    model, scene, locations, _ = synced
    slot = Slot("shelf_0", 2, Location("shelf_0", "world", Pose((0.35, 0.3, 0.9), (1.0, 0, 0, 0))))
    model.add_slots_groups({"shelf": [slot]})
    assert slot_name("shelf_0") in locations.names()
    refused(lambda: model.add_slots("ghost", [slot]), Code.UNKNOWN_SLOT, "ghost")
    model.remove_slots_groups(["shelf"])
    assert slot_name("shelf_0") not in locations.names() and "shelf" not in model.snapshot().groups


@pytest.fixture
def reopen(ur10_cell, tmp_path):
    """Opens the world model of tmp_path/world_model.yaml on a new scene, as a restarted node does."""
    body = RobotBody(ur10_cell.model)
    allowed = default_allowed(body, ur10_cell.urdf, srdf=ur10_cell.disabled_collisions, samples=300)
    path = tmp_path / "world_model.yaml"

    def opened(fingerprint="", joints=None, discard=False):
        scene = PlanningScene(body, allowed)
        if joints:
            scene.set_robot_state(joints)
        sync = WorldSync(
            scene,
            LocationsManager(scene, ur10_cell.groups),
            GripperLinks("gripper_tcp", ("gripper_left_finger", "gripper_right_finger")),
            path,
        )
        model, source = open_world_model(sync, world(), fingerprint=fingerprint, discard_damaged=discard)
        return scene, sync, model, source

    return opened, path


def test_a_file_of_another_configuration_is_set_aside_and_the_initial_world_used(reopen, tmp_path):
    opened, path = reopen
    _, sync, model, source = opened("a")
    assert source == "initial world"
    model.take("cube_1")
    sync.user = {"locations": [{"name": "extra", "frame": "world", "pose": [0.5, 0, 1, 0, 0, 0, 1]}]}
    sync.save()
    # the same configuration: resumed, with the user's additions
    _, sync, model, source = opened("a")
    assert source.startswith("resumed") and model.snapshot().held().object.name == "cube_1"
    assert sync.user["locations"][0]["name"] == "extra"
    # another configuration: the configuration wins, the old file is kept beside it
    _, sync, model, source = opened("b")
    assert "configuration changed" in source and model.snapshot().held() is None and not sync.user
    assert [p.name for p in tmp_path.iterdir() if "old-config" in p.name]


@pytest.mark.parametrize(
    "text, where, words",
    [
        ("boxes: [unclosed", ":1:17:", "not valid YAML"),
        ("boxes: []\nobjects:\n\t- name: x\n", ":3:1:", "tab in the indentation"),
        ("boxes: []\nboxes: []\n", ":2:1:", "given twice"),
        (
            "boxes:\n  - name: a\n    location: {frame: world, pose: [0, 0, nan, 0, 0, 0, 1]}\n",
            ":3:30:",
            "boxes[0].location.pose",
        ),
    ],
)
def test_a_damaged_file_is_refused_naming_its_line_and_kept_unless_told_to_set_it_aside(
    reopen, tmp_path, text, where, words
):
    opened, path = reopen
    path.write_text(text)
    with pytest.raises(DamagedWorldModelError) as info:
        opened("b")
    message = str(info.value)
    assert f"{path}{where}" in message and words in message and "discard_damaged_world_model" in message, message
    assert path.read_text() == text and len(list(tmp_path.iterdir())) == 1  # left as it was, nothing else written
    # told to: set aside (kept beside it) and the initial world used, said in one line
    _, sync, model, source = opened("b", discard=True)
    assert "damaged" in source and model.snapshot().objects["cube_1"].box == "box_a"
    kept = [p for p in tmp_path.iterdir() if "damaged" in p.name]
    assert len(kept) == 1 and kept[0].read_text() == text


def test_a_held_object_is_restored_where_the_gripper_holds_it_whatever_the_robot_state(reopen):
    opened, _ = reopen
    scene, _, model, _ = opened(joints={"shoulder_pan_joint": 0.3, "wrist_3_joint": 0.2})
    model.take("cube_1")
    held_at = scene.snapshot().attached["cube_1"].object.pose  # link -> object
    # restarted with the robot elsewhere (the node has no /joint_states yet): the same grip
    scene, _, model, _ = opened(joints={"shoulder_pan_joint": -1.0})
    assert model.snapshot().held().object.name == "cube_1"
    assert np.allclose(scene.snapshot().attached["cube_1"].object.pose, held_at, atol=1e-9)


def test_requests_the_world_model_files_would_refuse_get_their_own_codes_and_change_nothing():
    model = WorldModel(world())
    before = model.snapshot()
    refused(lambda: model.add_objects("box_a", [(cube("c9", grasps=()), np.eye(4))]), Code.INVALID_OBJECT, "no grasps")
    spot = Location("s", "world", Pose((0.3, 0.4, 0.84)))
    refused(lambda: model.add_slots("tray", [Slot("s", 0, spot)]), Code.INVALID_REQUEST, "size")
    assert model.snapshot() is before
    # the services parse their entries with the files' own functions: the same refusals, the same codes
    cases = [
        (lambda: slots_from_list([{"name": "s", "size": 0}], "slots"), Code.INVALID_REQUEST, "slots[0]: size"),
        (lambda: slots_from_list([{"name": "s", "size": "big"}], "slots"), Code.INVALID_REQUEST, "slots[0].size"),
        (
            lambda: object_from_dict({"name": "c", "type": "cube", "box": "box_a"}, {}, "objects[0]"),
            Code.INVALID_OBJECT,
            "needs shapes",
        ),
        (
            lambda: object_from_dict(
                {"name": "c", "type": "t", "box": "box_a", "shapes": [{"box": [0.1, 0.1, 0.1]}]}, {}, "objects[0]"
            ),
            Code.INVALID_OBJECT,
            "no grasps",
        ),
        (
            lambda: object_from_dict(
                {"name": "c", "type": "cube", "box": "box_a", "shapes": [{"box": [0.1, -1, 0.1]}]}, {}, "objects[0]"
            ),
            Code.INVALID_OBJECT,
            "positive",
        ),
        (
            lambda: boxes_from_list([{"name": "b", "location": {"pose": [0, 0, 0, 0, 0, 0, 0]}}], "boxes"),
            Code.INVALID_GOAL_CONSTRAINTS,
            "boxes[0].location.pose",
        ),
    ]
    for call, code, words in cases:
        refused(call, code, words)


def test_objects_that_leave_the_world_model_are_remembered_with_where_they_were_last(tmp_path):
    model = WorldModel(world())
    model.take("cube_1")
    model.put("cube_1", "conveyor", np.eye(4))
    model.remove_objects(["bolt_1"])
    model.reset_boxes()
    state = model.snapshot()
    assert state.where("cube_1") == "not in the world model: placed on slot 'conveyor' (infinite: carried away)"
    assert state.where("bolt_1") == "not in the world model: removed by remove_objects from box 'box_a'"
    assert state.where("cube_2") == "not in the world model: removed by reset_boxes from box 'box_a'"
    assert "never was" in state.where("nothing")
    again = world_state_from_dict(world_state_to_dict(state))  # kept in the file too
    assert again.departed == state.departed
    refused(lambda: model.take("cube_1"), Code.INVALID_OBJECT_NAME, "placed on slot 'conveyor'")


def test_two_grippers_hold_one_object_each_with_a_retreat_each_and_the_file_keeps_both():
    model = WorldModel(world())
    model.take("cube_1", 0.04, "left_tcp")
    model.take("bolt_2", 0.03, "right_tcp")
    state = model.snapshot()
    assert state.held("left_tcp").object.name == "cube_1" and state.held("right_tcp").object.name == "bolt_2"
    refused(lambda: model.take("cube_2", 0.04, "left_tcp"), Code.ALREADY_HOLDING, "cube_1")
    model.set_retreat(Retreat("cube_1/grasp0", 1, (("left_tcp", "cube_1"),), "left_tcp"))
    model.set_retreat(Retreat("tray_0", 0, (), "right_tcp"))
    model.set_retreat(None, "right_tcp")  # the right arm left its slot: the left one's retreat stays
    state = model.snapshot()
    assert state.retreat_of("left_tcp").location == "cube_1/grasp0" and state.retreat_of("right_tcp") is None
    again = world_state_from_dict(world_state_to_dict(state))
    assert again.held("right_tcp").object.name == "bolt_2" and again.held("right_tcp").gripper == "right_tcp"
    assert again.retreats == state.retreats
    model.reconcile("", gripper="left_tcp")  # the left gripper holds nothing after all: its object and retreat go
    state = model.snapshot()
    assert state.held("left_tcp") is None and state.retreat_of("left_tcp") is None
    assert state.held("right_tcp").object.name == "bolt_2" and "cube_1" not in state.objects
    bad = world_state_to_dict(state)
    bad["objects"] = [dict(o, gripper="right_tcp") if o["name"] == "cube_2" else o for o in bad["objects"]]
    with pytest.raises(ConfigError, match=r"gripper: only a held object has a gripper"):
        world_state_from_dict(bad)
