"""Conversions between ROS messages and the core's plain types."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Pose as PoseMsg
from geometry_msgs.msg import PoseStamped

from ..model.geometry import Pose, matrix_to_pose


def pose_from_msg(msg: PoseStamped) -> Pose:
    """The core Pose of a PoseStamped (validated later, when it is used)."""
    p, o = msg.pose.position, msg.pose.orientation
    return Pose((p.x, p.y, p.z), (o.x, o.y, o.z, o.w), msg.header.frame_id)


def pose_msg_from_matrix(matrix: np.ndarray) -> PoseMsg:
    """A geometry_msgs/Pose of a 4x4 transform."""
    position, quat = matrix_to_pose(matrix)
    msg = PoseMsg()
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in position)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = (float(v) for v in quat)
    return msg
