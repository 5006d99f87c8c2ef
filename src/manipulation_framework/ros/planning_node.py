"""Node `planning_server`: the shared planning scene and the Locations Manager on ROS.

Parameters (private): `cell`, `move_groups` (the cell YAML), `planning` (PlanningParams
keys), `world` (locations and scene objects to load at start, see locations/world_yaml.py),
`tf_timeout` (s), `acm_samples`.
"""

from __future__ import annotations

import sys

import rospy

from ..locations.manager import LocationsManager
from ..locations.world_yaml import world_from_dict
from ..model.errors import ManipulationError
from ..planning.params import PlanningParams
from ..scene.acm import default_allowed
from ..scene.planning_scene import PlanningScene
from ..scene.robot_body import RobotBody
from .logging_bridge import forward_core_logging
from .params import robot_from_params
from .planning_service import PlanningService


def build(namespace: str = "~") -> PlanningService:
    """Everything the node serves, from rosparam; raises ManipulationError on bad configuration."""
    robot = robot_from_params(namespace)
    body = RobotBody(robot.model, rospy.get_param(namespace + "padding", 0.0))
    allowed = default_allowed(body, robot.urdf, samples=int(rospy.get_param(namespace + "acm_samples", 2000)))
    scene = PlanningScene(body, allowed)
    params = PlanningParams.from_dict(rospy.get_param(namespace + "planning", {}), "~planning")
    manager = LocationsManager(scene, robot.groups, params)
    service = PlanningService(manager, float(rospy.get_param(namespace + "tf_timeout", 0.5)))
    locations, objects = world_from_dict(rospy.get_param(namespace + "world", {}))
    for obj, frame in objects:
        scene.add_object(obj, frame)
    if locations:
        manager.add_locations(locations)
    service.markers.publish()
    return service


def main() -> int:
    """Run until shutdown; exit 1 with a clear message on an invalid configuration."""
    rospy.init_node("planning_server")
    forward_core_logging()
    try:
        service = build()
    except ManipulationError as exc:
        rospy.logfatal("planning_server: invalid configuration: %s", exc)
        return 1
    manager = service.manager
    rospy.loginfo(
        "planning_server ready: groups %s, %d locations, %d objects",
        sorted(manager.groups),
        len(manager.names()),
        len(service.scene.object_ids()),
    )
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
