"""What the framework needs of a robot to execute: small protocols, implemented by ROS clients at the
edge (`ros/execution_clients.py`) and in-process over the simulated cell (`sim/adapters.py`), so
skills are tested without a master."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Protocol

import numpy as np

from ..planning.result import Trajectory


class GoalState(Enum):
    """How a goal sent to a controller ended (actionlib's terminal states), or that it has not."""

    PENDING = "pending"
    SUCCEEDED = "succeeded"
    ABORTED = "aborted"
    PREEMPTED = "preempted"  # canceled or replaced
    REJECTED = "rejected"
    LOST = "lost"  # the server went away


@dataclass(frozen=True)
class GoalResult:
    """A goal's end: its state, the controller's error code (0 = success) and text, and its result fields."""

    state: GoalState
    error_code: int = 0
    message: str = ""
    values: dict[str, Any] = field(default_factory=dict)


class GoalHandle(Protocol):
    """A goal a controller took (or refused)."""

    sent_at: float  # monotonic time the goal (its first point) left for the controller
    done_at: float | None  # monotonic time its result arrived (None: not yet)

    def wait(self, timeout: float) -> bool:
        """Waits up to `timeout` s; True when the goal has ended."""
        ...

    def cancel(self) -> None:
        """Asks the controller to stop the goal (it then ends PREEMPTED)."""
        ...

    def result(self) -> GoalResult:
        """The end of the goal (state PENDING while it runs)."""
        ...


class TrajectoryExecutor(Protocol):
    """Sends joint trajectories to trajectory controllers (control_msgs/FollowJointTrajectory)."""

    def controllers(self) -> list[str]:
        """The trajectory controllers loaded (ControlError when the controller manager does not answer)."""
        ...

    def joints(self, controller: str) -> list[str] | None:
        """The joints of `controller`, in its order (None: not known)."""
        ...

    def send(self, controller: str, trajectory: Trajectory) -> GoalHandle:
        """Sends a trajectory to `controller` (UnknownControllerError when it cannot be reached)."""
        ...

    def reachable(self, controller: str) -> bool:
        """Does `controller` take goals now (its action server answers)?"""
        ...


class GripperDriver(Protocol):
    """Commands grippers (control_msgs/GripperCommand: position is the opening, m)."""

    def grippers(self) -> list[str]:
        """The gripper controllers loaded (ControlError when the controller manager does not answer)."""
        ...

    def command(self, gripper: str, position: float, max_effort: float) -> GoalHandle:
        """Sends a GripperCommand; the result's values hold position, effort, stalled and reached_goal."""
        ...

    def joints(self, gripper: str) -> list[str] | None:
        """The joints of a gripper controller (None: not known)."""
        ...

    def reachable(self, gripper: str) -> bool:
        """Does `gripper` take goals now (its action server answers)?"""
        ...


@dataclass(frozen=True)
class ToolReply:
    """A tool's answer: its own code (0: done) and message."""

    code: int
    message: str
    running: bool = False


class ToolDriver(Protocol):
    """Commands tools by id (start, stop, set with a named property or torque and rpm)."""

    def command(
        self, tool_id: str, action: str, property_id: str = "", torque: float = float("nan"), rpm: float = float("nan")
    ) -> ToolReply:
        """One tool command."""
        ...

    def reachable(self) -> bool:
        """Does the tool interface answer now?"""
        ...


class ConfigurationSwitcher(Protocol):
    """Starts controller configurations (cnr_ros_control's configuration manager)."""

    def configurations(self) -> list[str]:
        """The configurations it knows (ControlError when it does not answer)."""
        ...

    def active(self) -> str | None:
        """The configuration running now, if known."""
        ...

    def start(self, name: str, strictness: int) -> tuple[bool, str]:
        """Starts `name` (strictness 0 force restart, 1 best effort, 2 strict)."""
        ...


class JointStates(Protocol):
    """The robot's current joint state."""

    def positions(self, names: Sequence[str]) -> np.ndarray | None:
        """The latest positions of `names` (None: some are unknown)."""
        ...

    def velocities(self, names: Sequence[str]) -> np.ndarray | None:
        """The latest velocities of `names` (None: some are unknown)."""
        ...


@dataclass
class RobotInterfaces:
    """One robot as skills reach it: an implementation of each protocol (the ROS clients of
    `ros/execution_clients.py`, or the simulated cell's adapters of `sim/adapters.py`)."""

    executor: TrajectoryExecutor
    gripper: GripperDriver
    tools: ToolDriver
    configurations: ConfigurationSwitcher
    joint_states: JointStates
