"""A moveit_msgs/PlanningScene diff as one edit of our planning scene: world collision objects (ADD,
REMOVE, APPEND, MOVE), attached collision objects (ADD, REMOVE, with touch links and a detach posture),
the ACM's entries and the objects' colours. The whole diff is applied at once or, on the first problem,
not at all (PlanningScene.edit); what it holds that the scene does not take is said, never dropped in
silence."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..model.errors import InvalidObjectError, InvalidRequestError, UnknownLinkError
from ..model.names import frame_name, shown
from ..scene.objects import CollisionObject, make_object
from ..scene.planning_scene import Change, PlanningScene, SceneState
from .moveit_scene import object_shapes, pose_matrix, scene_object, subframes_of

#: moveit_msgs/CollisionObject operations
ADD, REMOVE, APPEND, MOVE = 0, 1, 2, 3
_OPERATIONS = {ADD: "ADD", REMOVE: "REMOVE", APPEND: "APPEND", MOVE: "MOVE"}


@dataclass
class SceneEdit:
    """What one diff does: the scene's changes (in order), the world objects it adds, replaces or moves and
    those it removes (for the record of what users added), colours by object id, detach postures by object id,
    and notes on what it held that the scene does not take."""

    changes: list[Change] = field(default_factory=list)
    added: dict[str, CollisionObject] = field(default_factory=dict)
    created: set[str] = field(default_factory=set)  # ids the diff ADDs (or APPENDs to nothing)
    removed: set[str] = field(default_factory=set)
    colors: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)
    detach_postures: dict[str, object] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def apply(self, scene: PlanningScene) -> SceneState:
        """Every change at once, or none (the first problem raised)."""
        return scene.edit(self.changes)


def scene_edit(msg, scene: PlanningScene, planning_from: Callable[[str], np.ndarray], mesh_folder: Path) -> SceneEdit:
    """The edit of the moveit_msgs/PlanningScene `msg` (`planning_from(frame)`: planning frame <- frame);
    InvalidObjectError, InvalidRequestError or UnknownLinkError naming the first problem."""
    if not msg.is_diff:
        raise InvalidRequestError(
            "planning scene: a full scene (is_diff false) would replace the objects the world model keeps: "
            "send a diff (is_diff true) of what changes"
        )
    edit = SceneEdit()
    for i, obj in enumerate(msg.world.collision_objects):
        _world_object(edit, obj, f"world.collision_objects[{i}]", scene, planning_from, mesh_folder)
    for i, att in enumerate(msg.robot_state.attached_collision_objects):
        _attached_object(edit, att, f"robot_state.attached_collision_objects[{i}]", scene, planning_from, mesh_folder)
    _allowed_collisions(edit, msg.allowed_collision_matrix, scene)
    for i, color in enumerate(msg.object_colors):
        rgba = (color.color.r, color.color.g, color.color.b, color.color.a)
        if not color.id or not all(math.isfinite(x) and 0.0 <= x <= 1.0 for x in rgba):
            raise InvalidObjectError(f"object_colors[{i}] ({shown(color.id)}): an id and r, g, b, a within [0, 1]")
        edit.colors[color.id] = tuple(float(x) for x in rgba)
    _notes(edit, msg)
    return edit


def _notes(edit: SceneEdit, msg) -> None:
    """What the diff holds that our scene takes from elsewhere."""
    if msg.robot_state.joint_state.name or msg.robot_state.multi_dof_joint_state.joint_names:
        edit.notes.append("robot_state joint values are not applied: the robot's state comes from /joint_states")
    if msg.fixed_frame_transforms:
        edit.notes.append("fixed_frame_transforms are not applied: frames come from TF")
    if msg.link_padding or msg.link_scale:
        edit.notes.append("link_padding and link_scale are not applied: the padding is set at start (~padding)")
    if msg.world.octomap.octomap.data:
        raise InvalidRequestError(
            "planning scene: an octomap in a diff is not taken: publish the point cloud instead (the scene builds "
            "its OctoMap from clouds)"
        )


def _world_object(edit: SceneEdit, msg, what: str, scene, planning_from, mesh_folder: Path) -> None:
    what = f"{what} ({shown(msg.id)})"
    operation = msg.operation
    if operation not in _OPERATIONS:
        raise InvalidObjectError(f"{what}: operation {operation} is not ADD (0), REMOVE (1), APPEND (2) or MOVE (3)")
    if operation == REMOVE:
        if not msg.id:  # MoveIt: every world object
            edit.changes.append(_remove_all_world(edit))
            return
        edit.changes.append(scene.removing([msg.id]))
        edit.removed.add(msg.id)
        edit.added.pop(msg.id, None)
        return
    if not msg.id:
        raise InvalidObjectError(f"{what}: an object needs an id")
    frame = _frame(planning_from, msg.header.frame_id, what)
    if operation == MOVE:  # the object's new pose; shapes given with MOVE are not read (as MoveIt)
        if msg.primitives or msg.meshes or msg.planes:
            edit.notes.append(f"{what}: MOVE takes the object's pose; its shapes were not read")
        edit.changes.append(_moving(edit, scene, msg.id, frame @ pose_matrix(msg.pose, f"{what}: pose")))
        return
    if operation == APPEND:
        shapes = object_shapes(msg, mesh_folder, what)
        frames = subframes_of(msg, what)
        pose = frame @ pose_matrix(msg.pose, f"{what}: pose")
        edit.changes.append(_appending(edit, msg.id, shapes, frames, pose, what))
        return
    obj = scene_object(msg, frame, mesh_folder)
    if not obj.shapes:
        raise InvalidObjectError(f"{what}: ADD needs at least one primitive, mesh or plane")
    edit.changes.append(_adding_or_replacing(scene, obj))
    edit.added[obj.id] = obj
    edit.created.add(obj.id)
    edit.removed.discard(obj.id)


def _frame(planning_from, frame: str, what: str) -> np.ndarray:
    try:
        return planning_from(frame_name(frame))
    except Exception as exc:  # noqa: BLE001  (a TransformError, or a frame name that is not one)
        raise InvalidObjectError(f"{what}: header frame {shown(frame)}: {exc}") from None


def _adding_or_replacing(scene: PlanningScene, obj: CollisionObject) -> Change:
    """ADD: the object in the world, replacing a world object of that id (as MoveIt)."""
    add = scene.adding([obj])

    def change(state: SceneState) -> SceneState:
        if obj.id in state.world:
            state = replace(state, world=MappingProxyType({k: v for k, v in state.world.items() if k != obj.id}))
        return add(state)

    return change


def _remove_all_world(edit: SceneEdit) -> Change:
    def change(state: SceneState) -> SceneState:
        edit.removed.update(state.world)
        return replace(state, world=MappingProxyType({}))

    edit.added.clear()
    return change


def _moving(edit: SceneEdit, scene: PlanningScene, object_id: str, pose: np.ndarray) -> Change:
    move = scene.moving(object_id, pose)

    def change(state: SceneState) -> SceneState:
        state = move(state)
        edit.added[object_id] = state.world[object_id]
        return state

    return change


def _appending(edit: SceneEdit, object_id: str, shapes, frames, pose: np.ndarray, what: str) -> Change:
    """APPEND: the shapes (and subframes) added to the world object (made when there is none, as MoveIt)."""

    def change(state: SceneState) -> SceneState:
        old = state.world.get(object_id)
        if old is None:
            if object_id in state.attached:
                raise InvalidObjectError(f"{what}: APPEND to an attached object is not supported: detach it first")
            obj = make_object(object_id, shapes, pose, frames)
        else:
            in_object = np.linalg.inv(old.pose) @ pose
            added = [*old.shapes, *((s, in_object @ p) for s, p in shapes)]
            named = {**old.subframes, **{n: in_object @ p for n, p in frames.items()}}
            obj = make_object(object_id, added, old.pose, named)
        edit.added[object_id] = obj
        if old is None:
            edit.created.add(object_id)
        return replace(state, world=MappingProxyType({**state.world, object_id: obj}))

    return change


def _attached_object(edit: SceneEdit, msg, what: str, scene: PlanningScene, planning_from, mesh_folder: Path) -> None:
    obj_msg = msg.object
    what = f"{what} ({shown(obj_msg.id)})"
    link = frame_name(msg.link_name)
    if obj_msg.operation == REMOVE:
        edit.changes.append(_detaching(scene, obj_msg.id, link, what))
        return
    if obj_msg.operation != ADD:
        raise InvalidObjectError(
            f"{what}: operation {obj_msg.operation} on an attached object is not supported: REMOVE it and ADD it again"
        )
    if not obj_msg.id:
        raise InvalidObjectError(f"{what}: an attached object needs an id")
    if link not in scene.body.model.links:
        raise UnknownLinkError(f"{what}: link_name {shown(msg.link_name)} is not a link of the robot")
    unknown = [name for name in msg.touch_links if frame_name(name) not in scene.body.model.links]
    if unknown:
        raise UnknownLinkError(f"{what}: touch_links {unknown} are not links of the robot")
    touch = {frame_name(n) for n in msg.touch_links} | {link}
    posture = msg.detach_posture
    if any(not all(math.isfinite(x) for x in p.positions) for p in posture.points):
        raise InvalidObjectError(f"{what}: detach_posture has NaN or inf")
    if posture.points:
        edit.detach_postures[obj_msg.id] = posture
    attach = scene.attaching(obj_msg.id, link, touch)
    if obj_msg.primitives or obj_msg.meshes or obj_msg.planes:  # a new object, posed in its header frame
        frame = _frame(planning_from, obj_msg.header.frame_id or link, what)
        obj = scene_object(obj_msg, frame, mesh_folder)
        add = _adding_or_replacing(scene, obj)
        edit.changes.append(lambda state: attach(add(_detached_copy_gone(state, obj.id))))
        edit.removed.add(obj.id)  # carried by the robot now, no longer a world object of the record
        return

    def existing(state: SceneState) -> SceneState:  # the world object of that id, where it is
        return attach(_detached_copy_gone(state, obj_msg.id, reattach=True, scene=scene))

    edit.changes.append(existing)
    edit.removed.add(obj_msg.id)


def _detached_copy_gone(state: SceneState, object_id: str, reattach: bool = False, scene=None) -> SceneState:
    """The state without an attached object of that id: dropped (a new one replaces it) or, `reattach`,
    put back into the world where it is so that it is attached again (MoveIt updates its touch links)."""
    if object_id not in state.attached:
        return state
    if reattach:
        return scene.detaching(object_id)(state)
    return replace(state, attached=MappingProxyType({k: v for k, v in state.attached.items() if k != object_id}))


def _detaching(scene: PlanningScene, object_id: str, link: str, what: str) -> Change:
    """REMOVE of an attached object: back into the world where it is (as MoveIt); no id: every object on
    `link`, or every attached object."""
    if object_id:
        return scene.detaching(object_id)

    def change(state: SceneState) -> SceneState:
        for oid, att in list(state.attached.items()):
            if not link or att.link == link:
                state = scene.detaching(oid)(state)
        return state

    return change


def _allowed_collisions(edit: SceneEdit, acm, scene: PlanningScene) -> None:
    """The ACM's entries as pairs allowed (True) or checked again (False); a default entry pairs its name
    with every link and object."""
    names = list(acm.entry_names)
    if len(acm.entry_values) != len(names):
        raise InvalidRequestError(
            f"allowed_collision_matrix: {len(names)} entry_names but {len(acm.entry_values)} entry_values"
        )
    allow, check = [], []
    for i, (name, row) in enumerate(zip(names, acm.entry_values)):
        if len(row.enabled) != len(names):
            raise InvalidRequestError(
                f"allowed_collision_matrix: entry_values[{i}] ({shown(name)}) has {len(row.enabled)} values, "
                f"not {len(names)}"
            )
        for j, enabled in enumerate(row.enabled):
            if j != i:
                (allow if enabled else check).append((name, names[j]))
    if len(acm.default_entry_values) != len(acm.default_entry_names):
        raise InvalidRequestError("allowed_collision_matrix: default_entry_names and values differ in length")
    defaults = list(zip(acm.default_entry_names, acm.default_entry_values))
    if defaults:

        def change(state: SceneState) -> SceneState:
            everything = [*scene.body.model.links, *state.world, *state.attached]
            for name, enabled in defaults:
                pairs = [(name, other) for other in everything if other != name]
                state = scene.allowing(pairs, bool(enabled))(state)
            return state

        edit.changes.append(change)
    if allow:
        edit.changes.append(scene.allowing(allow))
    if check:
        edit.changes.append(scene.allowing(check, allowed=False))
