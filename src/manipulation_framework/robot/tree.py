"""Poses of every link of the robot tree for full joint states (mimic joints followed), batched."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..model.errors import InvalidJointStateError
from .chain import rotations
from .urdf_model import ACTUATED, Joint, RobotModel


class TreeKinematics:
    """Forward kinematics of all links of a RobotModel, in its root frame."""

    def __init__(self, model: RobotModel) -> None:
        self.model = model
        children: dict[str, list[Joint]] = {}
        for joint in model.joints.values():
            children.setdefault(joint.parent, []).append(joint)
        order: list[Joint] = []
        stack = [model.root]
        while stack:  # parents before children
            link = stack.pop()
            for joint in children.get(link, []):
                order.append(joint)
                stack.append(joint.child)
        self.order = order
        self.variable_joints = [j.name for j in order if j.actuated]
        self.defaults = {j.name: min(max(0.0, j.limits.lower), j.limits.upper) for j in order if j.actuated}

    def joint_value(self, joint: Joint, values: Mapping[str, np.ndarray | float]) -> np.ndarray | float:
        """The position of `joint` from `values` (mimic joints follow their leader; missing: default)."""
        if joint.mimic is not None:
            leader = self.model.joints[joint.mimic.joint]
            return joint.mimic.multiplier * self.joint_value(leader, values) + joint.mimic.offset
        return values.get(joint.name, self.defaults[joint.name])

    def link_poses(
        self, values: Mapping[str, np.ndarray | float], batch: tuple[int, ...] = ()
    ) -> dict[str, np.ndarray]:
        """Root->link transforms, each (*batch, 4, 4), for joint values (scalars or arrays of shape batch)."""
        unknown = values.keys() - self.defaults.keys()
        if unknown:
            raise InvalidJointStateError(f"unknown joint(s) {sorted(unknown)} (robot joints: {self.variable_joints})")
        poses = {self.model.root: np.broadcast_to(np.eye(4), batch + (4, 4))}
        for joint in self.order:
            parent = poses[joint.parent] @ joint.origin
            if joint.type not in ACTUATED:  # fixed; floating and planar joints are held at zero
                poses[joint.child] = parent
                continue
            q = np.broadcast_to(np.asarray(self.joint_value(joint, values), dtype=float), batch)
            motion = np.broadcast_to(np.eye(4), batch + (4, 4)).copy()
            if joint.type == "prismatic":
                motion[..., :3, 3] = q[..., None] * joint.axis
            else:
                motion[..., :3, :3] = rotations(joint.axis, q)
            poses[joint.child] = parent @ motion
        return poses
