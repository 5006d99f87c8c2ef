"""Node `planning_server`: the shared planning scene and the Locations Manager on ROS.

Parameters (private): `cell`, `move_groups` (the cell YAML), `planning` (PlanningParams
keys), `world` (locations and scene objects to load at start, see locations/world_yaml.py),
`tf_timeout` (s), `acm_samples`, `padding` (m), `skills` (config/skills/*.yaml: when set, the
`~run_skill` action runs skills on the robot through `robot_interfaces`: {controller_manager,
configuration_manager, tool_service, action_timeout}), `actions` (config/actions/*.yaml: the
pick, place, go_to and execute_action servers at `~<group>/...` and the world model's services),
`world_model` (the initial world model; else the `world` section of `mission`, a mission file),
`world_model_file` (where the world model and what users added are kept and resumed from), and
`pipeline_file` (config/pipeline/*.yaml: the `~<pipeline_group>/plan_and_move` action and
`~reload_pipeline`; `pipeline_controller` executes when there are no skills), and
`cell_file`, `world_file` (the YAML files
those came from, set by the launch file: named in the start-up log, relative paths resolved
from their folders).
"""

from __future__ import annotations

import sys
from pathlib import Path

import rospy

from ..actions.base import ActionContext
from ..actions.manager import ActionManager, load_actions
from ..actions.world_file import fingerprint, world_state_from_dict
from ..actions.world_sync import WorldSync, open_world_model
from ..locations.manager import LocationsManager
from ..locations.world_yaml import world_from_dict
from ..model.errors import ConfigError, ManipulationError
from ..model.memory import return_large_blocks
from ..pipeline.cloud import prepare as prepare_filters
from ..planning.compiled_planners import prepare_native
from ..planning.params import PlanningParams
from ..scene.planning_scene import PlanningScene
from ..skills.context import SkillsConfig
from .actions_service import ActionsService
from .logging_bridge import forward_core_logging
from .params import cell_summary, robot_from_params
from .pipeline_service import PipelineService
from .planning_service import PlanningService
from .skills_service import SkillsService, skills_manager


def build(namespace: str = "~") -> PlanningService:
    """Everything the node serves, from rosparam; raises ManipulationError on bad configuration."""
    robot = robot_from_params(namespace)
    rospy.loginfo("planning_server: %s", cell_summary(robot, namespace))
    samples = int(rospy.get_param(namespace + "acm_samples", 2000))
    scene = PlanningScene.of_cell(robot, rospy.get_param(namespace + "padding", 0.0), samples)
    params = PlanningParams.from_dict(rospy.get_param(namespace + "planning", {}), "~planning")
    manager = LocationsManager(scene, robot.groups, params)
    service = PlanningService(manager, float(rospy.get_param(namespace + "tf_timeout", 0.5)))
    world_file = rospy.get_param(namespace + "world_file", "")
    world = rospy.get_param(namespace + "world", None)
    locations, objects = world_from_dict(world, Path(world_file).parent if world_file else None)
    rospy.loginfo("planning_server: %s", world_summary(world, len(locations), len(objects), namespace, world_file))
    for obj, frame in objects:
        scene.add_object(obj, frame)
    if locations:
        manager.add_locations(locations)
    service.markers.publish()
    skills = rospy.get_param(namespace + "skills", None)
    if skills is not None:  # the Skills Manager, over ROS clients of the robot
        config = SkillsConfig.from_dict(skills, rospy.resolve_name(namespace + "skills"))
        clients = rospy.get_param(namespace + "robot_interfaces", {})
        service.skills = SkillsService(skills_manager(config, manager, service.joint_states, clients))
        rospy.loginfo(
            "planning_server: skills %s on group %s", ", ".join(service.skills.manager.skills()), config.group
        )
    actions = rospy.get_param(namespace + "actions", None)
    if actions is not None:
        service.actions = actions_service(service, actions, world, namespace)
    pipeline_file = rospy.get_param(namespace + "pipeline_file", "")
    if pipeline_file:  # the second paper's plan_and_move server
        group = rospy.get_param(namespace + "pipeline_group", sorted(manager.groups)[0])
        controller = rospy.get_param(namespace + "pipeline_controller", "")
        manager.warm_up()  # before the server starts: a first goal does not wait for it
        service.pipeline = PipelineService(service, group, Path(pipeline_file).expanduser(), controller)
        config = service.pipeline.pipeline.config
        rospy.loginfo(
            "planning_server: %s/plan_and_move from %s: %s; moves %s",
            group,
            pipeline_file,
            ", ".join(s.name for s in config.steps),
            sorted(config.moves),
        )
    return service


def actions_service(service: PlanningService, actions: dict, world: object, namespace: str) -> ActionsService:
    """The Action Manager and the world model on ROS (`~actions`, `~world_model` or `~mission/world`,
    `~world_model_file`); what users added before a restart is restored."""
    if service.skills is None:
        raise ConfigError(f"{rospy.resolve_name(namespace + 'actions')} needs the skills (set {namespace}skills)")
    config, sequences, python = load_actions(actions, rospy.resolve_name(namespace + "actions"))
    key = "world_model" if rospy.has_param(namespace + "world_model") else "mission/world"
    initial_doc = rospy.get_param(namespace + key, None)
    initial = world_state_from_dict(initial_doc, rospy.resolve_name(namespace + key))
    path = rospy.get_param(namespace + "world_model_file", "")
    manager = service.manager
    sync = WorldSync(service.scene, manager, config.links, Path(path).expanduser() if path else None)
    model, source = open_world_model(
        sync, initial, fingerprint=fingerprint({"world_model": initial_doc, "world": world})
    )
    if sync.user:
        rospy.loginfo("planning_server: %s", service.restore(sync.user))

    def persist(user: dict) -> None:
        sync.user = user
        sync.save()

    service.persist = persist
    manager.warm_up()  # before the servers start: a first goal does not wait for it
    context = ActionContext(config, service.skills.manager, model, manager, service.scene)
    types = (initial_doc or {}).get("types") or {}
    actions_ = ActionsService(
        ActionManager(context, sequences, python), initial, types, service.frames.in_planning_frame, service.scene.frame
    )
    state = model.snapshot()
    rospy.loginfo(
        "planning_server: actions %s on group %s; world model %s (%d boxes, %d objects, %d slots)%s",
        ", ".join(actions_.manager.actions()),
        config.group,
        source,
        len(state.boxes),
        len(state.objects),
        len(state.slots),
        f", kept in {path}" if path else " (not kept: ~world_model_file is not set)",
    )
    return actions_


def world_summary(world: object, locations: int, objects: int, namespace: str, world_file: str) -> str:
    """One line naming the world loaded: its counts, rosparam namespace and file."""
    name = rospy.resolve_name(namespace + "world")
    if world is None:
        return f"no world: parameter {name} is not set (0 locations, 0 objects)"
    source = f"rosparam {name}" + (f" (world_file {world_file})" if world_file else "")
    return f"world from {source}: {locations} locations, {objects} objects"


def main() -> int:
    """Run until shutdown; exit 1 with a clear message on an invalid configuration."""
    rospy.init_node("planning_server")
    return_large_blocks()  # a long-running process: checker arrays go back to the system
    forward_core_logging()
    engine = prepare_native()  # built or loaded and checked now, never inside a plan (a failure is logged)
    filters = prepare_filters()  # the same for the point-cloud filters of the pipeline
    try:
        service = build()
    except ManipulationError as exc:
        rospy.logfatal("planning_server: invalid configuration: %s", exc)
        return 1
    manager = service.manager
    warmed = manager.warm_up()
    rospy.loginfo(
        "planning_server ready: groups %s, %d locations, %d objects; %s; %s; collision checkers warmed up in %.1f s",
        sorted(manager.groups),
        len(manager.names()),
        len(service.scene.object_ids()),
        engine.message,
        filters.message,
        warmed,
    )
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
