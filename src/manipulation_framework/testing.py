"""The whole framework over the simulated cell in one process, without ROS: for tests, benches and
users who try their own actions before they run them on a robot.

    stack = SimStack.from_files("config/cells/ur10_cell.yaml", "config/sim/ur10_sim.yaml",
                                "config/skills/ur10_skills.yaml", "config/actions/ur10_actions.yaml",
                                world="config/worlds/cell_demo.yaml", mission="config/missions/ur10_mission.yaml")
    print(stack.actions.run("pick", {"object_types": ["cube"]}))
    stack.close()

The framework side is what the planning node builds (one scene, the Locations Manager, the Skills
Manager, the world model and the Action Manager); the execution interfaces are the simulated
cell's in-process adapters instead of ROS clients.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .actions.base import ActionContext
from .actions.manager import ActionManager, load_actions
from .actions.world_file import world_state_from_dict
from .actions.world_model import WorldModel, WorldState
from .actions.world_sync import WorldSync, open_world_model
from .locations.manager import LocationsManager
from .locations.world_yaml import world_from_dict
from .model.yaml_file import read_yaml
from .planning.params import PlanningParams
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
from .skills.context import SkillContext, SkillsConfig
from .skills.manager import SkillsManager


@dataclass
class SimStack:
    """The simulated cell stepping in its own thread, and the framework over it."""

    robot: Robot
    cell: SimCell
    scene: PlanningScene
    locations: LocationsManager
    skills: SkillsManager
    world: WorldModel
    actions: ActionManager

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
    ) -> SimStack:
        """Everything from the cell's YAML files (world: locations and scene objects; mission: its
        `world:` section is the initial world model; world_model_file: where it is kept)."""
        robot = robot or load_robot(Path(cell))
        sim_doc = read_yaml(sim)
        sim_cell = SimCell(robot, SimConfig.from_dict(sim_doc["sim"], base_dir=Path(sim).parent))
        configurations = ConfigurationManager(
            parse_configurations(sim_doc["control_configurations"]), sim_cell.controllers
        )
        scene = PlanningScene.of_cell(robot, acm_samples=acm_samples)
        locations = LocationsManager(scene, robot.groups, PlanningParams.from_dict(planning or {}, "planning"))
        if world is not None:
            stored, objects = world_from_dict(read_yaml(world), Path(world).parent)
            for obj, frame in objects:
                scene.add_object(obj, frame)
            if stored:
                locations.add_locations(stored)
        skill_context = SkillContext(
            SkillsConfig.from_dict(read_yaml(skills)["skills"]),
            SimTrajectoryExecutor(sim_cell),
            SimGripperDriver(sim_cell),
            SimToolDriver(sim_cell),
            SimConfigurationSwitcher(configurations),
            SimJointStates(sim_cell),
            locations,
        )
        skills_manager = SkillsManager(skill_context)
        config, sequences, python = load_actions(read_yaml(actions).get("actions"), str(actions))
        initial = (
            world_state_from_dict(read_yaml(mission).get("world"), f"{mission}: world")
            if mission is not None
            else WorldState()
        )
        sync = WorldSync(scene, locations, config.links, world_model_file)
        world_model, _ = open_world_model(sync, initial)
        context = ActionContext(config, skills_manager, world_model, locations, scene)
        sim_cell.start()
        return cls(
            robot, sim_cell, scene, locations, skills_manager, world_model, ActionManager(context, sequences, python)
        )

    def close(self) -> None:
        """Stops the simulated cell's thread."""
        self.cell.close()
