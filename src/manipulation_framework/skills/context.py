"""What skills run with: the robot's execution interfaces, the Locations Manager that plans their
motions, and the skills configuration (which controller configuration each skill needs)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..execution.interfaces import (
    ConfigurationSwitcher,
    GripperDriver,
    JointStates,
    RobotInterfaces,
    ToolDriver,
    TrajectoryExecutor,
)
from ..execution.monitor import ExecutionParams
from ..execution.traffic import Traffic
from ..locations.manager import LocationsManager
from ..model.errors import (
    ConfigError,
    ControlError,
    InvalidJointStateError,
    ManipulationError,
    UnknownConfigurationError,
    UnknownControllerError,
)
from ..model.geometry import unit_vector
from ..model.names import listed
from ..planning.context import PlanningContext

_KEYS = {"group", "default_configuration", "configurations", "skill_configurations", "gripper", "execution"}
#: skills that move the arm: they run under the default configuration unless told otherwise
MOTION_SKILLS = ("move_to", "move_linear", "move_joints")


@dataclass(frozen=True)
class GripperConfig:
    """The gripper skills command: its controller, opening range (m) and default effort (N), and how its
    opening is read from the joint states: `opening_offset` + `joint` (None: the controller's first joint)
    times `joint_to_opening` (2: each finger moves by the joint's value); its fingers close along
    `closing_axis` of the tool frame (an object's width between them is measured along it); it holds an
    object while its opening is within `holding_tolerance` (m) of the opening it closed on it at."""

    controller: str = "gripper_controller"
    min_opening: float = 0.0
    max_opening: float = 0.14
    default_effort: float = 50.0
    max_effort: float = 140.0
    joint: str | None = None
    joint_to_opening: float = 2.0
    opening_offset: float = 0.0
    closing_axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    holding_tolerance: float = 0.003


@dataclass(frozen=True)
class ArmConfiguration:
    """What the arm is under a controller configuration: the trajectory controller that moves it,
    and the joint speed it follows (rad/s; trajectories are timed for it, None: the joint limits)."""

    arm_controller: str
    max_velocity: float | None = None


@dataclass(frozen=True)
class SkillsConfig:
    """The `skills:` section of a cell's YAML (see config/cells/ur10/skills.yaml)."""

    group: str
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
        if not isinstance(data.get("group"), str) or not data["group"]:
            raise ConfigError(f"{where}.group: required (the move group the skills move)")
        gripper = dict(data.get("gripper") or {})
        try:
            if "closing_axis" in gripper:
                gripper["closing_axis"] = unit_vector(gripper["closing_axis"], "closing_axis")
            gripper_config = GripperConfig(**gripper)
        except (TypeError, ManipulationError) as exc:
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
            data["group"],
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
    traffic: Traffic | None = None  # the other arms' motions under way (a cell of several arms)
    _gripper_joint: str | None = field(default=None, init=False, repr=False)

    @classmethod
    def over(
        cls,
        config: SkillsConfig,
        robot: RobotInterfaces,
        locations: LocationsManager,
        traffic: Traffic | None = None,
    ) -> SkillContext:
        """The context of skills configured by `config` on `robot`, planning with `locations`."""
        return cls(
            config,
            robot.executor,
            robot.gripper,
            robot.tools,
            robot.configurations,
            robot.joint_states,
            locations,
            traffic,
        )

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

    def gripper_joint(self) -> str:
        """The joint whose position gives the gripper's opening (asked of the controller manager once);
        ControlError when it cannot be known."""
        g = self.config.gripper
        if g.joint:
            return g.joint
        if self._gripper_joint is None:
            joints = self.gripper.joints(g.controller)
            if not joints:
                raise ControlError(
                    f"the joint of gripper controller {g.controller!r} is not known (set skills.gripper.joint)"
                )
            self._gripper_joint = joints[0]
        return self._gripper_joint

    def gripper_opening(self) -> float | None:
        """The gripper's opening now (m), from the joint states (None: not received yet)."""
        q = self.joint_states.positions([self.gripper_joint()])
        g = self.config.gripper
        return None if q is None or not np.isfinite(q[0]) else g.opening_offset + float(q[0]) * g.joint_to_opening

    def waiting_for(self) -> list[str]:
        """What of the robot does not answer yet, in words ([]: everything the skills need answers):
        the configuration manager, the controller manager, the gripper's and the arm's controllers and
        their action servers, the tool, the joint states. A configuration or controller the skills name
        that the robot does not have is a ConfigError (waiting would not bring it)."""
        waiting: list[str] = []
        try:
            known = set(self.configurations.configurations())
        except ControlError as exc:
            waiting.append(str(exc))
            known = None
        if known is not None:
            missing = sorted(set(self.config.configurations) - known)
            if missing:
                raise ConfigError(
                    f"skills.configurations: {listed(missing)} not among the configuration manager's "
                    f"configurations ({listed(sorted(known))})"
                )
        try:
            trajectory = self.executor.controllers()
            grippers = self.gripper.grippers()
        except ControlError as exc:
            return [*waiting, str(exc)]
        g = self.config.gripper.controller
        if g not in grippers:
            waiting.append(f"gripper controller {g!r} to be loaded (gripper controllers: {listed(grippers)})")
        elif not self.gripper.reachable(g):
            waiting.append(f"the action server of gripper controller {g!r}")
        if known is not None:
            active = self.configurations.active() or self.config.default_configuration
            arm = self.config.configurations.get(active) if active else None
            if arm is not None and arm.arm_controller not in trajectory:
                waiting.append(f"trajectory controller {arm.arm_controller!r} of configuration {active!r} to be loaded")
            elif arm is not None and not self.executor.reachable(arm.arm_controller):
                waiting.append(f"the action server of trajectory controller {arm.arm_controller!r}")
        if not self.tools.reachable():
            waiting.append("the tool service")
        if not waiting:
            names = [*self.group.joint_names, self.gripper_joint()]
            if self.joint_states.positions(names) is None:
                waiting.append(f"joint states of {listed(names)}")
        return waiting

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
