"""Conversions between ROS messages and the core's plain types."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rospy
from geometry_msgs.msg import Pose as PoseMsg
from geometry_msgs.msg import PoseStamped, TransformStamped
from shape_msgs.msg import SolidPrimitive
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from manipulation_framework.msg import CollisionObject as ObjectMsg
from manipulation_framework.msg import Location as LocationMsg

from ..model.geometry import Pose, matrix_to_pose
from ..model.shapes import Box, Mesh, Sphere
from ..model.world_model import Location
from ..planning.result import Trajectory
from ..scene.objects import CollisionObject


def pose_from_msg(msg: PoseStamped) -> Pose:
    """The core Pose of a PoseStamped (validated later, when it is used)."""
    p, o = msg.pose.position, msg.pose.orientation
    return Pose((p.x, p.y, p.z), (o.x, o.y, o.z, o.w), msg.header.frame_id)


def transform_stamped(matrix: np.ndarray, parent: str, child: str, stamp=None) -> TransformStamped:
    """A geometry_msgs/TransformStamped parent <- child of a 4x4 matrix (for tf2 broadcasters)."""
    msg = TransformStamped()
    msg.header.frame_id, msg.child_frame_id = parent, child
    msg.header.stamp = stamp if stamp is not None else rospy.Time.now()
    position, quaternion = matrix_to_pose(matrix)
    t, q = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = (float(v) for v in position)
    q.x, q.y, q.z, q.w = (float(v) for v in quaternion)
    return msg


def pose_msg_from_matrix(matrix: np.ndarray) -> PoseMsg:
    """A geometry_msgs/Pose of a 4x4 transform."""
    position, quat = matrix_to_pose(matrix)
    msg = PoseMsg()
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in position)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = (float(v) for v in quat)
    return msg


def pose_from_pose_msg(msg: PoseMsg, frame: str = "") -> Pose:
    """The core Pose of a geometry_msgs/Pose."""
    p, o = msg.position, msg.orientation
    return Pose((p.x, p.y, p.z), (o.x, o.y, o.z, o.w), frame)


def identity_if_unset(msg: PoseMsg) -> PoseMsg:
    """An all-zero relative pose (a message left at its defaults) means 'no offset'."""
    o = msg.orientation
    if (o.x, o.y, o.z, o.w) == (0.0, 0.0, 0.0, 0.0) and (msg.position.x, msg.position.y, msg.position.z) == (0, 0, 0):
        out = PoseMsg()
        out.orientation.w = 1.0
        return out
    return msg


def location_from_msg(msg) -> Location:
    """A core Location of a manipulation_framework/Location."""
    return Location(
        msg.name,
        msg.frame,
        pose_from_pose_msg(msg.pose),
        pose_from_pose_msg(identity_if_unset(msg.approach_pose)),
        pose_from_pose_msg(identity_if_unset(msg.leave_pose)),
    )


def location_msg(location: Location):
    """A manipulation_framework/Location of a core Location."""
    return LocationMsg(
        location.name,
        location.frame,
        pose_msg_from_matrix(location.pose.matrix()),
        pose_msg_from_matrix(location.approach.matrix()),
        pose_msg_from_matrix(location.leave.matrix()),
    )


def _pose_dict(msg: PoseMsg) -> dict:
    p, o = msg.position, msg.orientation
    return {"position": [p.x, p.y, p.z], "orientation": [o.x, o.y, o.z, o.w]}


def collision_object_dict(msg) -> dict:
    """The moveit_msgs/CollisionObject-style mapping of a manipulation_framework/CollisionObject."""
    return {
        "id": msg.id,
        "pose": _pose_dict(msg.pose),
        "primitives": [
            {"type": _PRIMITIVE_NAMES.get(p.type, p.type), "dimensions": list(p.dimensions)} for p in msg.primitives
        ],
        "primitive_poses": [_pose_dict(p) for p in msg.primitive_poses],
        "mesh_files": [{"filename": f} for f in msg.mesh_files],
        "mesh_poses": [_pose_dict(p) for p in msg.mesh_poses],
    }


_PRIMITIVE_NAMES = {1: "box", 2: "sphere", 3: "cylinder"}  # shape_msgs/SolidPrimitive constants


def primitive_msg(shape) -> SolidPrimitive:
    """The shape_msgs/SolidPrimitive of a Box, Sphere or Cylinder (cylinder: [height, radius])."""
    if isinstance(shape, Box):
        return SolidPrimitive(type=SolidPrimitive.BOX, dimensions=list(shape.size))
    if isinstance(shape, Sphere):
        return SolidPrimitive(type=SolidPrimitive.SPHERE, dimensions=[shape.radius])
    return SolidPrimitive(type=SolidPrimitive.CYLINDER, dimensions=[shape.length, shape.radius])


def collision_object_msg(obj: CollisionObject, frame: str):
    """A manipulation_framework/CollisionObject of a scene object (pose in `frame`)."""
    msg = ObjectMsg(id=obj.id, frame_id=frame, pose=pose_msg_from_matrix(obj.pose))
    for shape, local in obj.shapes:
        if isinstance(shape, Mesh):
            msg.mesh_files.append(Path(shape.filename).resolve().as_uri())
            msg.mesh_poses.append(pose_msg_from_matrix(local))
            continue
        msg.primitives.append(primitive_msg(shape))
        msg.primitive_poses.append(pose_msg_from_matrix(local))
    return msg


def trajectory_msg(trajectory: Trajectory):
    """A trajectory_msgs/JointTrajectory of a timed core Trajectory."""
    msg = JointTrajectory(joint_names=list(trajectory.joint_names))
    for t, q, v, a in zip(trajectory.times, trajectory.positions, trajectory.velocities, trajectory.accelerations):
        msg.points.append(
            JointTrajectoryPoint(
                positions=q.tolist(),
                velocities=v.tolist(),
                accelerations=a.tolist(),
                time_from_start=rospy.Duration(float(t)),
            )
        )
    return msg
