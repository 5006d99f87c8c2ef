"""The composition root: the framework's stack (one planning scene, the Locations Manager and the world
model shared by every arm; per arm, its Skills Manager and its Action Manager) built one way, for the
planning node (over ROS clients of the robot) and for `testing.SimStack` (over the simulated cell in
process).

Every configuration section is parsed here, whole, before anything serves: an error names the file,
the line and column, the key path and the reason (`Section`), and nothing is half built.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from .actions.base import ActionContext
from .actions.manager import ActionManager, load_actions
from .actions.mission import MissionStep, parse_mission
from .actions.world_file import fingerprint, world_state_from_dict
from .actions.world_model import WorldModel
from .actions.world_state import WorldState
from .actions.world_sync import WorldSync, open_world_model
from .collision.crossing import CrossingCheck
from .execution.interfaces import RobotInterfaces
from .execution.traffic import Traffic
from .locations.declarations import declarations_from_dict
from .locations.manager import LocationsManager
from .model.errors import ConfigError
from .model.yaml_file import Document, load_yaml
from .planning.params import PlanningParams
from .robot.config import Robot
from .scene.planning_scene import PlanningScene
from .skills.context import SkillContext, SkillsConfig
from .skills.manager import SkillsManager

log = logging.getLogger(__name__)
T = TypeVar("T")


@dataclass(frozen=True)
class Section:
    """One configuration section: its data, its key path in the file it came from and that file's
    Document (so that errors name the line and column), or the name messages give it otherwise (a
    rosparam name)."""

    data: Any
    key: str = ""
    document: Document | None = None
    name: str = ""

    @classmethod
    def of_file(cls, path: str | Path, key: str = "", what: str = "file") -> Section:
        """The section `key` ('' : the whole file) of a YAML file, read strictly."""
        document = load_yaml(path, what)
        data = document.data
        if key:
            if data is not None and not isinstance(data, Mapping):
                raise ConfigError(f"{path}: a mapping with {key!r} is expected at the top level")
            data = (data or {}).get(key)
        return cls(data, key, document)

    @property
    def base_dir(self) -> Path | None:
        """The folder of its file (relative paths in it are resolved from there)."""
        return self.document.path.parent if self.document is not None else None

    def parse(self, parse: Callable[[Any, str], T]) -> T:
        """`parse(data, where)`, its ConfigErrors naming the file, line and column when there is a file."""
        if self.document is None:
            return parse(self.data, self.name or self.key)
        return self.document.parse(lambda: parse(self.data, self.key))


@dataclass(frozen=True)
class ArmSections:
    """One arm's sections: its skills (skills/context.py) and its actions (actions/base.py, needing skills)."""

    skills: Section
    actions: Section | None = None


def arm_sections(skills: Section | None, actions: Section | None) -> tuple[ArmSections, ...]:
    """The arms of a skills and an actions section: one arm each, or a list of arms each (matched by their
    `group`); ConfigError for actions without skills or an arm named twice."""
    if skills is None:
        if actions is not None:
            raise ConfigError(f"{_where(actions)}: actions need the skills (give a skills section)")
        return ()
    skill_list, action_list = _entries(skills), _entries(actions) if actions is not None else []
    groups = [e.data.get("group") if isinstance(e.data, Mapping) else None for e in skill_list]
    out = []
    for entry, group in zip(skill_list, groups):
        if group is not None and groups.count(group) > 1:
            raise ConfigError(f"{_where(entry)}.group: {group!r} is given skills twice (one entry per arm)")
        mine = [a for a in action_list if isinstance(a.data, Mapping) and a.data.get("group") == group]
        out.append(ArmSections(entry, mine[0] if mine else None))
        if len(mine) > 1:
            raise ConfigError(f"{_where(mine[1])}.group: {group!r} is given actions twice (one entry per arm)")
    if len(skill_list) == 1 and len(action_list) == 1:  # one arm: its actions, whatever group they name
        return (ArmSections(skill_list[0], action_list[0]),)
    for entry in action_list:
        group = entry.data.get("group") if isinstance(entry.data, Mapping) else None
        if group not in groups:
            raise ConfigError(f"{_where(entry)}.group: {group!r} has no skills (arms with skills: {groups})")
    return tuple(out)


def _entries(section: Section) -> list[Section]:
    """A section, or each entry of a section that is a list (one per arm)."""
    if not isinstance(section.data, list):
        return [section]
    name = section.name or section.key
    return [
        Section(entry, f"{section.key}[{i}]", section.document, f"{name}[{i}]" if section.name else "")
        for i, entry in enumerate(section.data)
    ]


@dataclass(frozen=True)
class StackConfig:
    """What a stack is made of: the cell and its configuration sections."""

    robot: Robot
    planning: Mapping[str, Any] = field(default_factory=dict)
    acm_samples: int = 2000
    padding: float = 0.0
    world: Section | None = None  # locations and scene objects loaded at start (locations/declarations.py)
    arms: tuple[ArmSections, ...] = ()  # the arms the robot's interfaces move (none: plan only)
    world_model: Section | None = None  # the initial world model (actions/world_file.py)
    mission: Section | None = None  # the mission's steps: checked against the actions at load
    world_model_file: Path | None = None  # where the world model is kept across restarts
    discard_damaged_world_model: bool = False  # a damaged file is set aside (else the stack is refused)


@dataclass
class Arm:
    """One arm of a stack: its move group, Skills Manager and Action Manager (None: skills only)."""

    group: str
    skills: SkillsManager
    actions: ActionManager | None = None


@dataclass
class Stack:
    """The framework over one cell: what the planning node serves and SimStack runs in process."""

    robot: Robot
    scene: PlanningScene
    locations: LocationsManager
    arms: dict[str, Arm] = field(default_factory=dict)  # by move group, in the configuration's order
    world: WorldModel | None = None
    sync: WorldSync | None = None
    initial: WorldState = field(default_factory=WorldState)
    types: Mapping[str, Any] = field(default_factory=dict)  # the initial world's object types
    world_source: str = ""  # where the world model came from (resumed from its file, or initial)
    mission: list[MissionStep] = field(default_factory=list)

    @property
    def skills(self) -> SkillsManager | None:
        """The first arm's Skills Manager (a one-arm cell's), if any."""
        return next(iter(self.arms.values())).skills if self.arms else None

    @property
    def actions(self) -> ActionManager | None:
        """The first arm's Action Manager (a one-arm cell's), if any."""
        return next(iter(self.arms.values())).actions if self.arms else None

    def check_mission(self, steps: list[MissionStep], where: str = "mission") -> None:
        """Every step names an arm with actions ('' : the first) and an action it runs with parameters it has."""
        for i, step in enumerate(steps):
            if step.together:
                self.check_mission(list(step.together), f"{where}[{i}].together")
                continue
            arm = self.arms.get(step.arm) if step.arm else next(iter(self.arms.values()), None)
            if arm is None or arm.actions is None:
                served = [g for g, a in self.arms.items() if a.actions is not None]
                raise ConfigError(f"{where}[{i}].arm: {step.arm!r} is not an arm with actions (arms: {served})")
            arm.actions.check_step(step, f"{where}[{i}]")


def build_stack(
    config: StackConfig, robot_interfaces: Callable[[PlanningScene, str], RobotInterfaces] | None = None
) -> Stack:
    """The stack of `config`, each arm's skills over `robot_interfaces(scene, group)` (the robot's interfaces
    for that arm, given the scene their joint states go into); ConfigError when any section is invalid."""
    robot = config.robot
    params = PlanningParams.from_dict(dict(config.planning), "planning")
    scene = PlanningScene.of_cell(robot, config.padding, config.acm_samples)
    locations = LocationsManager(scene, robot.groups, params)
    if config.world is not None:
        world = config.world
        stored, objects = world.parse(lambda data, _: declarations_from_dict(data, world.base_dir))
        for obj, frame in objects:
            scene.add_object(obj, frame)
        if stored:
            locations.add_locations(stored)
    stack = Stack(robot, scene, locations)
    parsed = [sections.skills.parse(SkillsConfig.from_dict) for sections in config.arms]
    traffic = None
    if len(parsed) > 1:  # arms that move at once: each motion admitted among the others' under way
        traffic = Traffic(CrossingCheck(scene.body, {s.group: robot.group(s.group).joint_names for s in parsed}))
    if config.arms and robot_interfaces is None:
        raise ConfigError(f"{_where(config.arms[0].skills)}: skills need the robot's interfaces")
    for sections, skills in zip(config.arms, parsed):
        robot.group(skills.group)
        if skills.group in stack.arms:
            raise ConfigError(f"{_where(sections.skills)}.group: {skills.group!r} has skills already (one per arm)")
        context = SkillContext.over(skills, robot_interfaces(scene, skills.group), locations, traffic)
        stack.arms[skills.group] = Arm(skills.group, SkillsManager(context))
    if any(sections.actions is not None for sections in config.arms):
        _actions(stack, config)
    return stack


def _where(section: Section) -> str:
    return section.key or section.name


def _actions(stack: Stack, config: StackConfig) -> None:
    """The world model (resumed from its file when it is of this configuration), shared by every arm, and
    each arm's Action Manager."""
    parsed = []
    for sections, arm in zip(config.arms, stack.arms.values()):  # in order: an arm's sections and its skills
        if sections.actions is None:
            continue
        actions, sequences, python = sections.actions.parse(load_actions)
        stack.robot.group(actions.group)
        if actions.group != arm.group:
            raise ConfigError(
                f"{_where(sections.actions)}.group: {actions.group!r} has no skills (its arm's skills group is "
                f"{arm.group!r})"
            )
        parsed.append((arm, actions, sequences, python))
    several = len(parsed) > 1
    links = {a.links.link: a.links for _, a, _, _ in parsed} if several else parsed[0][1].links
    initial_doc = config.world_model.data if config.world_model is not None else None
    stack.initial = config.world_model.parse(world_state_from_dict) if config.world_model is not None else WorldState()
    stack.types = dict((initial_doc or {}).get("types") or {})
    sync = WorldSync(stack.scene, stack.locations, links, config.world_model_file)
    world_doc = config.world.data if config.world is not None else None
    stack.world, stack.world_source = open_world_model(
        sync,
        stack.initial,
        fingerprint=fingerprint({"world_model": initial_doc, "world": world_doc}),
        discard_damaged=config.discard_damaged_world_model,
    )
    stack.sync = sync
    for arm, actions, sequences, python in parsed:
        gripper = actions.links.link if several else ""
        context = ActionContext(actions, arm.skills, stack.world, stack.locations, stack.scene, gripper)
        arm.actions = ActionManager(context, sequences, python)
    if config.mission is not None:
        stack.mission = config.mission.parse(parse_mission)
        config.mission.parse(lambda _, where: stack.check_mission(stack.mission, where))
