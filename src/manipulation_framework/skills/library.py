"""The framework's skills, registered by name: move_to, move_linear, move_joints, gripper, tool,
start_configuration, wait. Parameters are dataclasses (their fields are the names a request uses)."""

from __future__ import annotations

import abc
import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..execution.interfaces import GoalState
from ..execution.monitor import execute
from ..model.codes import Code
from ..model.errors import (
    CodedError,
    GripperCommandError,
    InvalidPoseError,
    InvalidRequestError,
    UnknownConfigurationError,
    UnknownJointError,
    UnknownToolError,
)
from ..model.geometry import transform
from ..model.names import check_name, check_names, listed, number
from ..model.world_model import Phase
from ..planning.result import PlanResult, Trajectory
from .base import SKILLS, Skill, Step

#: the tool driver's codes (sim/tool.py, srv/ToolCommand.srv)
_TOOL_UNKNOWN = -1


class PlanFailure(CodedError):
    """A motion could not be planned, with its plan's code (a name of its own: a motion that waited for
    another arm tells it from the other errors of planning again)."""


#: times a motion waits for another arm's motion it crosses (then plans again) before it gives up
MAX_WAITS = 5


class MotionSkill(Skill):
    """A skill that plans a trajectory in `initialise` and executes it under monitoring in `update`."""

    def configuration(self) -> str | None:
        return self.params.configuration or self.context.config.configuration_for(self.name)

    @abc.abstractmethod
    def plan(self, start: np.ndarray) -> PlanResult:
        """The timed plan from `start`."""

    def initialise(self) -> None:
        self.running_configuration = self.configuration() or self.context.configurations.active() or ""
        self.arm_configuration = self.context.arm(self.running_configuration or None)
        self.controller = self.arm_configuration.arm_controller
        self.planning_time, self.waited = 0.0, 0.0
        self._plan_now()

    def _plan_now(self) -> None:
        """The plan from where the arm is, in the scene as it is now; PlanFailure when there is none."""
        self.context.sync_scene()
        t0 = time.monotonic()
        result = self.plan(self.context.current())
        cap = self.arm_configuration.max_velocity
        if result and cap is not None:  # timed for the speed this configuration follows
            planning = self.context.planning()
            trajectory = planning.parameterize(result.path, planning.checker(), max_velocity=cap)
            result = replace(result, trajectory=trajectory)
        self.planning_time += time.monotonic() - t0
        if not result:
            raise _plan_error(result)
        self.result = result
        self.planned_duration = result.trajectory.duration

    def _enter(self) -> Step | None:
        """Admitted among the other arms' motions under way (None), after waiting for those it crosses and
        planning again; a Step when it cannot be (canceled, or still crossing after MAX_WAITS)."""
        ctx = self.context
        for _ in range(MAX_WAITS):
            entry = ctx.traffic.enter(
                ctx.config.group, self.result.trajectory, ctx.locations.scene.snapshot().robot_state, self.cancel
            )
            if entry.admitted:
                return None
            self.waited += entry.waited
            if self.cancel.is_set():
                return Step(Code.PREEMPTED, f"{self.describe()}: canceled while waiting for {entry.crossing.groups}")
            try:
                self._plan_now()  # the arm it waited for stands elsewhere now
            except PlanFailure as exc:
                return Step(exc.code, f"{self.describe()}: after waiting {self.waited:.1f} s for another arm: {exc}")
        crossing = entry.crossing
        return Step(
            Code.PLANNING_FAILED,
            f"{self.describe()}: still crossing {crossing.groups[1]}'s motion ({', '.join(crossing.links)}) "
            f"after {MAX_WAITS} waits",
        )

    def update(self) -> Step:
        ctx = self.context
        if ctx.traffic is not None:
            refused = self._enter()
            if refused is not None:
                return refused
        try:
            report = execute(
                ctx.executor,
                ctx.joint_states,
                self.controller,
                self.result.trajectory,
                ctx.config.execution,
                self.cancel,
                self.track,
            )
        finally:
            if ctx.traffic is not None:
                ctx.traffic.leave(ctx.config.group)
        self.result_at = report.result_at
        data = {
            "controller": self.controller,
            "waited": self.waited,  # s waiting for other arms' motions to end
            "planner": self.result.planner,
            "waypoints": len(self.result.path),
            "length": self.result.length,
        }
        if report.final is not None:
            data["final"] = report.final.tolist()
        return Step(report.code, f"{self.describe()}: {report.message}", data)

    def describe(self) -> str:
        """What the motion was, for its message."""
        return self.name


def _plan_error(result) -> PlanFailure:
    return PlanFailure(result.code, f"planning failed: {result.message}")


@SKILLS.register
class MoveTo(MotionSkill):
    """Moves to the cheapest reachable of some locations' phase pose (planned by the Locations Manager)."""

    name = "move_to"

    @dataclass(frozen=True)
    class Params:
        location: str | list[str]  # one location or candidates
        phase: str = "pose"  # approach | pose | leave
        cartesian: bool = False  # a straight line instead of a planned path
        solution: int = -1  # keep only this IK solution index of each candidate
        configuration: str | None = None  # the controller configuration (default: the skill's)

    def initialise(self) -> None:
        p = self.params
        names = [p.location] if isinstance(p.location, str) else list(p.location)
        self.locations = check_names(names, "location name")
        self.phase = Phase.parse(p.phase, default=Phase.POSE)
        super().initialise()

    def plan(self, start: np.ndarray) -> PlanResult:
        p = self.params
        outcome = self.context.locations.plan_to(
            self.context.config.group,
            self.locations,
            self.phase,
            start,
            cartesian=bool(p.cartesian),
            solution=None if p.solution < 0 else int(p.solution),
        )
        self.reached = (outcome.location, outcome.solution)
        return outcome.result

    def describe(self) -> str:
        return f"to {self.reached[0]!r} ({self.phase.value}, solution {self.reached[1]})"

    def update(self) -> Step:
        step = super().update()
        return Step(step.code, step.message, {**step.data, "location": self.reached[0], "solution": self.reached[1]})


@SKILLS.register
class MoveJoints(MotionSkill):
    """Moves to a joint configuration: a list in the group's order, or a mapping joint -> value."""

    name = "move_joints"

    @dataclass(frozen=True)
    class Params:
        joints: list[float] | dict[str, float]
        configuration: str | None = None

    def plan(self, start: np.ndarray) -> PlanResult:
        names = self.context.group.joint_names
        joints = self.params.joints
        if isinstance(joints, dict):
            unknown = [j for j in joints if j not in names]
            if unknown:
                raise UnknownJointError(f"move_joints: unknown joint(s) {listed(unknown)} (group joints: {names})")
            goal = start.copy()
            for name, value in joints.items():
                goal[names.index(name)] = float(value)
        else:
            goal = np.asarray(joints, dtype=float)
            if goal.shape != (len(names),):
                raise InvalidRequestError(f"move_joints: {len(names)} values needed for {names}, got {goal.size}")
        if not np.all(np.isfinite(goal)):
            raise InvalidPoseError("move_joints: the goal has NaN or inf")
        return self.context.planning().plan_to_joints(goal[None], start)


@SKILLS.register
class FollowTrajectory(MotionSkill):
    """Runs a trajectory planned elsewhere (the motion-planning pipeline's), under the same monitoring."""

    name = "follow_trajectory"

    @dataclass(frozen=True)
    class Params:
        trajectory: Trajectory
        configuration: str | None = None

    def plan(self, start: np.ndarray) -> PlanResult:
        traj = self.params.trajectory
        if not isinstance(traj, Trajectory) or not len(traj.times):
            raise InvalidRequestError("follow_trajectory: a timed trajectory is needed (it comes from a planner)")
        names = list(self.context.group.joint_names)
        if list(traj.joint_names) != names:
            raise InvalidRequestError(f"follow_trajectory: joints {list(traj.joint_names)} are not the group's {names}")
        return PlanResult(Code.SUCCESS, "given", path=traj.positions, trajectory=traj, planner="given")


@SKILLS.register
class MoveLinear(MotionSkill):
    """A straight line of the TCP: to a location's phase pose, or by an offset (m) in the TCP's frame."""

    name = "move_linear"

    @dataclass(frozen=True)
    class Params:
        location: str | None = None
        phase: str = "pose"
        offset: list[float] | None = None  # [dx, dy, dz] in the TCP frame (instead of a location)
        configuration: str | None = None

    def plan(self, start: np.ndarray) -> PlanResult:
        p = self.params
        if (p.location is None) == (p.offset is None):
            raise InvalidRequestError("move_linear: give a location or an offset, not both")
        context = self.context.planning()
        group = self.context.group
        if p.location is not None:
            outcome = self.context.locations.plan_to(
                self.context.config.group,
                [check_name(p.location, "location name")],
                Phase.parse(p.phase, default=Phase.POSE),
                start,
                cartesian=True,
            )
            return outcome.result
        offset = np.asarray(p.offset, dtype=float)
        if offset.shape != (3,) or not np.all(np.isfinite(offset)):
            raise InvalidPoseError(f"move_linear: offset must be 3 finite numbers, got {p.offset}")
        target = group.fk(start) @ transform(None, offset)
        checker = context.checker()
        line = context.cartesian_path(target, start, checker=checker)
        if line.fraction < 1.0:
            return PlanResult(Code.PLANNING_FAILED, f"the straight line stops: {line.message}")
        trajectory = context.parameterize(line.path, checker)
        return PlanResult(Code.SUCCESS, line.message, path=line.path, trajectory=trajectory, planner="straight line")


@SKILLS.register
class Gripper(Skill):
    """Opens or closes the gripper: to `width` (m, default fully open / closed) with `effort` (N).
    Closing succeeds either way: stalled on an object (the data says its width) or at the width."""

    name = "gripper"

    @dataclass(frozen=True)
    class Params:
        action: str  # open | close
        width: float | None = None
        effort: float | None = None
        timeout: float = 5.0  # s

    def initialise(self) -> None:
        p, g = self.params, self.context.config.gripper
        if p.action not in ("open", "close"):
            raise InvalidRequestError(f"gripper: unknown action {p.action!r} (valid: open, close)")
        width = (g.max_opening if p.action == "open" else g.min_opening) if p.width is None else float(p.width)
        if not (math.isfinite(width) and g.min_opening - 1e-9 <= width <= g.max_opening + 1e-9):
            raise GripperCommandError(
                f"gripper: width {number(width)} m is outside [{number(g.min_opening)}, {number(g.max_opening)}]"
            )
        effort = g.default_effort if p.effort is None else float(p.effort)
        if not (math.isfinite(effort) and 0 < effort <= g.max_effort):
            raise GripperCommandError(f"gripper: effort {number(effort)} N is outside (0, {number(g.max_effort)}]")
        self.width, self.effort = width, effort

    def update(self) -> Step:
        g = self.context.config.gripper
        handle = self.track(self.context.gripper.command(g.controller, self.width, self.effort))
        deadline = time.monotonic() + self.params.timeout
        while not handle.wait(0.005):
            if self.cancel.is_set():
                return Step(Code.PREEMPTED, "gripper: canceled")
            if time.monotonic() > deadline:
                return Step(Code.TIMED_OUT, f"gripper: {g.controller} did not finish within {self.params.timeout:g} s")
        self.result_at = handle.done_at or time.monotonic()
        result = handle.result()
        if result.state is not GoalState.SUCCEEDED:
            return Step(Code.GRIPPER_FAILED, f"gripper: {g.controller} {result.state.value}: {result.message}")
        v = result.values
        data = {k: v.get(k) for k in ("position", "effort", "stalled", "reached_goal")}
        if v.get("stalled"):
            return Step(Code.SUCCESS, f"gripper stalled at {v['position'] * 1000:.1f} mm (holding something)", data)
        return Step(Code.SUCCESS, f"gripper at {v.get('position', self.width) * 1000:.1f} mm (nothing held)", data)


@SKILLS.register
class Tool(Skill):
    """Commands a tool: start (a named property, or torque and rpm), stop, or set."""

    name = "tool"

    @dataclass(frozen=True)
    class Params:
        tool_id: str
        action: str  # start | stop | set
        property_id: str = ""
        torque: float = math.nan  # N m
        rpm: float = math.nan

    def update(self) -> Step:
        p = self.params
        check_name(p.tool_id, "tool id")
        t0 = time.monotonic()
        self.first_command_at = t0
        reply = self.context.tools.command(p.tool_id, p.action, p.property_id, float(p.torque), float(p.rpm))
        self.result_at = time.monotonic()
        if reply.code == _TOOL_UNKNOWN:
            raise UnknownToolError(reply.message)
        if reply.code != 0:
            return Step(Code.TOOL_FAILED, f"tool: {reply.message} (tool code {reply.code})")
        return Step(Code.SUCCESS, reply.message, {"running": reply.running})


@SKILLS.register
class StartConfiguration(Skill):
    """Starts a controller configuration (strictness 0 force restart, 1 best effort, 2 strict)."""

    name = "start_configuration"

    @dataclass(frozen=True)
    class Params:
        name: str
        strictness: int = 1

    def update(self) -> Step:
        ok, message = start_configuration(self.context, self.params.name, int(self.params.strictness))
        self.running_configuration = self.params.name if ok else ""
        return Step(Code.SUCCESS if ok else Code.CONTROL_FAILED, message)


@SKILLS.register
class Wait(Skill):
    """Waits `duration` seconds (a cancel ends it early)."""

    name = "wait"

    @dataclass(frozen=True)
    class Params:
        duration: float

    def update(self) -> Step:
        duration = float(self.params.duration)
        if not (math.isfinite(duration) and 0 <= duration <= 3600):
            raise InvalidRequestError(f"wait: duration must be in [0, 3600] s, got {number(duration)}")
        self.planned_duration = duration
        if self.cancel.wait(duration):
            return Step(Code.PREEMPTED, "wait: canceled")
        return Step(Code.SUCCESS, f"waited {duration:g} s")


def start_configuration(context: Any, name: str, strictness: int = 1) -> tuple[bool, str]:
    """Starts a configuration through the switcher; UnknownConfigurationError when it does not know it."""
    known = context.configurations.configurations()
    if name not in known:
        raise UnknownConfigurationError(f"unknown configuration {name!r} (known: {listed(sorted(known))})")
    return context.configurations.start(name, strictness)
