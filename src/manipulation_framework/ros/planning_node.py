"""Node `planning_server`: the shared planning scene and the Locations Manager on ROS, and, with skills
and actions configured, the Skills Manager and the Action Manager over the robot's ROS interfaces.

Parameters (private): `cell`, `move_groups` (the cell YAML), `planning` (PlanningParams keys), `world`
(locations and scene objects to load at start, see locations/declarations.py), `tf_timeout` (s),
`acm_samples`, `padding` (m), `skills` (config/cells/*/skills.yaml: the `~run_skill` action runs skills on the
robot through `robot_interfaces`: {controller_manager, configuration_manager, tool_service,
action_timeout, ready_timeout}), `actions` (config/cells/*/actions.yaml: the pick, place, go_to and
execute_action servers at `~<group>/...` and the world model's services), `world_model` (the initial
world model; else the `world` section of `mission`, a mission file, whose `mission` steps are checked
against the actions), `world_model_file` (where the world model and what users added are kept and
resumed from), `reset_services` (std_srvs/Trigger services `~reset_world_model` calls first, such as
the simulated cell's `/sim_cell/reset_world`: a reset resets both), `discard_damaged_world_model`
(false: a damaged file stops the node), `queue_goals`
(false: a goal for a busy arm is refused with BUSY), `pipeline_file` (config/cells/*/pipeline.yaml: the
`~<pipeline_group>/plan_and_move` action and `~reload_pipeline`; `pipeline_controller` executes when
there are no skills), and `cell_file`, `world_file`, `skills_file`, `actions_file`, `mission_file` (the
YAML files those came from, set by the launch file: read strictly, so errors name their line and column,
and named in the start-up log).

Start-up: the configuration is parsed whole (a bad one: FATAL naming file, line, key and reason, exit 1);
the scene and its checkers are built and the planning services served; then the node waits, saying for
what, until every robot interface the skills need answers, checks the gripper against the world model,
and only then serves the skills, actions and world-model services and says it is ready.
"""

from __future__ import annotations

import functools
import math
import sys
import time
import traceback
from pathlib import Path

import rospy

from ..model.errors import ConfigError, ManipulationError
from ..model.yaml_file import load_yaml
from ..pipeline.cloud import prepare as prepare_filters
from ..pipeline.movers import direct_mover
from ..planning.compiled_planners import prepare_native
from ..runtime.memory import return_large_blocks
from ..stack import Section, Stack, StackConfig, arm_sections, build_stack
from .actions_service import ActionsService
from .execution_clients import DeclaredTrajectoryExecutor, ros_robot
from .goal_server import ArmGoals
from .logging_bridge import forward_core_logging
from .moveit_actions import MoveItActions, movers_of
from .moveit_params import moveit_robot
from .moveit_pick import MoveItPickPlace
from .moveit_scene_service import MoveItScene
from .moveit_service import MoveItPlanning
from .params import cell_summary, robot_from_params
from .pipeline_service import PipelineService
from .planning_service import JointStateMonitor, PlanningService
from .skills_service import SkillsService

#: s the node waits for the robot's interfaces by default (a launch may take minutes on a first run)
READY_TIMEOUT = 600.0


def section(name: str, key: str, file_param: str, namespace: str = "~", read=load_yaml) -> Section | None:
    """The rosparam `name` as a Section (None when unset), with the file `file_param` names read strictly
    (by `read`), so that errors name its line and column."""
    if not rospy.has_param(namespace + name):
        return None
    path = rospy.get_param(namespace + file_param, "")
    document = read(path) if path else None
    return Section(rospy.get_param(namespace + name), key, document, rospy.resolve_name(namespace + name))


def stack_config(namespace: str = "~", moveit: tuple | None = None) -> StackConfig:
    """The stack's configuration from rosparam (and the files it came from, each read once), of the
    MoveIt config `moveit` (robot, LoadedConfig) when there is one; ConfigError when invalid."""
    robot = moveit[0] if moveit is not None else robot_from_params(namespace)
    planning = {**(moveit[1].planning if moveit is not None else {}), **rospy.get_param(namespace + "planning", {})}
    read = functools.lru_cache(maxsize=None)(load_yaml)  # the mission file holds two sections
    world_model = section("world_model", "world", "mission_file", namespace, read)
    if world_model is None:
        world_model = section("mission/world", "world", "mission_file", namespace, read)
    path = rospy.get_param(namespace + "world_model_file", "")
    skills = section("skills", "skills", "skills_file", namespace, read)
    actions = section("actions", "actions", "actions_file", namespace, read)
    return StackConfig(
        robot,
        planning,
        int(rospy.get_param(namespace + "acm_samples", 2000)),
        float(rospy.get_param(namespace + "padding", 0.0)),
        world=section("world", "", "world_file", namespace, read),
        arms=arm_sections(skills, actions),
        world_model=world_model,
        mission=section("mission/mission", "mission", "mission_file", namespace, read),
        world_model_file=Path(path).expanduser() if path else None,
        discard_damaged_world_model=bool(rospy.get_param(namespace + "discard_damaged_world_model", False)),
    )


def interfaces_of(group: str, several: bool, namespace: str = "~") -> dict:
    """The `robot_interfaces` parameters of an arm: the node's, with the arm's own entries over them
    (`robot_interfaces/arms/<group>`); of several arms, each has its own configuration manager, by default
    the configuration manager's for that arm (`/configuration_manager/<group>`)."""
    params = dict(rospy.get_param(namespace + "robot_interfaces", {}) or {})
    own = dict((params.pop("arms", None) or {}).get(group) or {})
    if several and "configuration_manager" not in own:
        own["configuration_manager"] = f"{params.get('configuration_manager', '/configuration_manager')}/{group}"
    return {**params, **own}


class PlanningNode:
    """The node's parts: the stack, its planning services, and the robot-facing servers once ready."""

    def __init__(self, namespace: str = "~") -> None:
        moveit = moveit_robot(namespace)  # a MoveIt config package instead of a cell YAML
        self.moveit_config = moveit[1] if moveit is not None else None
        config = stack_config(namespace, moveit)
        rospy.loginfo("planning_server: %s", cell_summary(config.robot, namespace))
        monitor: list[JointStateMonitor] = []

        def robot(scene, group: str):
            if not monitor:  # one joint-state monitor of the scene, whatever the arms
                monitor.append(JointStateMonitor(scene))
            return ros_robot(monitor[0], interfaces_of(group, len(config.arms) > 1, namespace))

        self.stack: Stack = build_stack(config, robot if config.arms else None)
        self.namespace = namespace
        self.service = PlanningService(
            self.stack.locations, float(rospy.get_param(namespace + "tf_timeout", 0.5)), monitor[0] if monitor else None
        )
        configs = self.moveit_config.planner_configs if self.moveit_config is not None else {}
        self.moveit = MoveItPlanning(self.stack.locations, config.robot, self.service.frames, configs)
        self.moveit_scene = MoveItScene(self.service, config.robot)
        if self.stack.sync is not None:  # what users added is kept with the world model
            if self.stack.sync.user:
                rospy.loginfo("planning_server: %s", self.service.restore(self.stack.sync.user))
            self.service.persist = self.keep_user
        world = config.world
        locations, objects = len(self.stack.locations.names()), len(self.stack.scene.object_ids())
        rospy.loginfo("planning_server: %s", world_summary(world, locations, objects))

    def keep_user(self, user: dict) -> None:
        """Writes what users added into the world model's file."""
        self.stack.sync.user = user
        self.stack.sync.save()

    def serve_robot(self) -> None:
        """Waits until the robot answers, then serves the skills, the actions and the world model."""
        stack, namespace = self.stack, self.namespace
        queue = bool(rospy.get_param(namespace + "queue_goals", False))
        groups = list(stack.arms) or sorted(stack.locations.groups)[:1]
        arms = {g: ArmGoals(g, queue) for g in groups}  # every server that moves an arm, one goal at a time
        if stack.arms:
            interfaces = rospy.get_param(namespace + "robot_interfaces", {})
            timeout = float(interfaces.get("ready_timeout", READY_TIMEOUT))
            started = time.monotonic()
            for arm in stack.arms.values():
                arm.skills.wait_for_robot(max(1.0, timeout - (time.monotonic() - started)), stopped=rospy.is_shutdown)
            rospy.loginfo("planning_server: the robot answers (waited %.1f s)", time.monotonic() - started)
            # ~run_skill: the first arm's (a one-arm cell's); ~<group>/run_skill: every arm's
            self.arm_skills = [SkillsService(a.skills, arms[g], f"~{g}/run_skill") for g, a in stack.arms.items()]
            self.service.skills = SkillsService(stack.arms[groups[0]].skills, arms[groups[0]])
        if stack.actions is not None:
            resets = rospy.get_param(namespace + "reset_services", [])  # a list, or names apart by spaces
            resets = resets.split() if isinstance(resets, str) else [str(r) for r in resets or []]
            self.service.actions = ActionsService(stack, self.service, arms, resets)
        movers = movers_of(stack, self._declared_movers())
        for group in movers:
            arms.setdefault(group, ArmGoals(group, queue))
        self.moveit_actions = MoveItActions(self.moveit, self.moveit_scene, arms, movers)
        self.moveit_pick = MoveItPickPlace(stack, self.moveit, self.moveit_scene, arms)
        pipeline_file = rospy.get_param(namespace + "pipeline_file", "")
        if pipeline_file:  # the second paper's plan_and_move server
            pipeline_group = rospy.get_param(namespace + "pipeline_group", sorted(stack.locations.groups)[0])
            controller = rospy.get_param(namespace + "pipeline_controller", "")
            path = Path(pipeline_file).expanduser()
            goals = arms.get(pipeline_group) or ArmGoals(pipeline_group, queue)
            self.service.pipeline = PipelineService(self.service, pipeline_group, path, controller, goals)
            steps = ", ".join(s.name for s in self.service.pipeline.pipeline.config.steps)
            rospy.loginfo("planning_server: %s/plan_and_move from %s: %s", pipeline_group, pipeline_file, steps)

    def _declared_movers(self):
        """The groups' movers over a MoveIt config's FollowJointTrajectory controllers (none without one),
        once every such controller's action server and the joints' states answer."""
        loaded = self.moveit_config
        declared = {
            c.name: (c.action, c.joints)
            for c in (loaded.controllers.values() if loaded is not None else ())
            if c.type == "FollowJointTrajectory"
        }
        if not declared:
            return lambda _group: None
        executor = DeclaredTrajectoryExecutor(declared)
        timeout = float(rospy.get_param(self.namespace + "robot_interfaces/ready_timeout", READY_TIMEOUT))
        wait_for_controllers(executor, self.service.joint_states, timeout)
        groups = self.stack.locations.groups

        def mover(group: str):
            joints = set(groups[group].joint_names)
            fits = [c for c in loaded.controllers.values() if c.name in declared and joints <= set(c.joints)]
            if not fits:
                return None
            chosen = sorted(fits, key=lambda c: (not c.default, len(c.joints)))[0]
            return direct_mover(executor, self.service.joint_states, chosen.name)

        return mover


def wait_for_controllers(executor, joint_states, timeout: float) -> None:
    """Waits, saying for what, until every declared controller's action server answers and every joint
    they drive has a state; ManipulationError naming what never answered."""
    started = time.monotonic()
    joints = sorted({j for c in executor.controllers() for j in executor.joints(c)})
    last_said = -math.inf
    while not rospy.is_shutdown():
        missing = [executor.action_name(c) for c in executor.controllers() if not executor.reachable(c)]
        if joint_states.positions(joints) is None:
            missing.append(f"/joint_states of {joints}")
        if not missing:
            rospy.loginfo("planning_server: the controllers answer (waited %.1f s)", time.monotonic() - started)
            return
        waited = time.monotonic() - started
        if waited > timeout:
            raise ManipulationError(f"no answer within {timeout:g} s from {', '.join(missing)}")
        if waited - last_said >= 10.0:
            rospy.loginfo("planning_server: waiting for %s", ", ".join(missing))
            last_said = waited
        time.sleep(0.1)


def world_summary(world: Section | None, locations: int, objects: int) -> str:
    """One line naming the world loaded: its counts, rosparam name and file."""
    if world is None:
        return (
            f"no world: parameter {rospy.resolve_name('~world')} is not set ({locations} locations, {objects} objects)"
        )
    source = f"rosparam {world.name}" + (f" (world_file {world.document.path})" if world.document is not None else "")
    return f"world from {source}: {locations} locations, {objects} objects"


def fatal(message: str) -> int:
    """Logs FATAL, shuts rospy down (no thread of it keeps the process alive) and returns 1."""
    rospy.logfatal("planning_server: %s", message)
    rospy.signal_shutdown(message)
    time.sleep(1.0)  # rosout takes the line before the process ends
    return 1


def main() -> int:
    """Run until shutdown; exit 1, serving nothing, on an invalid configuration or a robot that never answers."""
    rospy.init_node("planning_server")
    started = time.monotonic()
    return_large_blocks()  # a long-running process: checker arrays go back to the system
    forward_core_logging()
    engine = prepare_native()  # built or loaded and checked now, never inside a plan (a failure is logged)
    filters = prepare_filters()  # the same for the point-cloud filters of the pipeline
    try:
        node = PlanningNode()
    except ConfigError as exc:
        return fatal(f"invalid configuration, nothing is served: {exc}")
    except ManipulationError as exc:
        return fatal(f"cannot start, nothing is served: {exc}")
    except Exception:  # noqa: BLE001  (a bug: said with its traceback, and the node still ends)
        return fatal(f"internal error at start, nothing is served:\n{traceback.format_exc()}")
    stack = node.stack
    warmed = stack.locations.warm_up()  # before any server: a first goal does not wait for it
    try:
        node.serve_robot()
    except ManipulationError as exc:
        return fatal(f"{exc}; the skills and actions are not served")
    if stack.actions is not None:
        state = stack.world.snapshot()
        rospy.loginfo(
            "planning_server: actions %s on group %s; world model %s (%d boxes, %d objects, %d slots)%s",
            ", ".join(stack.actions.actions()),
            ", ".join(g for g, a in stack.arms.items() if a.actions is not None),
            stack.world_source,
            len(state.boxes),
            len(state.objects),
            len(state.slots),
            f", kept in {stack.sync.path}" if stack.sync.path else " (not kept: ~world_model_file is not set)",
        )
    rospy.loginfo(
        "planning_server ready in %.1f s: groups %s, %d locations, %d objects; %s; %s; collision checkers warmed "
        "up in %.1f s",
        time.monotonic() - started,
        sorted(stack.locations.groups),
        len(stack.locations.names()),
        len(stack.scene.object_ids()),
        engine.message,
        filters.message,
        warmed,
    )
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
