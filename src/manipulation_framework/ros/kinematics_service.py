"""The FK/IK services of a Robot: ~compute_fk and ~compute_ik."""

from __future__ import annotations

import logging

import numpy as np
import rospy
from geometry_msgs.msg import PoseStamped

from manipulation_framework.msg import ErrorCodes, JointPositions
from manipulation_framework.srv import (
    GetPositionFK,
    GetPositionFKResponse,
    GetPositionIK,
    GetPositionIKResponse,
)

from ..model.codes import Code, code_for
from ..model.errors import ManipulationError
from ..robot.config import Robot
from .conversions import pose_from_msg, pose_msg_from_matrix

log = logging.getLogger(__name__)


def _fail(response, exc: Exception):
    response.code = ErrorCodes(int(code_for(exc)))
    response.message = str(exc)
    rospy.logwarn("%s", response.message)
    return response


class KinematicsService:
    """Serves FK and IK of every move group of a Robot."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self._services = [
            rospy.Service("~compute_fk", GetPositionFK, self.handle_fk),
            rospy.Service("~compute_ik", GetPositionIK, self.handle_ik),
        ]

    def handle_fk(self, req) -> GetPositionFKResponse:
        """FK of the group's end link, in req.frame_id (default: group base)."""
        response = GetPositionFKResponse()
        try:
            group = self.robot.group(req.group)
            response.joint_names = group.joint_names
            q = group.chain.check_configuration(np.array(req.positions, dtype=float))
            frame = req.frame_id or group.config.base_link
            matrix = np.linalg.inv(group.frame_transform(frame)) @ group.fk(q)
        except ManipulationError as exc:
            return _fail(response, exc)
        response.pose = PoseStamped()
        response.pose.header.frame_id = frame
        response.pose.header.stamp = rospy.Time.now()
        response.pose.pose = pose_msg_from_matrix(matrix)
        response.code = ErrorCodes(int(Code.SUCCESS))
        response.message = f"FK of {group.end_link} in {frame}"
        return response

    def handle_ik(self, req) -> GetPositionIKResponse:
        """All distinct IK solutions of the target, nearest the preferred configuration first."""
        response = GetPositionIKResponse()
        try:
            group = self.robot.group(req.group)
            response.joint_names = group.joint_names
            seed = np.array(req.seed, dtype=float) if len(req.seed) else None
            result = group.ik(
                pose_from_msg(req.pose),
                max_solutions=int(req.max_solutions) or None,
                seed=seed,
                timeout=req.timeout if req.timeout > 0 else None,
            )
        except ManipulationError as exc:
            return _fail(response, exc)
        response.solutions = [JointPositions(list(map(float, q))) for q in result.solutions]
        response.costs = list(map(float, result.costs))
        response.solver = result.solver
        response.solve_time = result.time
        if result:
            response.code = ErrorCodes(int(Code.SUCCESS))
            response.message = f"{len(result)} solution(s) from {result.solver}"
        else:
            response.code = ErrorCodes(int(Code.NO_IK_SOLUTION))
            response.message = f"no IK solution within the joint limits of group {group.name!r} (pose unreachable)"
        return response
