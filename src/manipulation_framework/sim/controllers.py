"""Simulated ros_control controllers: trajectory controllers, a gripper controller and a joint state
controller, registered by type name as a controller manager loads them.

A controller is stopped or running; only a running one accepts goals. Trajectory controllers
behave as ros_control's joint_trajectory_controller: a new goal preempts the current one, a
cancel stops the arm (a short stop ramp), path tolerances are checked during the motion and goal
tolerances within the goal time tolerance after it, with control_msgs' error codes. The
compliant controller follows the same goals more slowly (a velocity cap) and stops, reporting,
when the robot touches something in the simulated world.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Any, ClassVar

import numpy as np

from ..model.errors import ConfigError
from ..model.registry import Registry
from .faults import Faults
from .hardware import SimHardware
from .trajectory import Spline, TrajectoryGoal, TrajectoryPoint, validation_error

log = logging.getLogger(__name__)

# control_msgs/FollowJointTrajectoryResult error codes
SUCCESSFUL, INVALID_GOAL, INVALID_JOINTS, OLD_HEADER_TIMESTAMP = 0, -1, -2, -3
PATH_TOLERANCE_VIOLATED, GOAL_TOLERANCE_VIOLATED = -4, -5


class GoalStatus(Enum):
    """Where a goal is (actionlib's terminal states)."""

    ACTIVE = "active"
    SUCCEEDED = "succeeded"
    ABORTED = "aborted"
    PREEMPTED = "preempted"
    REJECTED = "rejected"


class Execution:
    """One goal's run in a controller: its status, result and feedback; thread-safe."""

    def __init__(self) -> None:
        self.status = GoalStatus.ACTIVE
        self.error_code = SUCCESSFUL
        self.message = ""
        self.result: dict[str, Any] = {}
        self.feedback: dict[str, Any] = {}
        self.done = threading.Event()
        self.finished_at: float | None = None  # monotonic time it ended
        self.cancel_requested = threading.Event()
        self.accepted_at: float | None = None  # controller clock when it began

    def finish(self, status: GoalStatus, error_code: int = SUCCESSFUL, message: str = "", **result: Any) -> None:
        """Ends the goal once (later calls are ignored)."""
        if self.done.is_set():
            return
        self.status, self.error_code, self.message = status, error_code, message
        self.result.update(result)
        self.finished_at = time.monotonic()
        self.done.set()

    def cancel(self) -> None:
        """Asks the controller to stop this goal (it ends PREEMPTED after the stop)."""
        self.cancel_requested.set()


@dataclass
class SimContext:
    """What controllers see of the cell: the hardware, the faults, and probes into the world."""

    hardware: SimHardware
    clock: Callable[[], float]  # the controllers' time (s)
    faults: Faults = field(default_factory=Faults)
    touching: Callable[[np.ndarray], str | None] = lambda q: None  # object the robot touches at q
    # the gripper controller named first: what lies between its fingers at q and an opening (name, width)
    between_fingers: Callable[[str, np.ndarray, float], tuple[str, float] | None] = lambda g, q, opening: None
    grasped: Callable[[str, str | None], None] = lambda g, name: None  # gripper g holds `name` (None: released)
    holding: Callable[[str], bool] = lambda g: False  # does gripper g hold an object now?


class Controller:
    """A controller of some joints of the simulated hardware."""

    type_name: ClassVar[str] = ""
    hardware_interface: ClassVar[str] = ""

    def __init__(self, name: str, params: Mapping[str, Any], context: SimContext) -> None:
        self.name = name
        self.context = context
        self.params = dict(params)
        joints = self.params.get("joints", [self.params["joint"]] if "joint" in self.params else [])
        self.joints: tuple[str, ...] = tuple(joints)
        self.indices = context.hardware.indices(self.joints)
        self.running = False
        self._lock = threading.RLock()

    def start(self, now: float) -> None:
        """Starts the controller (it holds its joints where they are)."""
        with self._lock:
            self.running = True
            self.context.hardware.hold(self.indices)

    def stop(self, now: float) -> None:
        """Stops the controller; its active goal is aborted and its joints held."""
        with self._lock:
            self.running = False
            self.context.hardware.hold(self.indices)

    def update(self, now: float, dt: float) -> None:
        """One control cycle (only while running)."""


CONTROLLER_TYPES: Registry[type[Controller]] = Registry("controller type", key="type_name")


@CONTROLLER_TYPES.register
class JointStateController(Controller):
    """Claims nothing; while it runs the node publishes /joint_states at `publish_rate`."""

    type_name = "joint_state_controller/JointStateController"

    def __init__(self, name: str, params: Mapping[str, Any], context: SimContext) -> None:
        super().__init__(name, {k: v for k, v in params.items() if k not in ("joints", "joint")}, context)
        self.publish_rate = float(params.get("publish_rate", 125.0))
        if not self.publish_rate >= 100.0:
            raise ConfigError(f"controller {name!r}: publish_rate must be >= 100 Hz, got {self.publish_rate}")


@CONTROLLER_TYPES.register
class JointTrajectoryController(Controller):
    """ros_control's joint_trajectory_controller on a position interface (FollowJointTrajectory goals).

    Parameters: `joints`, `constraints: {goal_time, stopped_velocity_tolerance, <joint>: {trajectory,
    goal}}` (as ros_control), `stop_trajectory_duration` (s, 0.05).
    """

    type_name = "position_controllers/JointTrajectoryController"
    hardware_interface = "hardware_interface::PositionJointInterface"

    def __init__(self, name: str, params: Mapping[str, Any], context: SimContext) -> None:
        super().__init__(name, params, context)
        if not self.joints:
            raise ConfigError(f"controller {name!r}: joints is required")
        constraints = dict(self.params.get("constraints") or {})
        self.goal_time = float(constraints.get("goal_time", 0.5))
        self.stopped_velocity_tolerance = float(constraints.get("stopped_velocity_tolerance", 0.01))
        self.path_tolerance = {j: float((constraints.get(j) or {}).get("trajectory", 0.0)) for j in self.joints}
        self.goal_tolerance = {j: float((constraints.get(j) or {}).get("goal", 0.0)) for j in self.joints}
        self.stop_duration = float(self.params.get("stop_trajectory_duration", 0.05))
        self._spline: Spline | None = None
        self._goal: TrajectoryGoal | None = None
        self._execution: Execution | None = None
        self._stopping = False  # a stop ramp is running (after a cancel, an abort or a fault)

    # ---- goals ----------------------------------------------------------------------------
    def submit(self, goal: TrajectoryGoal, now: float) -> Execution:
        """Accepts `goal` (preempting the current one) or rejects it with its reason."""
        execution = Execution()
        with self._lock:
            if not self.running:
                execution.finish(
                    GoalStatus.REJECTED,
                    INVALID_GOAL,
                    f"controller {self.name!r} is not running: it cannot accept goals",
                )
                return execution
            problem = validation_error(goal, self.joints)
            if problem is not None:
                code = INVALID_JOINTS if "joints" in problem and "tolerance" not in problem else INVALID_GOAL
                execution.finish(GoalStatus.REJECTED, code, f"controller {self.name!r}: {problem}")
                return execution
            if goal.start_time is not None and goal.start_time + goal.duration < now:
                execution.finish(
                    GoalStatus.REJECTED,
                    OLD_HEADER_TIMESTAMP,
                    f"controller {self.name!r}: the trajectory ended before now",
                )
                return execution
            if self._execution is not None:
                self._execution.finish(GoalStatus.PREEMPTED, SUCCESSFUL, "preempted by a new goal")
            goal = self.shaped(goal)
            q, v = self.context.hardware.state()
            start = now if goal.start_time is None else max(goal.start_time, now)
            self._spline = Spline(goal, self.joints, start, q[self.indices], v[self.indices])
            self._goal, self._execution, self._stopping = goal, execution, False
            execution.accepted_at = now
        return execution

    def shaped(self, goal: TrajectoryGoal) -> TrajectoryGoal:
        """The goal as this controller follows it (the plain controller: as given)."""
        return goal

    def stop(self, now: float) -> None:
        with self._lock:
            if self._execution is not None:
                self._execution.finish(GoalStatus.ABORTED, PATH_TOLERANCE_VIOLATED, f"controller {self.name!r} stopped")
                self._execution = None
            self._spline = None
            super().stop(now)

    # ---- the control cycle ------------------------------------------------------------------
    def update(self, now: float, dt: float) -> None:
        with self._lock:
            if self._spline is None:
                return
            execution = self._execution
            if execution is not None and execution.cancel_requested.is_set() and not self._stopping:
                self._begin_stop(now)
                execution.finish(GoalStatus.PREEMPTED, SUCCESSFUL, "canceled: the arm was stopped")
                self._execution = execution = None
            q_des, v_des, a_des = self._spline.sample(now)
            hardware = self.context.hardware
            q, v = hardware.state()
            actual, velocity = q[self.indices], v[self.indices]
            if execution is not None:
                fault = self.context.faults.get(self.name)
                if fault is not None and fault.kind == "no_answer":
                    hardware.hold(self.indices)  # accepted, never moves, never answers
                    return
                progress = (now - self._spline.start) / max(self._spline.end - self._spline.start, 1e-9)
                if fault is not None and fault.kind == "abort_at" and progress >= fault.value:
                    self._abort(now, PATH_TOLERANCE_VIOLATED, f"injected fault: aborted at {100 * fault.value:.0f} %")
                    return
                if self._check_motion(now, actual, velocity):
                    return
                execution.feedback = {"desired": q_des, "actual": actual, "error": q_des - actual, "time": now}
            hardware.command(self.indices, q_des, v_des)
            if execution is not None and now >= self._spline.end:
                self._check_goal(now, actual, velocity)

    def _check_motion(self, now: float, actual: np.ndarray, velocity: np.ndarray) -> bool:
        """Path tolerances during the motion (and the compliant controller's contact); True when aborted."""
        if now >= self._spline.end:
            return False
        q_des = self._spline.sample(now)[0]
        tolerance = {**self.path_tolerance, **{k: v for k, v in self._goal.path_tolerance.items() if v != 0}}
        for i, joint in enumerate(self.joints):
            limit = tolerance.get(joint, 0.0)
            if limit > 0 and abs(actual[i] - q_des[i]) > limit:
                self._abort(
                    now, PATH_TOLERANCE_VIOLATED, f"{joint} is {abs(actual[i] - q_des[i]):.4f} rad off its path"
                )
                return True
        return False

    def _check_goal(self, now: float, actual: np.ndarray, velocity: np.ndarray) -> None:
        """Success when every joint is within its goal tolerance and stopped; abort after goal_time."""
        tolerance = {**self.goal_tolerance, **{k: v for k, v in self._goal.goal_tolerance.items() if v != 0}}
        final = self._spline.final
        off = [
            (j, abs(actual[i] - final[i]))
            for i, j in enumerate(self.joints)
            if tolerance.get(j, 0.0) > 0 and abs(actual[i] - final[i]) > tolerance[j]
        ]
        moving = np.max(np.abs(velocity)) > self.stopped_velocity_tolerance
        if not off and not moving:
            self._execution.finish(GoalStatus.SUCCEEDED, SUCCESSFUL, "", final=actual.copy())
            self._execution = None
            return
        allowed = self.goal_time if self._goal.goal_time_tolerance is None else self._goal.goal_time_tolerance
        if allowed > 0 and now > self._spline.end + allowed:
            what = ", ".join(f"{j} {e:.4f} rad" for j, e in off) or "the arm still moves"
            self._abort(now, GOAL_TOLERANCE_VIOLATED, f"not at the goal {allowed:.2f} s after the end: {what}")

    def _abort(self, now: float, code: int, message: str) -> None:
        self._begin_stop(now)
        if self._execution is not None:
            self._execution.finish(GoalStatus.ABORTED, code, f"controller {self.name!r}: {message}")
            self._execution = None

    def _begin_stop(self, now: float) -> None:
        """A stop ramp from the current state: velocities to zero within stop_trajectory_duration."""
        q, v = self.context.hardware.state()
        q, v = q[self.indices], v[self.indices]
        duration = max(self.stop_duration, 1e-3)
        stop = TrajectoryGoal(
            self.joints,
            (TrajectoryPoint(q + 0.5 * v * duration, np.zeros_like(q), np.zeros_like(q), duration),),
        )
        self._spline = Spline(stop, self.joints, now, q, v)
        self._goal, self._stopping = stop, True


@CONTROLLER_TYPES.register
class CompliantTrajectoryController(JointTrajectoryController):
    """A compliant-style trajectory controller: the same goals, at most `max_velocity` rad/s per joint
    (the trajectory is slowed down uniformly), and a stop with PATH_TOLERANCE_VIOLATED ("contact")
    when the robot touches an object of the simulated world (checked every `contact_period` s)."""

    type_name = "sim_controllers/CompliantTrajectoryController"
    hardware_interface = "hardware_interface::EffortJointInterface"

    def __init__(self, name: str, params: Mapping[str, Any], context: SimContext) -> None:
        super().__init__(name, params, context)
        self.max_velocity = float(self.params.get("max_velocity", 0.25))
        self.contact_period = float(self.params.get("contact_period", 0.01))
        if not self.max_velocity > 0:
            raise ConfigError(f"controller {name!r}: max_velocity must be > 0")
        self._next_contact_check = 0.0

    def shaped(self, goal: TrajectoryGoal) -> TrajectoryGoal:
        """The goal slowed down so that no joint exceeds max_velocity (times stretched by one factor)."""
        fastest = max(
            (float(np.max(np.abs(p.velocities))) for p in goal.points if p.velocities is not None), default=0.0
        )
        if goal.points[0].velocities is None:  # positions only: the speeds between points
            pairs = zip(goal.points[:-1], goal.points[1:])
            fastest = max(
                (float(np.max(np.abs(b.positions - a.positions))) / max(b.time - a.time, 1e-9) for a, b in pairs),
                default=0.0,
            )
        factor = max(1.0, fastest / self.max_velocity)
        if factor == 1.0:
            return goal

        def slow(point: TrajectoryPoint) -> TrajectoryPoint:
            return replace(
                point,
                time=point.time * factor,
                velocities=None if point.velocities is None else point.velocities / factor,
                accelerations=None if point.accelerations is None else point.accelerations / factor**2,
            )

        return replace(goal, points=tuple(slow(p) for p in goal.points))

    def _check_motion(self, now: float, actual: np.ndarray, velocity: np.ndarray) -> bool:
        if now >= self._next_contact_check:
            self._next_contact_check = now + self.contact_period
            q, _ = self.context.hardware.state()
            touched = self.context.touching(q)
            if touched is not None:
                self._abort(now, PATH_TOLERANCE_VIOLATED, f"contact with {touched!r}: stopped")
                return True
        return super()._check_motion(now, actual, velocity)


@CONTROLLER_TYPES.register
class GripperActionController(Controller):
    """A parallel gripper, as ros_control's gripper_action_controller: GripperCommand goals (position =
    opening, m) that move at `max_speed`, stall on an object between the fingers (then held) and reach
    their goal on nothing. Its `joint` (or `joints`: two fingers driven apart, both commanded alike)
    gives the opening as `opening_offset + joint_to_opening * position` (2: each finger moves by the
    joint's value; negative for fingers that close as the joint grows). Parameters: `max_speed` (m/s of
    the opening, 0.1), `stall_timeout` (s, 0.05), `goal_tolerance` (m, 0.001), `max_effort` (N, 140)."""

    type_name = "position_controllers/GripperActionController"
    hardware_interface = "hardware_interface::PositionJointInterface"

    def __init__(self, name: str, params: Mapping[str, Any], context: SimContext) -> None:
        super().__init__(name, params, context)
        if len(self.joints) not in (1, 2):
            raise ConfigError(
                f"controller {name!r}: a gripper controller drives one finger joint or two (joint or joints), "
                f"got {list(self.joints)}"
            )
        self.max_speed = float(self.params.get("max_speed", 0.1))
        self.stall_timeout = float(self.params.get("stall_timeout", 0.05))
        self.goal_tolerance = float(self.params.get("goal_tolerance", 0.001))
        self.max_effort = float(self.params.get("max_effort", 140.0))
        self.scale = float(self.params.get("joint_to_opening", 2.0))
        self.offset = float(self.params.get("opening_offset", 0.0))
        if not np.isfinite(self.scale) or abs(self.scale) < 1e-9:
            raise ConfigError(f"controller {name!r}: joint_to_opening must be non-zero, got {self.scale}")
        hardware = context.hardware
        lower = max(float(hardware.lower[i]) for i in self.indices)
        upper = min(float(hardware.upper[i]) for i in self.indices)
        self.min_opening, self.max_opening = sorted((self._opening_of(lower), self._opening_of(upper)))
        self._execution: Execution | None = None
        self._target = 0.0
        self._setpoint: float | None = None  # the opening commanded now (moves at max_speed)
        self._effort = 0.0
        self._blocked_since: float | None = None
        self._squeezing = False  # stalled on an object: the fingers keep closing if it goes

    def _opening_of(self, position: float) -> float:
        return self.offset + self.scale * position

    def _command(self, opening: float, velocity: float) -> None:
        """Every finger joint to the position of `opening` (m), moving at `velocity` (m/s of the opening)."""
        n = len(self.indices)
        position = (opening - self.offset) / self.scale
        self.context.hardware.command(self.indices, np.full(n, position), np.full(n, velocity / self.scale))

    def opening(self) -> float:
        """The current distance between the finger faces (m)."""
        q, _ = self.context.hardware.state()
        return self._opening_of(float(q[self.indices[0]]))

    def submit(self, position: float, max_effort: float, now: float) -> Execution:
        """Accepts a GripperCommand (opening in m) or rejects it with its reason."""
        execution = Execution()
        with self._lock:
            if not self.running:
                execution.finish(GoalStatus.REJECTED, message=f"controller {self.name!r} is not running")
                return execution
            if not np.isfinite(position) or not self.min_opening - 1e-9 <= position <= self.max_opening + 1e-9:
                execution.finish(
                    GoalStatus.REJECTED,
                    message=f"controller {self.name!r}: opening {position} m is outside "
                    f"[{self.min_opening:g}, {self.max_opening:g}]",
                )
                return execution
            if self._execution is not None:
                self._execution.finish(GoalStatus.PREEMPTED, message="preempted by a new goal")
            self._execution, self._target, self._blocked_since = execution, float(position), None
            self._squeezing = False
            self._setpoint = self.opening()
            self._effort = min(float(max_effort) if max_effort > 0 else self.max_effort, self.max_effort)
            execution.accepted_at = now
            if position > self.opening():
                self.context.grasped(self.name, None)  # opening lets go of what it held
        return execution

    def stop(self, now: float) -> None:
        with self._lock:
            if self._execution is not None:
                self._execution.finish(GoalStatus.ABORTED, message=f"controller {self.name!r} stopped")
                self._execution = None
            super().stop(now)

    def update(self, now: float, dt: float) -> None:
        with self._lock:
            execution = self._execution
            if execution is None:
                self._squeeze(dt)
                return
            opening = self.opening()
            if execution.cancel_requested.is_set():
                self.context.hardware.hold(self.indices)
                self._finish(GoalStatus.PREEMPTED, opening, False, False, "canceled")
                return
            fault = self.context.faults.get(self.name)
            if fault is not None and fault.kind == "fail_to_close" and self._target < opening:
                self.context.hardware.hold(self.indices)
                self._finish(GoalStatus.ABORTED, opening, False, False, "injected fault: the fingers did not move")
                return
            setpoint = opening if self._setpoint is None else self._setpoint
            limit = self._target
            obstacle = self.context.between_fingers(self.name, self.context.hardware.state()[0], opening)
            if obstacle is not None and self._target < opening:
                limit = max(limit, obstacle[1])  # the object stops the fingers at its width
            step = self.max_speed * dt
            new = setpoint + float(np.clip(limit - setpoint, -step, step))
            velocity = (new - setpoint) / dt if dt > 0 else 0.0
            self._setpoint = new
            self._command(new, velocity)
            execution.feedback = {"position": opening, "effort": 0.0}
            if new == self._target and abs(opening - self._target) <= self.goal_tolerance:
                self._finish(GoalStatus.SUCCEEDED, opening, False, True)
            elif obstacle is not None and new == limit and abs(opening - limit) <= self.goal_tolerance:
                self._blocked_since = now if self._blocked_since is None else self._blocked_since
                if now - self._blocked_since >= self.stall_timeout:
                    self.context.grasped(self.name, obstacle[0])
                    self._finish(GoalStatus.SUCCEEDED, opening, True, False)
                    self._squeezing = True

    def _squeeze(self, dt: float) -> None:
        """After a stall the fingers keep their effort, as a gripper's do: when the object they hold is
        taken from them, they close on to the goal (so a gripper that lost its object shows it)."""
        if not self._squeezing or self.context.holding(self.name) or self._setpoint is None:
            return
        opening = self.opening()
        obstacle = self.context.between_fingers(self.name, self.context.hardware.state()[0], opening)
        limit = max(self._target, obstacle[1]) if obstacle is not None else self._target
        new = self._setpoint + float(np.clip(limit - self._setpoint, -self.max_speed * dt, self.max_speed * dt))
        velocity = (new - self._setpoint) / dt if dt > 0 else 0.0
        self._setpoint = new
        self._command(new, velocity)
        if new == limit:
            self._squeezing = False

    def _finish(self, status: GoalStatus, position: float, stalled: bool, reached: bool, message: str = "") -> None:
        effort = self._effort if stalled else 0.0
        self._execution.finish(
            status, message=message, position=position, effort=effort, stalled=stalled, reached_goal=reached
        )
        self._execution = None


def make_controller(name: str, params: Mapping[str, Any], context: SimContext) -> Controller:
    """A controller from its parameters (`type` names its registered type); ConfigError on bad ones."""
    kind = params.get("type")
    if not isinstance(kind, str):
        raise ConfigError(f"controller {name!r}: a type is required (known: {', '.join(CONTROLLER_TYPES.names())})")
    try:
        cls = CONTROLLER_TYPES.get(kind)
    except KeyError as exc:
        raise ConfigError(f"controller {name!r}: {exc}") from None
    return cls(name, params, context)
