"""A move group: a named chain with its IK solver, preferred configuration and joint weights; or
a group of groups (both arms), planned as one."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..model.errors import ConfigError, InvalidPoseError, InvalidRequestError
from ..model.geometry import Pose
from ..model.names import frame_name, number
from .chain import KinematicChain
from .ik import select_solver
from .urdf_model import RobotModel

log = logging.getLogger(__name__)
#: s: the longest IK solve a request may ask for
MAX_IK_TIMEOUT = 10.0


@dataclass(frozen=True)
class MoveGroupConfig:
    """YAML settings of a move group (see README, `move_groups`)."""

    name: str
    base_link: str = ""
    tip_link: str = ""
    tool_link: str | None = None
    groups: tuple[str, ...] = ()  # a group of these groups (their joints in this order), as MoveIt's both_arms
    preferred_configuration: tuple[float, ...] | None = None
    joint_weights: tuple[float, ...] | None = None
    ik_solver: str = "auto"
    ik_parameters: dict[str, Any] = field(default_factory=dict)
    ik_timeout: float = 0.005
    max_ik_solutions: int = 8
    planning_time: float | None = None  # s per plan attempt for this group (None: the planning parameters')


@dataclass(frozen=True)
class IkResult:
    """Distinct IK solutions sorted by weighted distance to the preferred configuration; truthy when any."""

    solutions: np.ndarray
    costs: np.ndarray
    solver: str
    time: float

    def __bool__(self) -> bool:
        return len(self.solutions) > 0

    def __len__(self) -> int:
        return len(self.solutions)


class MoveGroup:
    """FK, Jacobian and IK of one move group, on the frame of its tool link (or tip link); a group of
    groups (`members`) has their joints, their preferred configurations and weights, and no IK."""

    def __init__(self, model: RobotModel, config: MoveGroupConfig, members: tuple[MoveGroup, ...] = ()) -> None:
        self.name = config.name
        self.model = model
        self.members = members
        if members:
            if not config.base_link:  # the link above every member's base
                config = replace(config, base_link=model.common_ancestor([g.config.base_link for g in members]))
            self.chain = KinematicChain.joined(model, config.base_link, [g.chain for g in members])
            self.end_links = tuple(g.end_link for g in members)
            default_preferred = np.concatenate([g.preferred for g in members])
            default_weights = np.concatenate([g.weights for g in members])
        else:
            end = config.tool_link or config.tip_link
            model.link(config.tip_link)
            if config.tool_link:
                model.fixed_transform(config.tip_link, config.tool_link)  # the TCP must be rigid on the tip
            self.chain = KinematicChain(model, config.base_link, end)
            self.end_links = (end,)
            default_preferred, default_weights = self.chain.middle_configuration(), np.ones(self.chain.dof)
        self.config = config
        self.end_link = self.end_links[0]
        self.joint_names = list(self.chain.joint_names)
        dof = self.chain.dof
        self.preferred = self._vector(config.preferred_configuration, dof, "preferred_configuration", default_preferred)
        self.weights = self._vector(config.joint_weights, dof, "joint_weights", default_weights)
        if np.any(self.weights < 0):
            raise ConfigError(f"group {config.name!r}: joint_weights must be >= 0")
        if not self.chain.within_limits(self.preferred):
            raise ConfigError(f"group {config.name!r}: preferred_configuration is outside the joint limits")
        if config.planning_time is not None and not (
            isinstance(config.planning_time, (int, float)) and config.planning_time > 0
        ):
            raise ConfigError(f"group {config.name!r}: planning_time must be a number of seconds > 0")
        self._frames: dict[str, np.ndarray] = {}
        self.solver = None if members else select_solver(config.ik_solver, self.chain, **config.ik_parameters)
        log.info(
            "group %s: %s -> %s, %d joints, IK solver %s",
            self.name,
            config.base_link,
            ", ".join(self.end_links),
            dof,
            self.solver.name if self.solver else "none (a group of groups)",
        )

    def _single(self, what: str) -> None:
        if self.members:
            names = [g.name for g in self.members]
            raise InvalidRequestError(
                f"group {self.name!r} is made of groups {names}: it has no one end link for {what}; "
                f"plan it to joint values, or ask {what} of {' or '.join(names)}"
            )

    def end_frames(self, q: np.ndarray) -> list[np.ndarray]:
        """Base->end-link transform(s) of configuration(s) q, one entry per end link (a group of
        groups has one per member)."""
        return self.chain.fk_frames(q)[self.chain.dof :]

    def _vector(self, values, size: int, key: str, default: np.ndarray) -> np.ndarray:
        if values is None:
            return default
        arr = np.asarray(values, dtype=float)
        if arr.shape != (size,) or not np.all(np.isfinite(arr)):
            raise ConfigError(f"group {self.name!r}: {key} needs {size} finite values, got {list(values)}")
        return arr

    @property
    def dof(self) -> int:
        """Number of joints of the group."""
        return self.chain.dof

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Base->end-link transform(s) of configuration(s) q."""
        self._single("FK")
        return self.chain.fk(q)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian (6, dof) of the end link in the base frame."""
        self._single("a Jacobian")
        return self.chain.jacobian(q)

    def frame_transform(self, frame: str) -> np.ndarray:
        """The constant base->`frame` transform, for a frame rigidly connected to the group base
        (a leading slash is ignored: '/world' is 'world')."""
        frame = frame_name(frame)
        if not frame or frame == self.config.base_link:
            return np.eye(4)
        if frame not in self._frames:  # constant: found once (errors are raised, not cached)
            matrix = self.model.rigid_transform(self.config.base_link, frame)
            matrix.setflags(write=False)
            self._frames[frame] = matrix
        return self._frames[frame]

    def target_matrix(self, pose: Pose | np.ndarray, frame: str = "") -> np.ndarray:
        """A validated base->end-link target from a Pose (in its frame) or a 4x4 matrix (in `frame`)."""
        if isinstance(pose, Pose):
            matrix, frame = pose.matrix(), pose.frame or frame
        else:
            matrix = np.asarray(pose, dtype=float)
            if matrix.shape != (4, 4) or not np.all(np.isfinite(matrix)):
                raise InvalidPoseError(f"target must be a finite 4x4 transform, got shape {matrix.shape}")
            rot = matrix[:3, :3]
            if np.max(np.abs(rot @ rot.T - np.eye(3))) > 1e-6 or np.linalg.det(rot) < 0:
                raise InvalidPoseError("target rotation is not orthonormal")
        return self.frame_transform(frame) @ matrix

    def _sort(self, solutions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if len(solutions) == 0:
            return solutions.reshape(0, self.dof), np.zeros(0)
        costs = np.sqrt(np.sum(self.weights * (solutions - self.preferred) ** 2, axis=-1))
        order = np.argsort(costs, kind="stable")
        return solutions[order], costs[order]

    def ik(
        self,
        pose: Pose | np.ndarray,
        max_solutions: int | None = None,
        seed: np.ndarray | None = None,
        timeout: float | None = None,
        frame: str = "",
    ) -> IkResult:
        """Distinct solutions for a target pose, nearest the preferred configuration first."""
        self._single("IK")
        target = self.target_matrix(pose, frame)
        start = self.preferred if seed is None else self.chain.check_seed(seed)
        if timeout is not None and not 0 < timeout <= MAX_IK_TIMEOUT:
            raise InvalidRequestError(f"IK timeout must be in (0, {MAX_IK_TIMEOUT:g}] s, got {number(float(timeout))}")
        count = max_solutions or self.config.max_ik_solutions
        t0 = time.perf_counter()
        raw = self.solver.solve(target, start, count, self.config.ik_timeout if timeout is None else timeout)
        elapsed = time.perf_counter() - t0
        solutions, costs = self._sort(raw)
        return IkResult(solutions, costs, self.solver.name, elapsed)

    def ik_batch(
        self, poses: np.ndarray, max_solutions: int | None = None, timeout: float | None = None, frame: str = ""
    ) -> list[IkResult]:
        """IK of many base-frame targets (N, 4, 4) at once (vectorised where the solver allows)."""
        self._single("IK")
        targets = np.asarray(poses, dtype=float)
        if targets.ndim != 3 or targets.shape[1:] != (4, 4) or not np.all(np.isfinite(targets)):
            raise InvalidPoseError(f"batch targets must be finite (N, 4, 4) transforms, got shape {targets.shape}")
        targets = self.frame_transform(frame) @ targets
        count = max_solutions or self.config.max_ik_solutions
        t0 = time.perf_counter()
        raw = self.solver.solve_batch(
            targets, self.preferred, count, self.config.ik_timeout if timeout is None else timeout
        )
        per_pose = (time.perf_counter() - t0) / max(len(targets), 1)
        return [IkResult(*self._sort(sols), self.solver.name, per_pose) for sols in raw]
