"""Requests are refused at the door with their own code and a message that names the problem,
and a refused request changes nothing (issue 11: names, frames, phases, objects, meshes, seeds)."""

import math
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from manipulation_framework.locations.declarations import declarations_from_dict
from manipulation_framework.locations.manager import LocationsManager
from manipulation_framework.model.codes import Code, code_for
from manipulation_framework.model.errors import ManipulationError
from manipulation_framework.model.geometry import Pose, normalized_quaternion, quaternion_to_matrix, transform
from manipulation_framework.model.names import MAX_NAME_LENGTH, check_name, frame_name, listed, shown
from manipulation_framework.model.shapes import Box, Mesh
from manipulation_framework.model.world_model import Location, Phase
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.robot.body import RobotBody
from manipulation_framework.scene.acm import default_allowed
from manipulation_framework.scene.objects import make_object
from manipulation_framework.scene.planning_scene import PlanningScene
from manipulation_framework.scene.scene_yaml import collision_object_from_msg

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
DOWN = (1.0, 0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def cell(ur10_cell):
    body = RobotBody(ur10_cell.model)
    return ur10_cell, body, default_allowed(body, ur10_cell.urdf, samples=300)


@pytest.fixture
def manager(cell):
    robot, body, allowed = cell
    scene = PlanningScene(body, allowed)
    return LocationsManager(scene, robot.groups, PlanningParams(random_seed=11))


@pytest.fixture(scope="module")
def mesh_file(ur10_cell):
    """A real STL of the robot (example-robot-data)."""
    return next(c.geometry.filename for c in ur10_cell.model.links["shoulder_link"].collisions)


def refused(call, code: Code, *words: str) -> str:
    """Run `call`, expect a ManipulationError with `code` whose message holds every word."""
    with pytest.raises(ManipulationError) as info:
        call()
    message = str(info.value)
    assert code_for(info.value) == code, f"{code_for(info.value).name}: {message}"
    for word in words:
        assert word.lower() in message.lower(), message
    assert len(message) < 1000, message
    return message


def object_msg(oid="thing", primitives=None, poses=None, meshes=None, mesh_poses=None, position=(0.6, 0.0, 1.0)):
    """A moveit_msgs/CollisionObject mapping as the service builds it."""
    identity = {"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}
    return {
        "id": oid,
        "pose": {"position": list(position), "orientation": [0, 0, 0, 1]},
        "primitives": primitives if primitives is not None else [{"type": "box", "dimensions": [0.1, 0.1, 0.1]}],
        "primitive_poses": poses if poses is not None else [identity],
        "mesh_files": meshes or [],
        "mesh_poses": mesh_poses if mesh_poses is not None else [identity] * len(meshes or []),
    }


# ---- names, frames, phases -----------------------------------------------------------------


@pytest.mark.parametrize(
    "name, words",
    [
        ("", ["empty"]),
        ("a\x00b", ["control character", "U+0000", "position 1"]),
        ("two\nlines", ["control character", "U+000A"]),
        ("x" * 10_000, ["10000 characters", f"at most {MAX_NAME_LENGTH}"]),
    ],
)
def test_bad_names_are_refused_with_what_is_wrong(name, words):
    message = refused(lambda: check_name(name, "object id"), Code.INVALID_NAME, "object id", *words)
    assert "x" * 100 not in message  # a long name is shown shortened


def test_messages_show_long_names_and_lists_bounded():
    assert len(shown("y" * 10_000)) < 120 and "10000 characters" in shown("y" * 10_000)
    text = listed([f"n{i}" for i in range(45)])
    assert text.endswith("and 37 more") and "'n7'" in text and "'n8'" not in text


def test_frames_with_a_leading_slash_mean_the_frame(manager):
    assert frame_name("/world") == "world" and frame_name("") == ""
    refused(lambda: frame_name("/"), Code.INVALID_NAME, "names no frame")
    scene, group = manager.scene, manager.groups["manipulator"]
    assert np.allclose(scene.frame_pose("/table"), scene.frame_pose("table"))
    assert np.allclose(group.frame_transform("/world"), group.frame_transform("world"))
    q = HOME + np.array([0.4, 0, 0, 0, 0, 0])
    tcp = scene.frame_pose("base_link") @ group.fk(q)
    manager.add_locations([Location("slash", "/world", Pose.from_matrix(tcp))])
    assert np.allclose(manager.get("slash").targets[Phase.POSE], tcp)


def test_phases_parse_in_any_case_and_others_list_the_valid_ones():
    assert Phase.parse("APPROACH") is Phase.APPROACH and Phase.parse(" Leave ") is Phase.LEAVE
    assert Phase.parse("", default=Phase.POSE) is Phase.POSE
    refused(lambda: Phase.parse("sideways"), Code.INVALID_REQUEST, "'sideways'", "approach, pose, leave")


# ---- quaternions and poses -----------------------------------------------------------------


def test_huge_quaternions_are_normalised_not_replaced_by_the_identity():
    q = normalized_quaternion((1e300, 0.0, 0.0, 1e300))
    assert np.allclose(q, [math.sqrt(0.5), 0, 0, math.sqrt(0.5)])
    rotation = quaternion_to_matrix((1e300, 0.0, 0.0, 1e300))  # 90 degrees about x
    assert np.allclose(rotation, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)
    assert np.allclose(normalized_quaternion((-1e300, 1e300, 0, 0)), [-math.sqrt(0.5), math.sqrt(0.5), 0, 0])
    assert np.allclose(normalized_quaternion((3e-10, 0, 0, 4e-10)), [0.6, 0, 0, 0.8])
    refused(lambda: normalized_quaternion((0, 0, 0, 0)), Code.INVALID_GOAL_CONSTRAINTS, "quaternion is zero")
    refused(lambda: normalized_quaternion((math.nan, 0, 0, 1)), Code.INVALID_GOAL_CONSTRAINTS, "nan")


def test_an_ik_target_with_a_huge_quaternion_is_solved_as_that_rotation(ur10_cell):
    group = ur10_cell.group("manipulator")
    q = HOME + np.array([0.3, 0.2, -0.3, 0.1, 0.2, 0.4])
    target = group.fk(q)
    position = target[:3, 3]
    quat = Pose.from_matrix(target).orientation
    scaled = tuple(1e300 * v / max(abs(c) for c in quat) for v in quat)
    result = group.ik(Pose(tuple(position), scaled))
    assert result, "a reachable pose"
    reached = group.fk(result.solutions[0])
    assert np.allclose(reached, target, atol=1e-8)


# ---- IK seeds ----------------------------------------------------------------------------


@pytest.mark.parametrize("value", [100.0, 1e10, 1e300])
def test_seeds_outside_the_limits_are_refused_naming_the_joint(ur10_cell, value):
    group = ur10_cell.group("manipulator")
    target = group.fk(HOME + 0.2)
    refused(
        lambda: group.ik(target, seed=np.full(6, value)),
        Code.INVALID_ROBOT_STATE,
        "seed joint 'shoulder_pan_joint'",
        "outside its limits",
    )


def test_seeds_one_turn_out_are_turned_in_and_nan_seeds_refused(ur10_cell):
    group = ur10_cell.group("manipulator")
    target = group.fk(HOME + 0.2)
    seed = HOME + 0.2
    seed[1] += 2 * math.pi + 0.5  # shoulder lift limit is 2 pi: one turn back brings it in
    assert group.ik(target, seed=seed)
    bad = HOME.copy()
    bad[2] = math.nan
    refused(lambda: group.ik(target, seed=bad), Code.INVALID_ROBOT_STATE, "elbow_joint")
    refused(lambda: group.ik(target, seed=HOME[:5]), Code.INVALID_ROBOT_STATE, "6 joint values")
    refused(lambda: group.ik(target, timeout=1e300), Code.INVALID_REQUEST, "timeout")


# ---- collision objects: geometry, counts, meshes -----------------------------------------------


@pytest.mark.parametrize(
    "data, code, words",
    [
        (
            object_msg(primitives=[{"type": "box", "dimensions": [1e9, 1, 1]}]),
            Code.INVALID_OBJECT,
            ["x = 1e+09", "100"],
        ),
        (object_msg(primitives=[{"type": "box", "dimensions": [1e-300, 1, 1]}]), Code.INVALID_OBJECT, ["1e-300"]),
        (object_msg(primitives=[{"type": "sphere", "dimensions": [math.nan]}]), Code.INVALID_OBJECT, ["radius"]),
        (object_msg(primitives=[{"type": "box", "dimensions": [0.1, -1, 0.1]}]), Code.INVALID_OBJECT, ["positive"]),
        (object_msg(position=(1e300, 0, 0)), Code.INVALID_OBJECT, ["position x = 1e+300", "workspace"]),
        (object_msg(position=(0, 0, math.inf)), Code.INVALID_OBJECT, ["pose"]),
        (object_msg(primitives=[{"type": "cone", "dimensions": [1, 1]}]), Code.INVALID_OBJECT, ["'cone'"]),
        (object_msg(primitives=[{"type": "box", "dimensions": [1, 1]}]), Code.INVALID_OBJECT, ["3 dimensions"]),
        (
            object_msg(primitives=[{"type": "box", "dimensions": [0.1] * 3}] * 2),
            Code.INVALID_OBJECT,
            ["2 primitives but 1 primitive_poses", "primitive_poses is short by 1"],
        ),
        (object_msg(poses=[]), Code.INVALID_OBJECT, ["1 primitives but 0 primitive_poses", "primitive_poses"]),
        (object_msg(primitives=[]), Code.INVALID_OBJECT, ["0 primitives but 1", "primitives is short"]),
        (object_msg(oid="bad\nid"), Code.INVALID_NAME, ["control character"]),
        (object_msg(oid="z" * 10_000), Code.INVALID_NAME, ["10000 characters"]),
    ],
)
def test_bad_objects_are_refused_and_the_scene_is_unchanged(manager, data, code, words):
    scene = manager.scene
    before = scene.snapshot()
    refused(lambda: scene.add_objects([collision_object_from_msg(data, "objects[0]")]), code, *words)
    assert scene.snapshot() is before


def test_bad_meshes_are_refused_at_add_with_the_file_and_the_reason(manager, mesh_file, tmp_path):
    empty = tmp_path / "empty.stl"
    empty.write_bytes(b"")
    garbage = tmp_path / "garbage.stl"
    garbage.write_bytes(bytes(range(256)) * 7)
    cases = [
        (str(tmp_path / "missing.stl"), "does not exist"),
        (str(empty), "is empty"),
        (str(garbage), "garbage.stl"),
        (str(tmp_path), "is a directory"),
        ("meshes/part.stl", "relative path"),
        (Path(mesh_file).as_uri().replace("file://", "ftp://"), "unsupported uri scheme"),
    ]
    scene = manager.scene
    before = scene.snapshot()
    for filename, reason in cases:
        data = object_msg(primitives=[], poses=[], meshes=[{"filename": filename}])
        message = refused(lambda d=data: collision_object_from_msg(d, "objects[0]"), Code.INVALID_OBJECT, reason)
        assert Path(filename).name in message or "uri" in reason
    assert scene.snapshot() is before
    # a real mesh, by file:// URI, is accepted and can be checked against at once
    good = collision_object_from_msg(
        object_msg(primitives=[], poses=[], meshes=[{"filename": Path(mesh_file).as_uri()}]), "objects[0]"
    )
    scene.add_objects([good])
    assert scene.object_ids() == ["thing"]
    refused(
        lambda: make_object("scaled", [(Mesh(mesh_file, (1e5, 1, 1)), np.eye(4))], np.eye(4)),
        Code.INVALID_OBJECT,
        "scale",
    )


def test_world_yaml_with_a_bad_mesh_fails_at_start_naming_the_entry(tmp_path):
    data = {"scene_objects": [object_msg(primitives=[], poses=[], meshes=[{"filename": str(tmp_path / "no.stl")}])]}
    refused(lambda: declarations_from_dict(data), Code.INVALID_OBJECT, "scene_objects[0]", "no.stl", "does not exist")


# ---- messages that name the entry and the actual problem ---------------------------------------------


def test_scene_requests_name_what_is_actually_wrong(manager):
    scene = manager.scene
    box = make_object("held", [(Box((0.05, 0.05, 0.05)), np.eye(4))], transform(None, (0.6, 0, 1.2)))
    scene.add_objects([box])
    twice = make_object("twice", [(Box((0.05, 0.05, 0.05)), np.eye(4))], transform(None, (0.6, 0.3, 1.2)))
    before = scene.snapshot()
    refused(lambda: scene.add_objects([twice, twice]), Code.DUPLICATE_NAME, "'twice'", "appears twice in the request")
    refused(lambda: scene.add_objects([]), Code.INVALID_REQUEST, "no objects given")
    refused(lambda: scene.remove_objects(["held", "held"]), Code.DUPLICATE_NAME, "appears twice")
    assert scene.snapshot() is before
    scene.attach("held", "tool0")
    before = scene.snapshot()
    for call in (
        lambda: scene.move_object("held", np.eye(4)),
        lambda: scene.remove_objects(["held"]),
    ):
        refused(call, Code.OBJECT_ATTACHED, "'held' is attached to link 'tool0'", "detach it first")
    refused(lambda: scene.attach("held", "tool0"), Code.OBJECT_ATTACHED, "already attached to link 'tool0'")
    refused(lambda: scene.add_objects([box]), Code.DUPLICATE_NAME, "attached to link 'tool0'")
    refused(lambda: scene.detach("ghost"), Code.UNKNOWN_NAME, "no attached object 'ghost'")
    assert scene.snapshot() is before


def test_location_requests_name_what_is_actually_wrong(manager):
    group = manager.groups["manipulator"]
    tcp = manager.scene.frame_pose("base_link") @ group.fk(HOME + np.array([0.4, 0, 0, 0, 0, 0]))
    a = Location("a", "world", Pose.from_matrix(tcp))
    refused(lambda: manager.add_locations([]), Code.INVALID_REQUEST, "no locations given")
    refused(lambda: manager.add_locations([a, a]), Code.DUPLICATE_NAME, "'a'", "appears twice in the request")
    manager.add_locations([a])
    refused(lambda: manager.add_locations([a]), Code.DUPLICATE_NAME, "'a' already exists")
    refused(lambda: manager.remove_locations(["a", "a"]), Code.DUPLICATE_NAME, "appears twice")
    refused(lambda: manager.remove_locations([]), Code.INVALID_REQUEST, "no location names")
    assert manager.names() == ["a"]
    refused(lambda: manager.add_locations([Location("b\x00", "world", a.pose)]), Code.INVALID_NAME, "U+0000")
    refused(lambda: manager.plan_to("m" * 10_000, ["a"]), Code.INVALID_NAME, "group name")
    refused(lambda: manager.plan_to("manipulator", ["a"], "sideways"), Code.INVALID_REQUEST, "valid: approach")
    assert manager.names() == ["a"]


def test_joint_values_of_1e300_are_printed_short(manager):
    start = HOME.copy()
    start[2] = 1e300
    result = manager.context("manipulator").plan_to_joints(HOME[None], start=start)
    assert result.code == Code.INVALID_ROBOT_STATE and "1e+300" in result.message and len(result.message) < 300


def test_codes_match_the_error_codes_message():
    text = (ROOT / "msg" / "ErrorCodes.msg").read_text()
    declared = {name: int(value) for name, value in re.findall(r"int32 (\w+)=(-?\d+)", text)}
    assert declared == {c.name: int(c) for c in Code}
