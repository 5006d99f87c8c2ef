"""MoveIt's planning-scene diffs on our scene (issue 36): ADD, REMOVE, APPEND and MOVE of world objects,
attached objects with touch links, the ACM's entries, colours; a bad diff refused whole, changing nothing."""

import numpy as np
import pytest
from geometry_msgs.msg import Point, Pose
from moveit_msgs.msg import AllowedCollisionEntry, AttachedCollisionObject, ObjectColor
from moveit_msgs.msg import CollisionObject as MoveItObject
from moveit_msgs.msg import PlanningScene as SceneMsg
from shape_msgs.msg import Mesh, MeshTriangle, SolidPrimitive
from trajectory_msgs.msg import JointTrajectoryPoint

from manipulation_framework.model.errors import InvalidObjectError, InvalidRequestError, UnknownLinkError
from manipulation_framework.robot.body import RobotBody
from manipulation_framework.ros.moveit_scene_diff import scene_edit
from manipulation_framework.scene.acm import default_allowed
from manipulation_framework.scene.objects import UnknownObjectError
from manipulation_framework.scene.planning_scene import PlanningScene


@pytest.fixture(scope="module")
def cell_parts(ur10_cell):
    body = RobotBody(ur10_cell.model)
    return body, default_allowed(body, ur10_cell.urdf, samples=300)


@pytest.fixture
def scene(cell_parts):
    return PlanningScene(*cell_parts)


def pose(x=0.0, y=0.0, z=0.0) -> Pose:
    p = Pose()
    p.position.x, p.position.y, p.position.z = x, y, z
    p.orientation.w = 1.0
    return p


def box(oid: str, x: float, operation=MoveItObject.ADD, frame="world") -> MoveItObject:
    msg = MoveItObject(id=oid, operation=operation, pose=pose(x, 0.0, 0.5))
    msg.header.frame_id = frame
    msg.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.1, 0.1, 0.1])]
    msg.primitive_poses = [pose()]
    return msg


def tetrahedron(index: int = 3) -> Mesh:
    points = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0, 0.1)]
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, index)]
    return Mesh(triangles=[MeshTriangle(vertex_indices=f) for f in faces], vertices=[Point(*p) for p in points])


def diff(*objects, attached=()) -> SceneMsg:
    msg = SceneMsg(is_diff=True)
    msg.world.collision_objects = list(objects)
    msg.robot_state.is_diff = True
    msg.robot_state.attached_collision_objects = list(attached)
    return msg


def apply(scene, msg, folder):
    edit = scene_edit(msg, scene, scene.frame_pose, folder)
    edit.apply(scene)
    return edit


def test_add_replaces_append_extends_move_moves_and_remove_removes(scene, tmp_path):
    edit = apply(scene, diff(box("a", 0.6), box("b", 0.8)), tmp_path)
    assert edit.created == {"a", "b"} and sorted(scene.snapshot().world) == ["a", "b"]
    apply(scene, diff(box("a", 0.7)), tmp_path)  # ADD of an existing id replaces it (MoveIt)
    assert scene.get_object("a").pose[0, 3] == pytest.approx(0.7)
    more = box("a", 0.7, MoveItObject.APPEND)
    more.primitive_poses = [pose(z=0.2)]
    apply(scene, diff(more), tmp_path)
    shapes = scene.get_object("a").shape_poses()
    assert len(shapes) == 2 and shapes[1][2, 3] == pytest.approx(0.7)  # 0.5 + 0.2, at the object's x
    moved = MoveItObject(id="a", operation=MoveItObject.MOVE, pose=pose(0.9, 0.1, 0.5))
    moved.header.frame_id = "world"
    apply(scene, diff(moved), tmp_path)
    assert scene.get_object("a").shape_poses()[1][:3, 3] == pytest.approx([0.9, 0.1, 0.7])
    edit = apply(scene, diff(MoveItObject(id="b", operation=MoveItObject.REMOVE)), tmp_path)
    assert edit.removed == {"b"} and sorted(scene.snapshot().world) == ["a"]
    apply(scene, diff(MoveItObject(id="", operation=MoveItObject.REMOVE)), tmp_path)  # every world object
    assert not scene.snapshot().world


def test_an_inline_mesh_arrives_as_a_file_on_this_host(scene, tmp_path):
    msg = box("part", 0.6)
    msg.meshes, msg.mesh_poses = [tetrahedron()], [pose(z=0.1)]
    apply(scene, diff(msg), tmp_path)
    shapes = scene.get_object("part").shapes
    assert len(shapes) == 2 and str(tmp_path) in shapes[1][0].filename


@pytest.mark.parametrize(
    "breaks, error, words",
    [
        (lambda m: setattr(m, "meshes", [tetrahedron(7)]), InvalidObjectError, "vertex index 7 out of range"),
        (lambda m: setattr(m.pose.position, "x", float("nan")), InvalidObjectError, "NaN"),
        (lambda m: setattr(m, "operation", 9), InvalidObjectError, "operation 9"),
        (lambda m: setattr(m.primitives[0], "dimensions", [0.1, 0.1]), InvalidObjectError, "takes 3 dimensions"),
    ],
)
def test_a_bad_object_refuses_the_whole_diff_and_changes_nothing(scene, tmp_path, breaks, error, words):
    apply(scene, diff(box("kept", 0.6)), tmp_path)
    before = scene.snapshot()
    bad = box("bad", 0.8)
    bad.mesh_poses = [pose()] if words.startswith("vertex") else []
    breaks(bad)
    with pytest.raises(error, match=words):
        apply(scene, diff(MoveItObject(id="kept", operation=MoveItObject.REMOVE), bad), tmp_path)
    assert scene.snapshot() is before


def test_a_remove_of_an_unknown_object_refuses_the_diff(scene, tmp_path):
    before = scene.snapshot()
    with pytest.raises(UnknownObjectError, match="ghost"):
        apply(scene, diff(box("new", 0.6), MoveItObject(id="ghost", operation=MoveItObject.REMOVE)), tmp_path)
    assert scene.snapshot() is before


def test_attached_objects_take_their_touch_links_and_go_back_into_the_world_when_removed(scene, tmp_path):
    apply(scene, diff(box("cup", 0.6)), tmp_path)
    grip = AttachedCollisionObject(link_name="tool0", touch_links=["wrist_3_link"])
    grip.object.id, grip.object.operation = "cup", MoveItObject.ADD
    grip.detach_posture.points = [JointTrajectoryPoint(positions=[0.04])]
    edit = apply(scene, diff(attached=[grip]), tmp_path)
    state = scene.snapshot()
    assert "cup" in state.attached and "cup" not in state.world and edit.detach_postures["cup"].points
    assert state.attached["cup"].touch_links == {"tool0", "wrist_3_link"}
    at = scene.frame_pose("tool0") @ state.attached["cup"].object.pose
    assert at[0, 3] == pytest.approx(0.6)  # attached where it was
    carried = AttachedCollisionObject(link_name="tool0")
    carried.object = box("probe", 0.05, frame="tool0")
    apply(scene, diff(attached=[carried]), tmp_path)
    assert sorted(scene.snapshot().attached) == ["cup", "probe"]
    drop = AttachedCollisionObject(link_name="tool0")
    drop.object.operation = MoveItObject.REMOVE  # no id: everything on tool0
    apply(scene, diff(attached=[drop]), tmp_path)
    state = scene.snapshot()
    assert not state.attached and sorted(state.world) == ["cup", "probe"]


def test_an_attach_to_an_unknown_link_is_refused(scene, tmp_path):
    apply(scene, diff(box("cup", 0.6)), tmp_path)
    grip = AttachedCollisionObject(link_name="no_such_link")
    grip.object.id = "cup"
    with pytest.raises(UnknownLinkError, match="no_such_link"):
        apply(scene, diff(attached=[grip]), tmp_path)


def test_acm_entries_allow_and_check_again_and_colours_are_kept(scene, tmp_path):
    msg = diff(box("fixture", 0.6))
    acm = msg.allowed_collision_matrix
    acm.entry_names = ["fixture", "wrist_3_link"]
    acm.entry_values = [AllowedCollisionEntry(enabled=[False, True]), AllowedCollisionEntry(enabled=[True, False])]
    msg.object_colors = [ObjectColor(id="fixture")]
    msg.object_colors[0].color.r, msg.object_colors[0].color.a = 1.0, 0.5
    edit = apply(scene, msg, tmp_path)
    assert scene.snapshot().allowed.allowed("fixture", "wrist_3_link")
    assert edit.colors["fixture"] == (1.0, 0.0, 0.0, 0.5)
    again = diff()
    again.allowed_collision_matrix.entry_names = ["fixture", "wrist_3_link"]
    again.allowed_collision_matrix.entry_values = [
        AllowedCollisionEntry(enabled=[False, False]),
        AllowedCollisionEntry(enabled=[False, False]),
    ]
    apply(scene, again, tmp_path)
    assert not scene.snapshot().allowed.allowed("fixture", "wrist_3_link")


def test_a_full_scene_and_an_octomap_are_refused_and_joint_values_are_noted(scene, tmp_path):
    full = diff(box("a", 0.6))
    full.is_diff = False
    with pytest.raises(InvalidRequestError, match="is_diff"):
        apply(scene, full, tmp_path)
    octo = diff()
    octo.world.octomap.octomap.data = [1, 2, 3]
    with pytest.raises(InvalidRequestError, match="octomap"):
        apply(scene, octo, tmp_path)
    joints = diff(box("a", 0.6))
    joints.robot_state.joint_state.name, joints.robot_state.joint_state.position = ["shoulder_pan_joint"], [1.0]
    edit = apply(scene, joints, tmp_path)
    assert any("/joint_states" in note for note in edit.notes)
    assert scene.snapshot().robot_state["shoulder_pan_joint"] == pytest.approx(0.0)
    assert np.isfinite(scene.get_object("a").pose).all()


def test_subframes_are_kept_in_the_objects_frame_and_appended(scene, tmp_path):
    msg = box("tray", 0.6)
    msg.subframe_names, msg.subframe_poses = ["corner"], [pose(0.05, 0.05, 0.0)]
    apply(scene, diff(msg), tmp_path)
    more = box("tray", 0.7, MoveItObject.APPEND)  # its pose 0.1 further along x than the tray's
    more.subframe_names, more.subframe_poses = ["far"], [pose()]
    apply(scene, diff(more), tmp_path)
    frames = scene.get_object("tray").subframes
    assert frames["corner"][:3, 3] == pytest.approx([0.05, 0.05, 0.0])
    assert frames["far"][:3, 3] == pytest.approx([0.1, 0.0, 0.0])
    bad = box("odd", 0.6)
    bad.subframe_names = ["a", "b"]
    bad.subframe_poses = [pose()]
    with pytest.raises(InvalidObjectError, match="2 subframe_names but 1 subframe_poses"):
        apply(scene, diff(bad), tmp_path)
