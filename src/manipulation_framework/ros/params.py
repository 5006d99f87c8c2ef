"""Reading the cell configuration from rosparam (loaded there from config/ YAML by the launch files)."""

from __future__ import annotations

import rospy

from ..model.errors import ConfigError
from ..robot.config import Robot, build_robot


def robot_from_params(namespace: str = "~") -> Robot:
    """The Robot described by `<namespace>cell` and `<namespace>move_groups`; publishes robot_description."""
    data = {key: rospy.get_param(namespace + key, None) for key in ("cell", "move_groups")}
    if data["cell"] is None:
        raise ConfigError(f"parameter {rospy.resolve_name(namespace + 'cell')} is not set (load a cell YAML)")
    robot = build_robot(data, None, f"rosparam {rospy.resolve_name(namespace)}")
    rospy.set_param("robot_description", robot.urdf)
    return robot
