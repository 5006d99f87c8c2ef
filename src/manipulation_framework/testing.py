"""The whole framework over the simulated cell in one process, without ROS: for tests, benches and
users who try their own actions before they run them on a robot.

    stack = SimStack.from_files("config/cells/ur10/cell.yaml", "config/cells/ur10/sim.yaml",
                                "config/cells/ur10/skills.yaml", "config/cells/ur10/actions.yaml",
                                world="config/cells/ur10/world.yaml", mission="config/cells/ur10/mission.yaml")
    print(stack.actions.run("pick", {"object_types": ["cube"]}))
    stack.close()

`SimStack.of_cell("config/cells/two_arm")` takes a cell folder's files; of several arms, `stack.stack.arms`
holds each arm's Skills Manager and Action Manager by move group.

The framework side is what the planning node builds (one scene, the Locations Manager, the Skills
Manager, the world model and the Action Manager); the execution interfaces are the simulated
cell's in-process adapters instead of ROS clients.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .actions.manager import ActionManager
from .actions.world_file import world_state_from_dict
from .actions.world_model import WorldModel
from .actions.world_state import WorldState
from .execution.interfaces import RobotInterfaces
from .locations.manager import LocationsManager
from .model.geometry import pose_to_matrix
from .robot.config import Robot, load_robot
from .scene.planning_scene import PlanningScene
from .sim.adapters import (
    SimConfigurationSwitcher,
    SimGripperDriver,
    SimJointStates,
    SimToolDriver,
    SimTrajectoryExecutor,
)
from .sim.cell import SimCell, SimConfig
from .sim.configuration_manager import ConfigurationManager, parse_configurations
from .skills.manager import SkillsManager
from .stack import Section, Stack, StackConfig, arm_sections, build_stack


@dataclass
class SimStack:
    """The simulated cell stepping in its own thread, and the framework over it (`stack.build_stack`)."""

    robot: Robot
    cell: SimCell
    stack: Stack

    @property
    def scene(self) -> PlanningScene:
        return self.stack.scene

    @property
    def locations(self) -> LocationsManager:
        return self.stack.locations

    @property
    def skills(self) -> SkillsManager:
        return self.stack.skills

    @property
    def world(self) -> WorldModel:
        return self.stack.world

    @property
    def actions(self) -> ActionManager:
        return self.stack.actions

    @classmethod
    def from_files(
        cls,
        cell: str | Path,
        sim: str | Path,
        skills: str | Path,
        actions: str | Path,
        world: str | Path | None = None,
        mission: str | Path | None = None,
        world_model_file: Path | None = None,
        planning: dict | None = None,
        robot: Robot | None = None,
        acm_samples: int = 300,
        discard_damaged_world_model: bool = False,
    ) -> SimStack:
        """Everything from the cell's YAML files (world: locations and scene objects; mission: its
        `world:` section is the initial world model, its `mission:` steps are checked; world_model_file:
        where it is kept); ConfigError names the file, line, column and key of what is wrong."""
        robot = robot or load_robot(Path(cell))
        world_model = mission_steps = None
        if mission is not None:
            world_model = Section.of_file(mission, "world", "mission file")
            if isinstance(world_model.document.data, dict) and "mission" in world_model.document.data:
                mission_steps = Section(world_model.document.data["mission"], "mission", world_model.document)
        initial = world_model.parse(world_state_from_dict) if world_model is not None else None
        sim_cell, managers = sim_cell_of(robot, sim, initial)

        def interfaces(scene: PlanningScene, group: str) -> RobotInterfaces:
            """The arm's interfaces: the cell's, with the arm's own configuration manager when it has one."""
            return RobotInterfaces(
                SimTrajectoryExecutor(sim_cell),
                SimGripperDriver(sim_cell),
                SimToolDriver(sim_cell),
                SimConfigurationSwitcher(managers.get(group) or managers[""]),
                SimJointStates(sim_cell),
            )

        config = StackConfig(
            robot,
            planning or {},
            acm_samples,
            world=Section.of_file(world, what="world file") if world is not None else None,
            arms=arm_sections(
                Section.of_file(skills, "skills", "skills file"), Section.of_file(actions, "actions", "actions file")
            ),
            world_model=world_model,
            mission=mission_steps,
            world_model_file=world_model_file,
            discard_damaged_world_model=discard_damaged_world_model,
        )
        stack = build_stack(config, interfaces)
        sim_cell.start()
        return cls(robot, sim_cell, stack)

    @classmethod
    def of_cell(cls, folder: str | Path, mission: str | Path | None = None, **options) -> SimStack:
        """Everything from a cell's folder (config/cells/<name>/: cell, sim, skills, actions, world and
        mission YAML files; `mission`: another mission file), `options` as from_files takes them."""
        folder = Path(folder)
        files = [folder / f"{kind}.yaml" for kind in ("cell", "sim", "skills", "actions")]
        return cls.from_files(
            *files, world=folder / "world.yaml", mission=mission or folder / "mission.yaml", **options
        )

    def close(self) -> None:
        """Stops the simulated cell's thread."""
        self.cell.close()


def sim_cell_of(
    robot: Robot, sim: str | Path, world_model: WorldState | None = None
) -> tuple[SimCell, dict[str, ConfigurationManager]]:
    """The simulated cell of a sim YAML file and the configuration managers over its controllers: one
    ('' : every arm's) for a list of `control_configurations`, one per arm for a mapping of them by move
    group; the objects of `world_model` (None: those of the sim file's world_model) are simulated."""
    section = Section.of_file(sim, what="sim file")
    doc = section.data if isinstance(section.data, dict) else {}
    data = dict(doc.get("sim") or {})
    if world_model is not None:
        data["world_model"] = world_model
    config = section.document.parse(lambda: SimConfig.from_dict(data, "sim", section.base_dir))
    cell = SimCell(robot, config)
    entries = doc.get("control_configurations")
    per_arm = entries.items() if isinstance(entries, dict) else [("", entries)]
    managers = {}
    for group, data in per_arm:
        where = f"control_configurations.{group}" if group else "control_configurations"
        configurations = section.document.parse(lambda d=data, w=where: parse_configurations(d, w))
        managers[group] = ConfigurationManager(configurations, cell.controllers)
    return cell, managers


@dataclass(frozen=True)
class Cancel:
    """One step of the cancel tests: an action canceled `delay` s into `phase` (after `first` is run, when
    given), what the gripper holds after the cancel, and the action that must then succeed."""

    action: str
    params: dict
    phase: str
    delay: float
    holding: str
    next_action: str
    next_params: dict
    first: tuple[str, dict] | None = None


#: every phase of a pick (approach, close, lift) and of a place (transfer, release, leave), one after
#: the other in the UR10 demo cell from its configured world
CANCELS = (
    Cancel(
        "pick", {"object_names": ["cube_1"]}, "going to the approach", 0.5, "", "pick", {"object_names": ["cube_1"]}
    ),
    Cancel(
        "place", {"slot_names": ["tray_0"]}, "going to the approach", 0.5, "cube_1", "place", {"slot_names": ["tray_0"]}
    ),
    Cancel(
        "pick", {"object_names": ["cube_2"]}, "approaching the grasp", 0.3, "", "pick", {"object_names": ["cube_2"]}
    ),
    Cancel(
        "place", {"slot_names": ["tray_1"]}, "going to the release", 0.3, "cube_2", "place", {"slot_names": ["tray_1"]}
    ),
    Cancel("pick", {"object_names": ["cube_3"]}, "grasping", 0.3, "", "pick", {"object_names": ["cube_3"]}),
    Cancel("place", {"slot_names": ["tray_2"]}, "releasing", 0.2, "", "pick", {"object_names": ["bolt_1"]}),
    Cancel(
        "place",
        {"slot_names": ["conveyor"]},
        "returning to the approach",
        0.2,
        "",
        "pick",
        {"object_names": ["bolt_2"]},
    ),
    Cancel(
        "pick",
        {"object_names": ["bolt_3"]},
        "returning to the approach",
        0.2,
        "bolt_3",
        "place",
        {"slot_names": ["conveyor"]},
        first=("place", {"slot_names": ["conveyor"]}),
    ),
)


#: the two-arm cell's both_arms group (config/cells/two_arm): a start and a goal whose straight line runs
#: the left forearm through the right one while it moves away (found by search over tool-down poses);
#: free of the cell's fixtures and of the mission's boxes and trays
BOTH_ARMS_START = (-1.1098, -1.1461, 1.3719, 1.345, 1.5708, -1.1098, -2.3264, -2.6697, 0.6222, 3.6182, 1.5708, -2.3264)
BOTH_ARMS_GOAL = (-0.7181, -1.2702, 1.0505, 1.7905, 1.5708, -0.7181, -2.1185, -3.1482, 0.9279, 3.791, 1.5708, -2.1185)


def world_disagreements(
    model: Iterable[tuple[str, str, np.ndarray]], cell: Iterable[tuple[str, np.ndarray]], held: str, tolerance=0.01
) -> list[str]:
    """Where a world model and a simulated world's ground truth disagree, in words ([] : they agree).

    `model`: every object of the world model as (name, place as ObjectState.place says it, world pose);
    `cell`: every object of the simulated world as (name, world pose); `held`: what its gripper holds ('' :
    nothing). What the gripper holds must be the same, and every object the model has in a box or a slot must
    lie within `tolerance` m of where the model has it. Objects the model no longer has (carried away by an
    infinite slot) may lie anywhere."""
    model, poses, out = list(model), dict(cell), []
    model_held = next((name for name, place, _ in model if place == "the gripper"), "")
    if model_held != held:
        out.append(f"held: the world model says {model_held!r}, the cell {held!r}")
    for name, place, pose in sorted(model, key=lambda entry: entry[0]):
        if place == "the gripper":
            continue
        if name not in poses:
            out.append(f"{name}: in {place} for the world model, not in the cell")
        elif np.linalg.norm(poses[name][:3, 3] - pose[:3, 3]) > tolerance:
            off = np.linalg.norm(poses[name][:3, 3] - pose[:3, 3])
            out.append(f"{name}: in {place} for the world model, {1000 * off:.0f} mm from there in the cell")
    return out


def answer_disagreements(objects, truth) -> list[str]:
    """world_disagreements of two ROS answers: the planning node's list_objects objects and the simulated
    cell's get_world response."""

    def matrix(pose) -> np.ndarray:
        p, q = pose.position, pose.orientation
        return pose_to_matrix((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))

    model = [(o.name, o.place, matrix(o.pose)) for o in objects]
    return world_disagreements(model, [(n, matrix(p)) for n, p in zip(truth.names, truth.poses)], truth.held)


def model_objects(state: WorldState) -> list[tuple[str, str, np.ndarray]]:
    """A world state's objects as world_disagreements takes them."""
    return [(name, o.place, o.pose) for name, o in state.objects.items()]
