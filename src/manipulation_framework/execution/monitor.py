"""Trajectory execution with MoveIt's monitoring: start check, duration bound, result, final check.

As MoveIt's TrajectoryExecutionManager (same parameter names and defaults): a trajectory is sent
only when the robot is within `allowed_start_tolerance` of its first point; the controller has
`allowed_execution_duration_scaling` x the trajectory's duration + `allowed_goal_duration_margin`
to finish, after which the goal is canceled (the arm stops) and the execution TIMED_OUT; a
controller's abort or rejection is CONTROL_FAILED with its message; and the final state must be
within `allowed_goal_tolerance` of the last point. A cancel request stops the arm (PREEMPTED).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ..model.codes import Code
from ..model.errors import ConfigError, JointsMismatchError
from ..model.names import number
from ..planning.result import Trajectory
from .interfaces import GoalHandle, GoalState, JointStates, TrajectoryExecutor

#: s between checks of a running goal (its end, the cancel request)
POLL = 0.005


@dataclass(frozen=True)
class ExecutionParams:
    """How executions are monitored (MoveIt's names where MoveIt has them)."""

    allowed_execution_duration_scaling: float = 1.2
    allowed_goal_duration_margin: float = 0.5  # s
    allowed_start_tolerance: float = 0.01  # rad; 0: not checked
    allowed_goal_tolerance: float = 0.01  # rad, final state against the last point; 0: not checked
    stop_timeout: float = 1.0  # s to wait for a canceled goal to end

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0):
                raise ConfigError(f"execution parameters: {f.name} must be a finite number >= 0, got {value!r}")
        if self.allowed_execution_duration_scaling < 1.0:
            raise ConfigError("execution parameters: allowed_execution_duration_scaling must be >= 1")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None, where: str = "execution") -> ExecutionParams:
        """From a YAML mapping; unknown keys are an error naming them."""
        data = dict(data or {})
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)} (known: {sorted(known)})")
        try:
            return cls(**{k: float(v) for k, v in data.items()})
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: {exc}") from None


@dataclass(frozen=True)
class ExecutionReport:
    """What an execution did: a code, a message, durations (s) and when its first point was sent."""

    code: Code
    message: str
    planned_duration: float = 0.0
    actual_duration: float = 0.0
    sent_at: float | None = None  # monotonic
    result_at: float | None = None  # monotonic time the controller's result arrived
    final: np.ndarray | None = None

    def __bool__(self) -> bool:
        return self.code == Code.SUCCESS


def execute(
    executor: TrajectoryExecutor,
    states: JointStates,
    controller: str,
    trajectory: Trajectory,
    params: ExecutionParams,
    cancel: threading.Event | None = None,
    track: Callable[[GoalHandle], object] | None = None,
) -> ExecutionReport:
    """Runs `trajectory` on `controller` under monitoring; the arm is stopped on every failure path.
    `track` is told of the goal as soon as it is sent (a skill keeps it, to stop it if needed)."""
    cancel = cancel or threading.Event()
    names = list(trajectory.joint_names)
    planned = trajectory.duration
    current = states.positions(names)
    if current is None:
        return ExecutionReport(Code.START_STATE_INVALID, f"no joint state for {names}: cannot check the start")
    if params.allowed_start_tolerance > 0:
        deviation = np.abs(current - trajectory.positions[0])
        worst = int(np.argmax(deviation))
        if deviation[worst] > params.allowed_start_tolerance:
            return ExecutionReport(
                Code.START_STATE_INVALID,
                f"the robot is not at the trajectory's start: {names[worst]} is {number(float(deviation[worst]))} rad "
                f"off (allowed_start_tolerance {params.allowed_start_tolerance:g})",
                planned,
            )
    expected = executor.joints(controller)
    if expected is not None and sorted(expected) != sorted(names):
        raise JointsMismatchError(
            f"the trajectory's joints {names} are not those of {controller} ({list(expected)}): nothing sent"
        )
    handle = executor.send(controller, trajectory)
    if track is not None:
        track(handle)
    deadline = (
        handle.sent_at + planned * params.allowed_execution_duration_scaling + params.allowed_goal_duration_margin
    )
    while not handle.wait(POLL):
        if cancel.is_set():
            return _stopped(handle, params, Code.PREEMPTED, "canceled: the arm was stopped", planned)
        if time.monotonic() > deadline:
            allowed = deadline - handle.sent_at
            return _stopped(
                handle,
                params,
                Code.TIMED_OUT,
                f"{controller} did not finish within {allowed:.2f} s (planned {planned:.2f} s x "
                f"{params.allowed_execution_duration_scaling:g} + {params.allowed_goal_duration_margin:g}): stopped",
                planned,
            )
    result_at = handle.done_at or time.monotonic()
    result = handle.result()
    actual = result_at - handle.sent_at
    if result.state is not GoalState.SUCCEEDED:
        what = {GoalState.REJECTED: "rejected the trajectory", GoalState.PREEMPTED: "preempted the trajectory"}.get(
            result.state, "aborted the trajectory"
        )
        detail = f" (error {result.error_code}: {result.message})" if result.message or result.error_code else ""
        return ExecutionReport(
            Code.CONTROL_FAILED, f"{controller} {what}{detail}", planned, actual, handle.sent_at, result_at
        )
    final = states.positions(names)
    if params.allowed_goal_tolerance > 0 and final is not None:
        deviation = np.abs(final - trajectory.positions[-1])
        worst = int(np.argmax(deviation))
        if deviation[worst] > params.allowed_goal_tolerance:
            return ExecutionReport(
                Code.GOAL_CONSTRAINTS_VIOLATED,
                f"{controller} ended {number(float(deviation[worst]))} rad from the goal in {names[worst]} "
                f"(allowed_goal_tolerance {params.allowed_goal_tolerance:g})",
                planned,
                actual,
                handle.sent_at,
                result_at,
                final,
            )
    return ExecutionReport(
        Code.SUCCESS,
        f"executed on {controller} in {actual:.2f} s (planned {planned:.2f} s)",
        planned,
        actual,
        handle.sent_at,
        result_at,
        final,
    )


def _stopped(handle, params: ExecutionParams, code: Code, message: str, planned: float) -> ExecutionReport:
    """Cancels the goal and waits for the controller to end it (the arm stopped)."""
    handle.cancel()
    if not handle.wait(params.stop_timeout):
        message += f"; the controller did not confirm the stop within {params.stop_timeout:g} s"
    return ExecutionReport(code, message, planned, time.monotonic() - handle.sent_at, handle.sent_at)
