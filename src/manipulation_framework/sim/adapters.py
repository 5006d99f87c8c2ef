"""The execution protocols (`execution/interfaces.py`) implemented in-process over a SimCell, so
that skills run against the simulated cell without a ROS master (the ROS clients are the others)."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from ..execution.interfaces import GoalResult, GoalState, ToolReply
from ..model.errors import UnknownControllerError
from ..planning.result import Trajectory
from .cell import SimCell
from .configuration_manager import ConfigurationManager
from .controllers import Execution, GoalStatus, GripperActionController, JointTrajectoryController
from .trajectory import TrajectoryGoal, TrajectoryPoint

_STATES = {
    GoalStatus.SUCCEEDED: GoalState.SUCCEEDED,
    GoalStatus.ABORTED: GoalState.ABORTED,
    GoalStatus.PREEMPTED: GoalState.PREEMPTED,
    GoalStatus.REJECTED: GoalState.REJECTED,
}


class SimGoalHandle:
    """A GoalHandle over a simulated controller's Execution."""

    def __init__(self, execution: Execution) -> None:
        self.execution = execution
        self.sent_at = time.monotonic()

    @property
    def done_at(self) -> float | None:
        return self.execution.finished_at

    def wait(self, timeout: float) -> bool:
        return self.execution.done.wait(timeout)

    def cancel(self) -> None:
        self.execution.cancel()

    def result(self) -> GoalResult:
        e = self.execution
        if not e.done.is_set():
            return GoalResult(GoalState.PENDING)
        return GoalResult(_STATES[e.status], e.error_code, e.message, dict(e.result))


class SimTrajectoryExecutor:
    """TrajectoryExecutor over the cell's trajectory controllers."""

    def __init__(self, cell: SimCell) -> None:
        self.cell = cell

    def controllers(self) -> list[str]:
        return [c.name for c in self.cell.controllers.list() if c.type.endswith("TrajectoryController")]

    def joints(self, controller: str) -> list[str] | None:
        target = self.cell.controllers.controller(controller)
        return list(target.joints) if isinstance(target, JointTrajectoryController) else None

    def send(self, controller: str, trajectory: Trajectory) -> SimGoalHandle:
        target = self.cell.controllers.controller(controller)
        if not isinstance(target, JointTrajectoryController):
            raise UnknownControllerError(
                f"no trajectory controller {controller!r} is loaded (trajectory controllers: {self.controllers()})"
            )
        points = tuple(
            TrajectoryPoint(np.array(q), np.array(v), np.array(a), float(t))
            for t, q, v, a in zip(
                trajectory.times, trajectory.positions, trajectory.velocities, trajectory.accelerations
            )
        )
        goal = TrajectoryGoal(tuple(trajectory.joint_names), points)
        return SimGoalHandle(target.submit(goal, self.cell.clock()))

    def reachable(self, controller: str) -> bool:
        return isinstance(self.cell.controllers.controller(controller), JointTrajectoryController)


class SimGripperDriver:
    """GripperDriver over the cell's gripper controllers."""

    def __init__(self, cell: SimCell) -> None:
        self.cell = cell

    def grippers(self) -> list[str]:
        return [c.name for c in self.cell.controllers.list() if c.type.endswith("GripperActionController")]

    def command(self, gripper: str, position: float, max_effort: float) -> SimGoalHandle:
        target = self.cell.controllers.controller(gripper)
        if not isinstance(target, GripperActionController):
            raise UnknownControllerError(f"no gripper controller {gripper!r} is loaded (grippers: {self.grippers()})")
        return SimGoalHandle(target.submit(position, max_effort, self.cell.clock()))

    def joints(self, gripper: str) -> list[str] | None:
        target = self.cell.controllers.controller(gripper)
        return list(target.joints) if isinstance(target, GripperActionController) else None

    def reachable(self, gripper: str) -> bool:
        return isinstance(self.cell.controllers.controller(gripper), GripperActionController)


class SimToolDriver:
    """ToolDriver over the cell's tools."""

    def __init__(self, cell: SimCell) -> None:
        self.cell = cell

    def command(
        self, tool_id: str, action: str, property_id: str = "", torque: float = math.nan, rpm: float = math.nan
    ) -> ToolReply:
        answer = self.cell.tools.command(tool_id, action, property_id, torque, rpm)
        return ToolReply(answer.code, answer.message, answer.running)

    def reachable(self) -> bool:
        return True


class SimConfigurationSwitcher:
    """ConfigurationSwitcher over a configuration manager of the cell's controllers."""

    def __init__(self, manager: ConfigurationManager) -> None:
        self.manager = manager

    def configurations(self) -> list[str]:
        return list(self.manager.configurations)

    def active(self) -> str | None:
        return self.manager.active

    def start(self, name: str, strictness: int) -> tuple[bool, str]:
        return self.manager.start(name, strictness)


class SimJointStates:
    """JointStates read straight from the cell's hardware."""

    def __init__(self, cell: SimCell) -> None:
        self.cell = cell

    def _pick(self, names: Sequence[str], values: np.ndarray, all_names: list[str]) -> np.ndarray | None:
        index = {n: i for i, n in enumerate(all_names)}
        if any(n not in index for n in names):
            return None
        return np.array([values[index[n]] for n in names])

    def positions(self, names: Sequence[str]) -> np.ndarray | None:
        all_names, q, _ = self.cell.joint_state()
        return self._pick(names, q, all_names)

    def velocities(self, names: Sequence[str]) -> np.ndarray | None:
        all_names, _, v = self.cell.joint_state()
        return self._pick(names, v, all_names)
