"""Joint trajectories as a trajectory controller receives them, and their interpolation.

As ros_control's joint_trajectory_controller: between two points the segment is quintic when
both carry accelerations, cubic when they carry velocities, linear otherwise; the trajectory
starts from the controller's current desired state when its first point lies in the future.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class TrajectoryPoint:
    """Positions (and optionally velocities, accelerations) at `time` s after the trajectory's start."""

    positions: np.ndarray
    velocities: np.ndarray | None = None
    accelerations: np.ndarray | None = None
    time: float = 0.0


@dataclass(frozen=True)
class TrajectoryGoal:
    """A control_msgs/FollowJointTrajectory goal in plain types (tolerances by joint name, rad)."""

    joint_names: tuple[str, ...]
    points: tuple[TrajectoryPoint, ...]
    start_time: float | None = None  # controller clock (s); None: now
    path_tolerance: Mapping[str, float] = field(default_factory=dict)
    goal_tolerance: Mapping[str, float] = field(default_factory=dict)
    goal_time_tolerance: float | None = None  # None: the controller's own

    @property
    def duration(self) -> float:
        """Time of the last point after the start (s)."""
        return self.points[-1].time if self.points else 0.0


def validation_error(goal: TrajectoryGoal, joints: tuple[str, ...]) -> str | None:
    """Why a controller of `joints` cannot follow `goal` (None: it can), as ros_control refuses goals."""
    if set(goal.joint_names) != set(joints) or len(goal.joint_names) != len(joints):
        return f"the goal's joints {list(goal.joint_names)} are not the controller's {list(joints)}"
    if not goal.points:
        return "the trajectory has no points"
    n = len(joints)
    previous = -np.inf
    for k, point in enumerate(goal.points):
        arrays = {"positions": point.positions, "velocities": point.velocities, "accelerations": point.accelerations}
        for what, values in arrays.items():
            if values is None:
                continue
            if len(values) != n:
                return f"point {k} has {len(values)} {what} for {n} joints"
            if not np.all(np.isfinite(values)):
                return f"point {k} has NaN or inf {what}"
        if not np.isfinite(point.time) or point.time <= previous or point.time < 0:
            return f"point {k}: time_from_start {point.time} is not after the previous point's"
        previous = point.time
    for name, value in {**goal.path_tolerance, **goal.goal_tolerance}.items():
        if name not in joints:
            return f"a tolerance names joint {name!r}, which the controller does not have"
        if not np.isfinite(value):
            return f"the tolerance of {name!r} is not finite"
    return None


@dataclass(frozen=True)
class _Segment:
    t0: float
    t1: float
    coefficients: np.ndarray  # (6, n) polynomial in (t - t0), lowest order first


class Spline:
    """The piecewise polynomial through a goal's points, in the controller's order of joints."""

    def __init__(
        self, goal: TrajectoryGoal, joints: tuple[str, ...], start: float, now_q: np.ndarray, now_v: np.ndarray
    ) -> None:
        order = [goal.joint_names.index(j) for j in joints]

        def pick(values):
            return None if values is None else np.asarray(values, dtype=float)[order]

        points = [(start + p.time, pick(p.positions), pick(p.velocities), pick(p.accelerations)) for p in goal.points]
        if points[0][0] > start + 1e-9 or len(points) == 1:
            points.insert(0, (start, now_q.copy(), now_v.copy(), np.zeros_like(now_q)))
        self.start, self.end = points[0][0], points[-1][0]
        self.final = points[-1][1]
        self._segments = [_segment(a, b) for a, b in zip(points[:-1], points[1:])]

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and accelerations at time t (held at the ends)."""
        if t >= self.end or not self._segments:
            n = len(self.final)
            return self.final.copy(), np.zeros(n), np.zeros(n)
        seg = next((s for s in self._segments if t < s.t1), self._segments[-1])
        tau = max(0.0, t - seg.t0)
        c = seg.coefficients
        q = sum(c[k] * tau**k for k in range(6))
        v = sum(k * c[k] * tau ** (k - 1) for k in range(1, 6))
        a = sum(k * (k - 1) * c[k] * tau ** (k - 2) for k in range(2, 6))
        return q, v, a


def _segment(a, b) -> _Segment:
    (t0, q0, v0, a0), (t1, q1, v1, a1) = a, b
    T = t1 - t0
    n = len(q1)
    c = np.zeros((6, n))
    if T <= 1e-9:  # a point at the segment's own start (time_from_start 0): jump to it, as ros_control does
        c[0] = q1
    elif v0 is None or v1 is None:  # linear
        c[0], c[1] = q0, (q1 - q0) / T
    elif a0 is None or a1 is None:  # cubic
        c[0], c[1] = q0, v0
        c[2] = (3 * (q1 - q0) - (2 * v0 + v1) * T) / T**2
        c[3] = (2 * (q0 - q1) + (v0 + v1) * T) / T**3
    else:  # quintic
        c[0], c[1], c[2] = q0, v0, 0.5 * a0
        h = q1 - q0
        c[3] = (20 * h - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T**2) / (2 * T**3)
        c[4] = (-30 * h + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T**2) / (2 * T**4)
        c[5] = (12 * h - 6 * (v1 + v0) * T + (a1 - a0) * T**2) / (2 * T**5)
    return _Segment(t0, t1, c)
