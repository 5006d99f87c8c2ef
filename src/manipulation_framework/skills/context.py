"""What skills run with: the robot's execution interfaces, the Locations Manager that plans their
motions, and the skills configuration (which controller configuration each skill needs)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..execution.interfaces import ConfigurationSwitcher, GripperDriver, JointStates, ToolDriver, TrajectoryExecutor
from ..execution.monitor import ExecutionParams
from ..locations.manager import LocationsManager
from ..model.errors import ConfigError, InvalidJointStateError, UnknownConfigurationError, UnknownControllerError
from ..model.names import listed
from ..planning.context import PlanningContext

_KEYS = {"group", "default_configuration", "configurations", "skill_configurations", "gripper", "execution"}
#: skills that move the arm: they run under the default configuration unless told otherwise
MOTION_SKILLS = ("move_to", "move_linear", "move_joints")


@dataclass(frozen=True)
class GripperConfig:
    """The gripper skills command: its controller, opening range (m) and default effort (N)."""

    controller: str = "gripper_controller"
    min_opening: float = 0.0
    max_opening: float = 0.14
    default_effort: float = 50.0
    max_effort: float = 140.0


@dataclass(frozen=True)
class ArmConfiguration:
    """What the arm is under a controller configuration: the trajectory controller that moves it,
    and the joint speed it follows (rad/s; trajectories are timed for it, None: the joint limits)."""

    arm_controller: str
    max_velocity: float | None = None


@dataclass(frozen=True)
class SkillsConfig:
    """The `skills:` section of a cell's YAML (see config/skills/ur10_skills.yaml)."""

    group: str = "manipulator"
    default_configuration: str | None = None
    configurations: Mapping[str, ArmConfiguration] = field(default_factory=dict)  # by configuration name
    skill_configurations: Mapping[str, str] = field(default_factory=dict)  # skill -> configuration it needs
    gripper: GripperConfig = field(default_factory=GripperConfig)
    execution: ExecutionParams = field(default_factory=ExecutionParams)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None, where: str = "skills") -> SkillsConfig:
        """The configuration of a mapping; ConfigError names unknown keys and inconsistent values."""
        data = dict(data or {})
        unknown = set(data) - _KEYS
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)} (known: {sorted(_KEYS)})")
        gripper = dict(data.get("gripper") or {})
        try:
            gripper_config = GripperConfig(**gripper)
        except TypeError as exc:
            raise ConfigError(f"{where}.gripper: {exc}") from None
        arm = {}
        for name, entry in (data.get("configurations") or {}).items():
            try:
                arm[str(name)] = ArmConfiguration(**dict(entry or {}))
            except TypeError as exc:
                raise ConfigError(f"{where}.configurations.{name}: {exc}") from None
            cap = arm[str(name)].max_velocity
            if cap is not None and not (isinstance(cap, int | float) and cap > 0):
                raise ConfigError(f"{where}.configurations.{name}.max_velocity must be > 0, got {cap!r}")
        default = data.get("default_configuration")
        if default is not None and default not in arm:
            raise ConfigError(f"{where}.default_configuration {default!r} is not in configurations")
        per_skill = {str(k): str(v) for k, v in (data.get("skill_configurations") or {}).items()}
        for skill, configuration in per_skill.items():
            if configuration not in arm:
                raise ConfigError(f"{where}.skill_configurations.{skill}: {configuration!r} is not in configurations")
        return cls(
            str(data.get("group", "manipulator")),
            default,
            arm,
            per_skill,
            gripper_config,
            ExecutionParams.from_dict(data.get("execution"), f"{where}.execution"),
        )

    def configuration_for(self, skill: str) -> str | None:
        """The configuration a skill needs: its own entry, else the default for motion skills."""
        if skill in self.skill_configurations:
            return self.skill_configurations[skill]
        return self.default_configuration if skill in MOTION_SKILLS else None


@dataclass
class SkillContext:
    """Everything a skill reaches: interfaces toward the robot, the Locations Manager, the configuration."""

    config: SkillsConfig
    executor: TrajectoryExecutor
    gripper: GripperDriver
    tools: ToolDriver
    configurations: ConfigurationSwitcher
    joint_states: JointStates
    locations: LocationsManager

    @property
    def group(self):
        """The move group the skills move."""
        return self.locations.group(self.config.group)

    def planning(self) -> PlanningContext:
        """The planning context of the group (on the shared scene)."""
        return self.locations.context(self.config.group)

    def current(self) -> np.ndarray:
        """The group's joints now, from the robot; InvalidJointStateError when unknown."""
        names = self.group.joint_names
        q = self.joint_states.positions(names)
        if q is None:
            raise InvalidJointStateError(f"no joint state from the robot for {names}")
        return q

    def sync_scene(self) -> None:
        """Puts the robot's current joints (the group's and the others', e.g. fingers) into the scene."""
        scene = self.locations.scene
        names = [n for n in scene.body.tree.defaults]
        values = {}
        for name in names:
            q = self.joint_states.positions([name])
            if q is not None and np.isfinite(q[0]):
                values[name] = float(q[0])
        if values:
            scene.set_robot_state(values)

    def arm(self, configuration: str | None) -> ArmConfiguration:
        """The arm under `configuration` (the active one when None): its reachable trajectory
        controller and speed limit; UnknownConfigurationError / UnknownControllerError otherwise."""
        name = configuration or self.configurations.active() or self.config.default_configuration
        if name is None:
            raise UnknownConfigurationError("no controller configuration is active and none is configured")
        if name not in self.config.configurations:
            raise UnknownConfigurationError(
                f"configuration {name!r} has no arm controller (skills.configurations: "
                f"{listed(sorted(self.config.configurations))})"
            )
        arm = self.config.configurations[name]
        controller = arm.arm_controller
        if controller not in self.executor.controllers():
            raise UnknownControllerError(
                f"trajectory controller {controller!r} of configuration {name!r} cannot be reached "
                f"(reachable: {listed(self.executor.controllers())})"
            )
        return arm
