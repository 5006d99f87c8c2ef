"""The outcome of a planning request: a code, a message, the path, the trajectory and timings."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.codes import Code
from .paths import path_length


@dataclass(frozen=True)
class Trajectory:
    """Timed joint waypoints, ready to become a trajectory_msgs/JointTrajectory."""

    joint_names: list[str]
    times: np.ndarray  # (T,) s from start
    positions: np.ndarray  # (T, dof)
    velocities: np.ndarray
    accelerations: np.ndarray

    @property
    def duration(self) -> float:
        """Seconds from the first to the last waypoint."""
        return float(self.times[-1]) if len(self.times) else 0.0


@dataclass(frozen=True)
class PlanResult:
    """What a plan produced; truthy only on success."""

    code: Code
    message: str
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # (M, dof) waypoints
    trajectory: Trajectory | None = None
    goal_index: int = -1  # which of the goal configurations was reached
    planning_time: float = 0.0
    simplify_time: float = 0.0
    parameterization_time: float = 0.0
    planner: str = ""

    def __bool__(self) -> bool:
        return self.code == Code.SUCCESS

    @property
    def length(self) -> float:
        """Joint-space length of the path (sum of Euclidean segment lengths)."""
        return path_length(self.path)
