"""World-model messages (Box, Object, Slot, SlotsGroup) to and from the world YAML form
(actions/world_file.py), so that one parser checks both."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from geometry_msgs.msg import Pose as PoseMsg
from shape_msgs.msg import SolidPrimitive

from manipulation_framework.msg import Box as BoxMsg
from manipulation_framework.msg import Grasp as GraspMsg
from manipulation_framework.msg import Object as ObjectMsg
from manipulation_framework.msg import Slot as SlotMsg
from manipulation_framework.msg import SlotsGroup as SlotsGroupMsg

from ..actions.world_state import BoxState, ObjectState, SlotState, WorldState
from ..model.errors import ConfigError, InvalidPoseError
from ..model.geometry import matrix_to_pose
from ..model.world_model import Location
from .conversions import identity_if_unset, location_msg, pose_from_pose_msg, pose_msg_from_matrix, primitive_msg

Frames = Callable[[str], np.ndarray]  # planning frame <- frame (TfFrames.in_planning_frame)


def _matrix(msg: PoseMsg, where: str) -> np.ndarray:
    """The 4x4 of a Pose, checked (the error names `where`)."""
    try:
        return pose_from_pose_msg(msg).matrix()
    except InvalidPoseError as exc:  # a zero or non-finite quaternion, a non-finite position
        raise InvalidPoseError(f"{where}: {exc}") from None


def _seven(msg: PoseMsg, where: str) -> list[float]:
    """[x, y, z, qx, qy, qz, qw] of a Pose (checked)."""
    position, quat = matrix_to_pose(_matrix(msg, where))
    return [float(v) for v in (*position, *quat)]


def _location(msg, where: str) -> dict:
    return {
        "frame": msg.frame or "world",
        "pose": _seven(msg.pose, f"{where}.pose"),
        "approach": _seven(identity_if_unset(msg.approach_pose), f"{where}.approach_pose"),
        "leave": _seven(identity_if_unset(msg.leave_pose), f"{where}.leave_pose"),
    }


def _shapes(primitives, poses, where: str) -> list[dict]:
    if len(poses) != len(primitives):
        raise ConfigError(f"{where}: {len(primitives)} primitives but {len(poses)} primitive_poses (one each)")
    out = []
    for i, (prim, pose) in enumerate(zip(primitives, poses)):
        dims = [float(v) for v in prim.dimensions]
        expected = {SolidPrimitive.BOX: 3, SolidPrimitive.SPHERE: 1, SolidPrimitive.CYLINDER: 2}.get(prim.type)
        if expected is None:
            raise ConfigError(f"{where}.primitives[{i}]: type {prim.type} (box 1, sphere 2 or cylinder 3)")
        if len(dims) != expected:
            raise ConfigError(f"{where}.primitives[{i}]: {expected} dimensions expected, got {len(dims)}")
        if prim.type == SolidPrimitive.BOX:
            shape: dict = {"box": dims}
        elif prim.type == SolidPrimitive.SPHERE:
            shape = {"sphere": dims[0]}
        else:
            shape = {"cylinder": [dims[1], dims[0]]}  # ROS: [height, radius]
        out.append({**shape, "pose": _seven(identity_if_unset(pose), f"{where}.primitive_poses[{i}]")})
    return out


def box_entry(msg: BoxMsg, where: str) -> dict:
    """The YAML form of a Box message (its objects are added with add_objects)."""
    if msg.objects:
        raise ConfigError(f"{where}: add the box empty and its objects with add_objects")
    return {
        "name": msg.name,
        "location": _location(msg.location, f"{where}.location"),
        "shapes": _shapes(msg.primitives, msg.primitive_poses, where),
        "support": msg.support,
    }


def object_entry(msg: ObjectMsg, box: str, frames: Frames, where: str) -> dict:
    """The YAML form of an Object message put into `box` (pose to the planning frame; shapes and grasps
    left out when empty, so that its type's apply)."""
    pose = frames(msg.frame_id) @ _matrix(msg.pose, f"{where}.pose")
    entry: dict = {"name": msg.name, "type": msg.type, "box": box, "pose": _seven(pose_msg_from_matrix(pose), where)}
    if msg.primitives:
        entry["shapes"] = _shapes(msg.primitives, msg.primitive_poses, where)
    if msg.grasping_locations:
        entry["grasps"] = [
            {
                "tool": g.tool_name,
                **{k: v for k, v in _location(g.location, f"{where}.grasps[{i}]").items() if k != "frame"},
            }
            for i, g in enumerate(msg.grasping_locations)
        ]
    return entry


def slot_entry(msg: SlotMsg, where: str) -> dict:
    """The YAML form of a Slot message."""
    return {
        "name": msg.name,
        "size": int(msg.slot_size),
        "location": _location(msg.location, f"{where}.location"),
        "support": msg.support,
    }


def _shape_msgs(shapes) -> tuple[list, list]:
    primitives, poses = [], []
    for shape, local in shapes:  # world-model shapes are primitives (world_file.py)
        primitives.append(primitive_msg(shape))
        poses.append(pose_msg_from_matrix(local))
    return primitives, poses


def object_msg(o: ObjectState, frame: str) -> ObjectMsg:
    """An Object message of an object of the world model (pose in the planning frame)."""
    primitives, poses = _shape_msgs(o.object.shapes)
    grasps = [
        GraspMsg(
            g.tool_name,
            location_msg(Location(g.location.name, "", g.location.pose, g.location.approach, g.location.leave)),
        )
        for g in o.object.grasps
    ]
    return ObjectMsg(
        o.object.name, o.object.type, grasps, frame, pose_msg_from_matrix(o.pose), primitives, poses, o.place
    )


def box_msg(b: BoxState, state: WorldState, frame: str) -> BoxMsg:
    """A Box message with the objects in it now."""
    primitives, poses = _shape_msgs(b.shapes)
    objects = [object_msg(o, frame) for o in state.in_box(b.name)]
    return BoxMsg(b.name, objects, location_msg(b.location), primitives, poses, b.support)


def slot_msg(s: SlotState) -> SlotMsg:
    """A Slot message with what it holds now."""
    return SlotMsg(s.slot.name, s.slot.size, location_msg(s.slot.location), s.slot.support, list(s.objects), s.placed)


def slots_group_msgs(state: WorldState) -> list:
    """Every slots group with its slots."""
    return [SlotsGroupMsg(g, [slot_msg(state.slots[s]) for s in slots]) for g, slots in sorted(state.groups.items())]
