"""Node `kinematics_server`: loads the cell from rosparam and serves FK/IK."""

from __future__ import annotations

import sys

import rospy

from ..model.errors import ManipulationError
from .kinematics_service import KinematicsService
from .logging_bridge import forward_core_logging
from .params import robot_from_params


def main() -> int:
    """Run the node until shutdown; exit 1 with a clear message on an invalid configuration."""
    rospy.init_node("kinematics_server")
    forward_core_logging()
    try:
        robot = robot_from_params()
    except ManipulationError as exc:
        rospy.logfatal("invalid cell configuration: %s", exc)
        return 1
    KinematicsService(robot)
    groups = ", ".join(
        f"{g.name} ({g.solver.name if g.solver else 'no IK: a group of groups'})" for g in robot.groups.values()
    )
    rospy.loginfo("kinematics_server ready: groups %s", groups)
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
