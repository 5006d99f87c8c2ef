"""The IK solver interface, its registry and automatic selection."""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from ...model.errors import ConfigError
from ...model.registry import Registry
from ..chain import KinematicChain


class IkSolver(ABC):
    """Solves base->tip poses of one chain into joint configurations within limits."""

    name = ""
    #: Lower is tried first by `select_solver("auto", ...)`.
    priority = 100

    def __init__(self, chain: KinematicChain) -> None:
        self.chain = chain

    @classmethod
    def supports(cls, chain: KinematicChain) -> bool:
        """True when this solver applies to `chain`."""
        return True

    @abstractmethod
    def solve(self, target: np.ndarray, seed: np.ndarray, max_solutions: int, timeout: float) -> np.ndarray:
        """Up to `max_solutions` distinct configurations (M, dof) within limits reaching `target` (4x4)."""

    def solve_batch(
        self, targets: np.ndarray, seed: np.ndarray, max_solutions: int, timeout: float
    ) -> list[np.ndarray]:
        """Solutions (M_i, dof) for each of N targets (N, 4, 4)."""
        return [self.solve(target, seed, max_solutions, timeout) for target in targets]


IK_SOLVERS: Registry[type[IkSolver]] = Registry("IK solver")


def _build(cls: type[IkSolver], chain: KinematicChain, params: dict[str, Any]) -> IkSolver:
    accepted = set(inspect.signature(cls.__init__).parameters) - {"self", "chain"}
    unknown = set(params) - accepted
    if unknown:
        raise ConfigError(f"IK solver {cls.name!r}: unknown parameter(s) {sorted(unknown)} (known: {sorted(accepted)})")
    return cls(chain, **params)


def select_solver(name: str, chain: KinematicChain, **params: Any) -> IkSolver:
    """The solver called `name` for `chain`; "auto" takes the first (by priority) that supports it."""
    if name != "auto":
        cls = IK_SOLVERS.get(name)
        if not cls.supports(chain):
            raise ConfigError(f"IK solver {name!r} does not apply to chain {chain.base!r} -> {chain.tip!r}")
        return _build(cls, chain, params)
    for _, cls in sorted(IK_SOLVERS, key=lambda item: item[1].priority):
        if cls.supports(chain):
            return _build(cls, chain, params)
    raise ConfigError(f"no IK solver applies to chain {chain.base!r} -> {chain.tip!r}")


def is_distinct(q: np.ndarray, solutions: list[np.ndarray], tolerance: float) -> bool:
    """True when `q` differs from every solution in `solutions` by more than `tolerance` in some joint."""
    return all(float(np.max(np.abs(q - other))) > tolerance for other in solutions)
