"""What planning asks of a collision checker, as two small protocols (OMPL keeps the state validity
checker and the motion validator apart, and so do these): `StateValidity` answers states and makes
motion validators, `MotionValidator` answers straight joint-space edges. The collision engine's
`CollisionChecker` and `EdgeCheck` are the implementations; planners, the shortcutter and the timing
depend on these protocols only."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np

from ..robot.chain import KinematicChain


@runtime_checkable
class MotionValidator(Protocol):
    """A straight joint-space edge check at one resolution and refinement, certified between its
    samples; `compiled` is its C context for compiled planners (NativeBuildError without one)."""

    resolution: float
    refine: int

    def __call__(self, a: np.ndarray, b: np.ndarray) -> bool: ...

    def path(self, states: np.ndarray) -> bool: ...

    def steps(self, a: np.ndarray, b: np.ndarray) -> int: ...

    @property
    def triage(self) -> Callable[[np.ndarray, np.ndarray], int] | None: ...

    @property
    def compiled(self): ...

    def close(self) -> None: ...


class Named(Protocol):
    """A pair of bodies in contact, named."""

    a: str
    b: str


@runtime_checkable
class StateValidity(Protocol):
    """States of one move group's chain in one world: which are free, which bodies touch, and the
    group's motion validators."""

    @property
    def chain(self) -> KinematicChain: ...

    def valid_states(self, states: np.ndarray, stop_at_first: bool = False) -> np.ndarray: ...

    def is_valid(self, q: np.ndarray) -> bool: ...

    def contacts(self, q: np.ndarray) -> list[Named]: ...

    def edge_check(self, resolution: float, refine: int = ..., parallel: bool = True) -> MotionValidator: ...


@runtime_checkable
class Certifying(StateValidity, Protocol):
    """A StateValidity whose motion validators certify samples by a pre-check's bounds (the engine's
    kernel), so that a free state may lie where no certified edge leaves it (`escape.py`): it says
    which states it certifies clear, and gives an edge check by exact distances alone."""

    @property
    def uses_kernel(self) -> bool: ...

    def clear_of(self, states: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]: ...

    def exact_edge_check(self, resolution: float, refine: int = ...) -> MotionValidator: ...
