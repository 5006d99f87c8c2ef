"""Planning for one move group on snapshots of one planning scene: joint, pose and Cartesian goals."""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ..collision import CHECKERS, CollisionChecker
from ..model.codes import Code
from ..model.errors import ManipulationError
from ..model.geometry import Pose, matrix_to_quaternion, quaternion_to_matrix
from ..robot.move_group import MoveGroup
from ..scene.planning_scene import PlanningScene
from .motion_planner import MotionPlanner
from .params import PlanningParams
from .result import PlanResult, Trajectory
from .time_parameterization import certified_time_optimal, rest_to_rest, trajectory_edges
from .validity import StateValidity

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CartesianResult:
    """A straight-line move: the joint path of the part achieved and the fraction of the line it covers."""

    path: np.ndarray
    fraction: float
    message: str


def group_params(params: PlanningParams, group: MoveGroup) -> PlanningParams:
    """`params` with the group's own planning_time where it has one (a group of groups: more joints)."""
    if group.config.planning_time is None:
        return params
    return replace(params, planning_time=float(group.config.planning_time))


class PlanningContext:
    """Plans `group` motions; every plan works on the scene snapshot taken when it starts."""

    def __init__(
        self,
        scene: PlanningScene,
        group: MoveGroup,
        params: PlanningParams | None = None,
        acceleration_limits: np.ndarray | None = None,
    ) -> None:
        self.scene = scene
        self.group = group
        self.params = params or PlanningParams()
        chain = group.chain
        self._vmax = np.where(np.isfinite(chain.velocity_limits), chain.velocity_limits, 1.0)
        if acceleration_limits is None:  # the joints' own (a MoveIt config's joint_limits.yaml), else the default
            given = chain.acceleration_limits
            acceleration_limits = np.where(np.isfinite(given), given, self.params.default_acceleration_limit)
        self._amax = np.broadcast_to(np.asarray(acceleration_limits, dtype=float), (chain.dof,)).copy()

    def checker(self) -> CollisionChecker:
        """A collision checker on the current snapshot (the kept one while the world is unchanged)."""
        return CHECKERS.checker(self.scene.body, self.scene.snapshot(), self.group.chain)

    def current_configuration(self) -> np.ndarray:
        """The group's joints in the scene's robot state."""
        state = self.scene.snapshot().robot_state
        return np.array([state[name] for name in self.group.joint_names])

    # ---- goals -----------------------------------------------------------------------------
    def plan_to_joints(self, goals: np.ndarray, start: np.ndarray | None = None, timed: bool = True) -> PlanResult:
        """A timed, collision-free trajectory to the cheapest reachable of `goals` (G, dof) (not `timed`:
        the certified path alone, for a caller that extends it before timing it once)."""
        start = self.current_configuration() if start is None else np.asarray(start, dtype=float)
        return self.plan_with(self.checker(), start, goals, timed)

    def plan_with(self, checker: StateValidity, start: np.ndarray, goals: np.ndarray, timed: bool = True) -> PlanResult:
        """plan_to_joints on a given checker (one snapshot for several plans): a certified path,
        then its timing (`parameterize`) when `timed`."""
        result = MotionPlanner(checker, self.params).plan(start, goals)
        if not result or not timed:
            return result
        t0 = time.perf_counter()
        trajectory = self.parameterize(result.path, checker)
        return replace(result, trajectory=trajectory, parameterization_time=time.perf_counter() - t0)

    def plan_to_pose(
        self, pose: Pose | np.ndarray, start: np.ndarray | None = None, frame: str = "", timed: bool = True
    ) -> PlanResult:
        """Plan to every IK solution of the end-link pose at once; the planner picks the reachable one
        (`timed` as plan_to_joints)."""
        try:
            ik = self.group.ik(pose, max_solutions=16, frame=frame)
        except ManipulationError as exc:
            return PlanResult(Code.INVALID_GOAL_CONSTRAINTS, str(exc))
        if not ik:
            return PlanResult(Code.NO_IK_SOLUTION, "no IK solution for the target pose within the joint limits")
        return self.plan_to_joints(ik.solutions, start, timed)

    # ---- timing ----------------------------------------------------------------------------
    def parameterize(self, path: np.ndarray, checker: StateValidity, max_velocity: float | None = None) -> Trajectory:
        """The timed trajectory of `path`, whose edges `checker`'s edge check has passed (a plan's,
        a Cartesian line's): time-optimal with its corners' blends certified
        (`certified_time_optimal`), else rest to rest on the edges themselves. `max_velocity`
        (rad/s) caps every joint's speed further (a controller that follows no faster)."""
        p = self.params
        vmax = self._vmax * p.max_velocity_scaling_factor
        if max_velocity is not None:
            vmax = np.minimum(vmax, max_velocity)
        amax = self._amax * p.max_acceleration_scaling_factor
        names, dt = self.group.joint_names, p.trajectory_sample_time
        edges = trajectory_edges(checker, p)
        try:
            timed = certified_time_optimal(path, names, vmax, amax, dt, p.path_tolerance, edges.path)
        finally:
            edges.close()
        return timed if timed is not None else rest_to_rest(path, names, vmax, amax, dt)

    # ---- Cartesian straight lines ------------------------------------------------------------
    def cartesian_path(
        self,
        target: np.ndarray,
        start: np.ndarray | None = None,
        max_step: float = 0.01,
        jump_threshold: float = 0.5,
        checker: StateValidity | None = None,
        avoid_collisions: bool = True,
    ) -> CartesianResult:
        """The end link moved on a straight line to `target` (base frame, 4x4), as far as possible.

        Steps of at most `max_step` metres (orientation slerped alongside); each step's IK is
        the solution nearest the previous configuration; the move stops at a joint jump larger
        than `jump_threshold` rad, at a collision (unless not `avoid_collisions`), or where IK fails.
        `checker` (default: one on the current snapshot) lets several lines be checked on one snapshot.
        """
        group = self.group
        checker = checker or self.checker()
        q = self.current_configuration() if start is None else np.asarray(start, dtype=float)
        begin = group.fk(q)
        distance = float(np.linalg.norm(target[:3, 3] - begin[:3, 3]))
        angle = _rotation_angle(begin[:3, :3], target[:3, :3])
        steps = max(1, math.ceil(max(distance / max_step, angle / (max_step * 10.0))))
        path = [q]
        p = self.params
        edges = checker.edge_check(p.longest_valid_segment, p.near_contact_refinement) if avoid_collisions else None
        try:
            q0, q1 = matrix_to_quaternion(begin[:3, :3]), matrix_to_quaternion(target[:3, :3])
            for k in range(1, steps + 1):
                t = k / steps
                pose = np.eye(4)
                pose[:3, :3] = quaternion_to_matrix(_slerp(q0, q1, t))
                pose[:3, 3] = (1 - t) * begin[:3, 3] + t * target[:3, 3]
                ik = group.ik(pose, max_solutions=8, seed=path[-1], timeout=0.002)
                if not ik:
                    return CartesianResult(np.array(path), (k - 1) / steps, f"no IK solution at {t:.0%} of the line")
                nearest = ik.solutions[np.argmin(np.max(np.abs(ik.solutions - path[-1]), axis=1))]
                if np.max(np.abs(nearest - path[-1])) > jump_threshold:
                    return CartesianResult(np.array(path), (k - 1) / steps, f"joint jump at {t:.0%} of the line")
                if edges is not None and not edges(path[-1], nearest):
                    return CartesianResult(np.array(path), (k - 1) / steps, f"collision at {t:.0%} of the line")
                path.append(nearest)
        finally:
            if edges is not None:
                edges.close()
        return CartesianResult(np.array(path), 1.0, f"straight line of {distance:.3f} m in {steps} steps")


def _slerp(a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    dot = float(a @ b)
    if dot < 0:
        b, dot = -b, -dot
    if dot > 0.9995:
        out = a + t * (b - a)
        return out / np.linalg.norm(out)
    theta = math.acos(dot)
    return (math.sin((1 - t) * theta) * a + math.sin(t * theta) * b) / math.sin(theta)


def _rotation_angle(a: np.ndarray, b: np.ndarray) -> float:
    cos = (float(np.trace(a.T @ b)) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, cos)))
