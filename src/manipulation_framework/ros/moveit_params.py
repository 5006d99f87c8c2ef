"""A MoveIt config package from the parameter server (what its planning_context.launch, ompl_planning.yaml
and controllers file put there) as our robot, planning parameters, controllers and simulated cell."""

from __future__ import annotations

import rospy

from ..model.errors import ConfigError, UnknownNameError
from ..planning.motion_planner import check_planner
from ..planning.planners import PLANNERS
from ..robot.config import Robot, build_robot
from ..robot.moveit_config import LoadedConfig, MoveItConfig, load_moveit_config
from ..runtime.cache import cache_dir

#: where the URDF and SRDF of a config package become files (on this node's host)
FOLDER = "moveit_config"


def moveit_config_from_params(namespace: str = "~") -> MoveItConfig | None:
    """The MoveIt config on the parameter server, or None when the node is given a cell YAML (`~cell`) or
    there is no robot_description_semantic."""
    if rospy.has_param(namespace + "cell") or not rospy.has_param("robot_description_semantic"):
        return None
    urdf = rospy.get_param("robot_description", None)
    source = f"the MoveIt config on the parameter server ({rospy.resolve_name('robot_description_semantic')})"
    if not isinstance(urdf, str) or not urdf.strip():
        raise ConfigError(f"{source}: robot_description (the URDF) is not set")
    private = rospy.get_param(namespace, {}) if rospy.has_param(namespace) else {}
    return MoveItConfig(
        urdf=urdf,
        srdf=str(rospy.get_param("robot_description_semantic")),
        kinematics=rospy.get_param("robot_description_kinematics", {}) or {},
        planning=rospy.get_param("robot_description_planning", {}) or {},
        ompl={k: v for k, v in private.items() if isinstance(v, dict) or k == "planner_configs"},
        controllers=list(private.get("controller_list") or []),
        source=source,
    )


def moveit_robot(namespace: str = "~") -> tuple[Robot, LoadedConfig] | None:
    """The robot of a MoveIt config on the parameter server and our configuration of it (None: there is
    none); what the package holds that is not used is logged once, by name."""
    config = moveit_config_from_params(namespace)
    if config is None:
        return None
    loaded = load_moveit_config(config, cache_dir(FOLDER))
    for name, (kind, settings) in sorted(loaded.planner_configs.items()):
        try:
            taken = PLANNERS.get(check_planner(kind)).settings
        except UnknownNameError:
            loaded.ignored.append(
                f"planner_configs/{name} (type {kind} is not a planner here: asking for it is refused)"
            )
            continue
        left = sorted(set(settings) - set(taken))
        if left:
            loaded.ignored.append(f"planner_configs/{name}/{{{', '.join(left)}}} (not settings of {kind})")
    robot = build_robot(loaded.cell, None, config.source)
    rospy.loginfo(
        "%s: a MoveIt config: groups %s, named targets %s, controllers %s",
        rospy.get_name(),
        sorted(robot.groups),
        {g: sorted(t) for g, t in loaded.named_targets.items()},
        sorted(loaded.controllers),
    )
    if loaded.ignored:
        rospy.loginfo("%s: read past (not used here): %s", rospy.get_name(), "; ".join(loaded.ignored))
    return robot, loaded


def sim_section(loaded: LoadedConfig, robot: Robot) -> dict:
    """The simulated cell of a MoveIt config (the `sim:` section): a joint-state controller, a trajectory
    controller per FollowJointTrajectory controller and a gripper controller per GripperCommand one, all
    started, the joints at the config's home."""
    controllers: dict[str, dict] = {
        "joint_state_controller": {"type": "joint_state_controller/JointStateController", "publish_rate": 125}
    }
    for c in loaded.controllers.values():
        if c.action_ns not in ("follow_joint_trajectory", "gripper_cmd"):
            served = "follow_joint_trajectory" if c.type == "FollowJointTrajectory" else "gripper_cmd"
            rospy.logwarn(
                "sim_cell: controller %s: the simulation serves %s/%s, not %s", c.name, c.name, served, c.action
            )
        if c.type == "FollowJointTrajectory":
            controllers[c.name] = {
                "type": "position_controllers/JointTrajectoryController",
                "joints": list(c.joints),
                "constraints": {"goal_time": 0.6, "stopped_velocity_tolerance": 0.05},
                "stop_trajectory_duration": 0.05,
            }
        else:
            controllers[c.name] = {"type": "position_controllers/GripperActionController", "joint": c.joints[0]}
    section = {
        "group": next(n for n, g in robot.groups.items() if not g.members),
        "initial_positions": loaded.initial_positions,
        "controllers": controllers,
        "start_controllers": list(controllers),
    }
    if any(c.type == "GripperCommand" for c in loaded.controllers.values()):
        section["gripper"] = {
            "closing_axis": [1, 0, 0],
            "approach_axis": [0, 0, 1],
            "depth": 0.03,
            "reach": [-0.05, 0.05],
        }
    return section
