"""The FK/IK services of a Robot: ~compute_fk and ~compute_ik."""

from __future__ import annotations

import logging

import numpy as np
import rospy
from geometry_msgs.msg import PoseStamped

from manipulation_framework.msg import JointPositions
from manipulation_framework.srv import (
    GetPositionFK,
    GetPositionFKResponse,
    GetPositionIK,
    GetPositionIKResponse,
)

from ..model.errors import UnreachableError
from ..model.names import frame_name
from ..robot.config import Robot
from .conversions import pose_from_msg, pose_msg_from_matrix
from .handlers import guarded, respond

log = logging.getLogger(__name__)


class KinematicsService:
    """Serves FK and IK of every move group of a Robot."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self._services = [
            rospy.Service("~compute_fk", GetPositionFK, guarded("compute_fk", self.handle_fk, GetPositionFKResponse)),
            rospy.Service("~compute_ik", GetPositionIK, guarded("compute_ik", self.handle_ik, GetPositionIKResponse)),
        ]

    def handle_fk(self, req) -> GetPositionFKResponse:
        """FK of the group's end link, in req.frame_id (default: group base)."""
        response = GetPositionFKResponse()

        def run() -> str:
            group = self.robot.group(req.group)
            response.joint_names = group.joint_names
            q = group.chain.check_configuration(np.array(req.positions, dtype=float))
            frame = frame_name(req.frame_id) or group.config.base_link
            matrix = np.linalg.inv(group.frame_transform(frame)) @ group.fk(q)
            response.pose = PoseStamped()
            response.pose.header.frame_id = frame
            response.pose.header.stamp = rospy.Time.now()
            response.pose.pose = pose_msg_from_matrix(matrix)
            return f"FK of {group.end_link} in {frame}"

        return respond(response, run)

    def handle_ik(self, req) -> GetPositionIKResponse:
        """All distinct IK solutions of the target, nearest the preferred configuration first."""
        response = GetPositionIKResponse()

        def run() -> str:
            group = self.robot.group(req.group)
            response.joint_names = group.joint_names
            seed = np.array(req.seed, dtype=float) if len(req.seed) else None
            result = group.ik(
                pose_from_msg(req.pose),
                max_solutions=int(req.max_solutions) or None,
                seed=seed,
                timeout=req.timeout if req.timeout != 0 else None,
            )
            response.solutions = [JointPositions(list(map(float, q))) for q in result.solutions]
            response.costs = list(map(float, result.costs))
            response.solver = result.solver
            response.solve_time = result.time
            if not result:
                raise UnreachableError(
                    f"no IK solution within the joint limits of group {group.name!r} (pose unreachable)"
                )
            return f"{len(result)} solution(s) from {result.solver}"

        return respond(response, run)
