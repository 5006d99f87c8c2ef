"""Numeric IK over KDL: Levenberg-Marquardt from the seed, then from nearby table seeds, then random."""

from __future__ import annotations

import time

import numpy as np
import PyKDL as kdl

from ..chain import KinematicChain
from ..kdl import frame_from_matrix, jnt_array, to_kdl_chain, to_numpy
from .base import IK_SOLVERS, IkSolver, is_distinct


class SeedTable:
    """Random in-limit configurations with their tip poses, searched for the pose nearest a target."""

    def __init__(self, chain: KinematicChain, size: int, rotation_weight: float, rng: np.random.Generator) -> None:
        self.configurations = chain.random_configurations(size, rng)
        poses = chain.fk(self.configurations)
        w2 = rotation_weight * rotation_weight
        # |p - p_i|^2 + w^2 |R - R_i|_F^2 = const_i - 2 feature_i . [p, w^2 R] + terms equal for all i
        self._features = np.concatenate([poses[:, :3, 3], poses[:, :3, :3].reshape(size, 9)], axis=1)
        self._weights = np.concatenate([np.ones(3), np.full(9, w2)])
        self._const = np.sum(poses[:, :3, 3] ** 2, axis=1)

    def nearest(self, target: np.ndarray, count: int) -> np.ndarray:
        """The `count` configurations whose poses are nearest `target`, nearest first."""
        x = np.concatenate([target[:3, 3], target[:3, :3].ravel()]) * self._weights
        cost = self._const - 2.0 * (self._features @ x)
        count = min(count, len(cost))
        best = np.argpartition(cost, count - 1)[:count]
        return self.configurations[best[np.argsort(cost[best])]]


@IK_SOLVERS.register
class KdlNumericSolver(IkSolver):
    """KDL's LMA solver from the seed, then from table seeds near the target, then random seeds.

    KDL's LMA ignores joint limits; revolute results are moved by whole turns into the limits
    and discarded when no turn fits, which is what the further starts are for. Parameters:
    tolerance (largest position error in m and rotation error in rad), max_iterations per
    attempt, distinct_tolerance (rad or m), seed_table_size (0: none), table_seeds (starts
    taken from the table per solve), rotation_weight (m per unit of rotation distance in the
    table search), random_seed.
    """

    name = "kdl_numeric"
    priority = 100

    def __init__(
        self,
        chain: KinematicChain,
        tolerance: float = 1e-5,
        max_iterations: int = 50,
        distinct_tolerance: float = 1e-3,
        seed_table_size: int = 2048,
        table_seeds: int = 16,
        rotation_weight: float = 0.3,
        random_seed: int = 0,
    ) -> None:
        super().__init__(chain)
        self._kdl_chain = to_kdl_chain(chain)
        # KDL weighs the rotation error 0.01 against the position error; its norm test then
        # bounds rotation by 100 * eps, so eps = tolerance / 100 bounds both. (The constructor
        # taking explicit weights crashes under numpy 2 with Debian's pybind11 build.)
        self._lma = kdl.ChainIkSolverPos_LMA(self._kdl_chain, tolerance / 100.0, max_iterations, 1e-15)
        self._distinct = distinct_tolerance
        self._rng = np.random.default_rng(random_seed)
        self._table = SeedTable(chain, seed_table_size, rotation_weight, self._rng) if seed_table_size > 0 else None
        self._table_seeds = table_seeds
        self._q_out = kdl.JntArray(chain.dof)

    def _starts(self, target: np.ndarray, seed: np.ndarray):
        yield seed
        if self._table is not None:
            yield from self._table.nearest(target, self._table_seeds)
        while True:
            yield self.chain.random_configurations(1, self._rng)[0]

    def solve(self, target: np.ndarray, seed: np.ndarray, max_solutions: int, timeout: float) -> np.ndarray:
        """Solutions from successive starts until `max_solutions` are found or `timeout` (s) passes."""
        goal = frame_from_matrix(target)
        deadline = time.perf_counter() + timeout
        found: list[np.ndarray] = []
        for start in self._starts(target, np.asarray(seed, dtype=float)):
            if self._lma.CartToJnt(jnt_array(start), goal, self._q_out) >= 0:
                q = self.chain.nearest_within_limits(to_numpy(self._q_out), start)
                if q is not None and is_distinct(q, found, self._distinct):
                    found.append(q)
                    if len(found) >= max_solutions:
                        break
            if time.perf_counter() >= deadline:
                break
        return np.array(found).reshape(-1, self.chain.dof)
