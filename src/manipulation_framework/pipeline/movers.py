"""How MoveRobot runs a trajectory: through the Skills Manager when there is one, else straight to a
FollowJointTrajectory controller; both with the execution layer's monitoring."""

from __future__ import annotations

import threading

from ..execution.interfaces import JointStates, TrajectoryExecutor
from ..execution.monitor import ExecutionParams, execute
from ..model.codes import Code
from ..planning.result import Trajectory
from ..skills.manager import SkillsManager
from .heuristic import MoveFunction


def skills_mover(manager: SkillsManager) -> MoveFunction:
    """Runs trajectories as the `follow_trajectory` skill (configuration switching, one motion at a time)."""

    def move(trajectory: Trajectory, cancel: threading.Event) -> tuple[Code, str]:
        outcome = manager.run("follow_trajectory", {"trajectory": trajectory}, cancel)
        return outcome.code, outcome.message

    return move


def direct_mover(
    executor: TrajectoryExecutor, states: JointStates, controller: str, params: ExecutionParams | None = None
) -> MoveFunction:
    """Sends trajectories to `controller` under the same monitoring as the skills."""
    params = params or ExecutionParams()

    def move(trajectory: Trajectory, cancel: threading.Event) -> tuple[Code, str]:
        report = execute(executor, states, controller, trajectory, params, cancel)
        return report.code, report.message

    return move
