"""Planners compiled from the C sources shipped with the package, over the kernel's edge check.

`CompiledRRTConnect` is OMPL's RRT-Connect (same algorithm, same `range` parameter) with its
loop, nearest neighbours and edge checks in C: on the MotionBenchMaker shelves one search
checks thousands of edges, and the Python and OMPL callback around each edge cost a quarter of
its time (decision 46). Its C function releases the GIL while it searches.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model import native
from ..model.errors import ConfigError, ManipulationError
from ..model.registry import Registry
from ..scene.sphere_kernel import EdgeCheck

SOURCE = Path(__file__).with_name("rrt_connect.c")
FLAGS = ["-O3", "-fPIC", "-shared", "-fno-math-errno"]
_P = ctypes.c_void_p


class PlannerError(ManipulationError):
    """A compiled planner stopped on an error (of its edge check, or out of memory)."""


class _Config(ctypes.Structure):
    _fields_ = [
        ("dof", ctypes.c_int32),
        ("lower", _P),
        ("upper", _P),
        ("range", ctypes.c_double),
        ("budget", ctypes.c_double),
        ("seed", ctypes.c_uint64),
        ("max_states", ctypes.c_int32),
    ]


_LIB: ctypes.CDLL | None = None


def _library() -> ctypes.CDLL:
    global _LIB
    if _LIB is None:
        lib = native.load(SOURCE, FLAGS)
        lib.mf_rrt_connect.restype = ctypes.c_int
        lib.mf_rrt_connect.argtypes = [ctypes.POINTER(_Config), _P, _P, _P, _P, ctypes.c_int, _P, _P]
        lib.mf_free.restype = None
        lib.mf_free.argtypes = [_P]
        _LIB = lib
    return _LIB


@dataclass
class SearchStats:
    """What one search did."""

    iterations: int = 0
    start_tree: int = 0
    goal_tree: int = 0


COMPILED_PLANNERS: Registry[type] = Registry("compiled planner")


@COMPILED_PLANNERS.register("CompiledRRTConnect")
@dataclass
class CompiledRRTConnect:
    """RRT-Connect in C; `range` as OMPL's (default: a fifth of the space's diagonal)."""

    range: float | None = None  # rad, longest edge (Euclidean in joint space)
    max_states: int = 1_000_000  # per tree: the search ends when a tree holds this many

    def __post_init__(self) -> None:
        if self.range is not None and not self.range > 0:
            raise ConfigError(f"CompiledRRTConnect: range must be > 0, got {self.range}")
        if self.max_states < 2:
            raise ConfigError(f"CompiledRRTConnect: max_states must be >= 2, got {self.max_states}")

    @classmethod
    def from_settings(cls, settings: dict | None) -> CompiledRRTConnect:
        """The planner from its YAML settings; an unknown name is an error naming it."""
        settings = dict(settings or {})
        known = {"range", "max_states"}
        unknown = set(settings) - known
        if unknown:
            raise ConfigError(
                f"planner 'CompiledRRTConnect' has no parameter(s) {sorted(unknown)} (known: {sorted(known)})"
            )
        return cls(**settings)

    def solve(
        self,
        edges: EdgeCheck,
        start: np.ndarray,
        goals: np.ndarray,
        limits: np.ndarray,
        budget: float,
        seed: int,
    ) -> tuple[np.ndarray | None, SearchStats]:
        """A path (N, dof) from start to one of goals (G, dof) within limits (2, dof), or None
        when none was found in `budget` s (or a tree filled up)."""
        start = np.ascontiguousarray(start, dtype=np.float64)
        goals = np.ascontiguousarray(goals, dtype=np.float64).reshape(-1, len(start))
        lower = np.ascontiguousarray(limits[0], dtype=np.float64)
        upper = np.ascontiguousarray(limits[1], dtype=np.float64)
        reach = self.range if self.range is not None else default_range(limits)
        config = _Config(len(start), lower.ctypes.data, upper.ctypes.data, reach, max(budget, 0.0))
        config.seed = seed & 0xFFFFFFFFFFFFFFFF
        config.max_states = min(self.max_states, 2**31 - 1)
        out = ctypes.c_void_p()
        counts = np.zeros(3, dtype=np.int64)
        lib = _library()
        n = lib.mf_rrt_connect(
            ctypes.byref(config),
            edges.function,
            edges.pointer,
            start.ctypes.data,
            goals.ctypes.data,
            len(goals),
            ctypes.byref(out),
            counts.ctypes.data,
        )
        stats = SearchStats(*(int(x) for x in counts))
        if n < 0:
            if edges.errors:
                cause = edges.errors.pop()
                raise PlannerError(f"CompiledRRTConnect: the edge check failed: {cause!r}") from cause
            raise PlannerError("CompiledRRTConnect: out of memory")
        if n == 0:
            return None, stats
        try:
            buffer = (ctypes.c_double * (n * len(start))).from_address(out.value)
            path = np.array(buffer, dtype=float).reshape(n, len(start))
        finally:
            lib.mf_free(out)
        return path, stats


def default_range(limits: np.ndarray) -> float:
    """OMPL's default RRT range: a fifth of the state space's longest extent (its diagonal)."""
    return 0.2 * math.dist(limits[0], limits[1])
