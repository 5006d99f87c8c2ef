"""Planners compiled from the C sources shipped with the package, over the kernel's edge check.

`CompiledRRTConnect` is OMPL's RRT-Connect (same `range` parameter) with its loop, nearest
neighbours and edge checks in C: on the MotionBenchMaker shelves one search checks thousands of
edges, and the Python and OMPL callback around each edge cost a quarter of its time (decision
46). Its C function releases the GIL while it searches. Unlike OMPL's, the smaller tree grows
next (`balance`, decision 104): a goal boxed in (a cage) keeps growing its tree instead of
waiting while the start's fills the free space. A state whose extension was trapped takes only
samples within its dynamic domain (Yershova et al. 2005; `dd_radius`, decision 110): the far
samples a boxed-in tree's walls block cost a nearest-neighbour scan, not an edge check. The
search is lazy (`lazy`, decision 112): its trees grow over edges the kernel's screen passes (the
end and every eighth sample), and only the edges of a path found get the whole certified check;
when the plan simplifies, the path comes back with its waypoints reduced, and only the edges it
keeps get that check (decision 116).

Without a `random_seed`, a plan races one search per core this process may use (`searches`),
each single-threaded over its own edge check, and keeps the first path found (decision 104):
on UR5 `cage` that halves the p95, where the kernel's threads inside each edge's rounds gain
1.2x. Racers start only while some core runs no search of this process (`SLOTS`): plans made
concurrently (the plan service's clients) do not multiply the threads. A seeded plan runs one
search (over the plan's own check), so that it is reproducible.

Without the compiled engine (no C compiler, a failed build: `prepare_native` says which) the
collision checker has no compiled edge check, and a compiled planner is replaced by the OMPL
planner it reimplements (`fallback`, `fallback_settings`); motion_planner.py does that.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import math
import threading
from dataclasses import dataclass, fields
from pathlib import Path
from typing import ClassVar

import numpy as np

from ..collision import sphere_kernel
from ..collision.compiled_edges import CompiledEdges
from ..model.errors import ConfigError, ManipulationError
from ..runtime import native
from ..runtime.forked import free_cores
from ..runtime.native import NativeStatus
from . import reachability
from .planners import PLANNERS, Attempts, PlannerSpec, SearchProblem

log = logging.getLogger(__name__)
SOURCE = Path(__file__).with_name("rrt_connect.c")
FLAGS = [*native.HOST_TUNED, "-O3", "-fPIC", "-shared", "-fno-math-errno"]
#: the interface version of rrt_connect.c these bindings are written for (its mf_abi_version())
ABI_VERSION = 7
_P = ctypes.c_void_p


#: rad: CompiledRRTConnect's default range (decision 110; 0.6 before dynamic domains, decision 46)
DEFAULT_RANGE = 0.9


class PlannerError(ManipulationError):
    """A compiled planner stopped on an error (of its edge check, or out of memory)."""


class _Config(ctypes.Structure):
    _fields_ = [
        ("dof", ctypes.c_int32),
        ("lower", _P),
        ("upper", _P),
        ("weight", _P),
        ("range", ctypes.c_double),
        ("budget", ctypes.c_double),
        ("seed", ctypes.c_uint64),
        ("max_states", ctypes.c_int32),
        ("balance", ctypes.c_int32),
        ("stop", _P),
        ("dd_radius", ctypes.c_double),
        ("dd_alpha", ctypes.c_double),
        ("dd_min_radius", ctypes.c_double),
        ("reduce", ctypes.c_int32),
    ]


#: the ctypes mirrors of rrt_connect.c's structs, in the order of its mf_struct_sizes()
STRUCTS = (_Config,)
_LIB: ctypes.CDLL | None = None


def _library() -> ctypes.CDLL:
    global _LIB
    if _LIB is None:
        lib = native.load(SOURCE, FLAGS, ABI_VERSION, STRUCTS)
        lib.mf_rrt_connect.restype = ctypes.c_int
        lib.mf_rrt_connect.argtypes = [ctypes.POINTER(_Config), _P, _P, _P, _P, _P, ctypes.c_int, _P, _P]
        lib.mf_free.restype = None
        lib.mf_free.argtypes = [_P]
        _LIB = lib
    return _LIB


def prepare_native() -> NativeStatus:
    """Builds or loads the compiled collision kernel, planner and timing passes now (call once at
    start), and says in one line whether planning can use them; never raises (failures are logged
    where found)."""
    kernel = sphere_kernel.status()
    with contextlib.suppress(native.NativeBuildError):  # reported by the status below
        _library()
    planner = native.status(SOURCE, FLAGS, ABI_VERSION, STRUCTS)
    timing = reachability.status()
    parts = (kernel, planner, timing)
    if all(s.available for s in parts):
        status = NativeStatus(True, "compiled engine ready (" + "; ".join(s.message for s in parts) + ")")
        log.info("%s", status.message)
        return status
    causes = "; ".join(dict.fromkeys(s.message for s in parts if not s.available))
    effects = []
    if not kernel.available:
        effects.append("collision checks use exact FCL only (slower)")
    if not (kernel.available and planner.available):
        effects.append("CompiledRRTConnect falls back to OMPL's RRTConnect")
    if not timing.available:
        effects.append("TOPP-RA runs toppra's own passes (slower)")
    return NativeStatus(False, f"compiled engine unavailable ({causes}): " + " and ".join(effects))


class SearchSlots:
    """The compiled searches running in this process, so that racing plans do not outnumber the
    cores: a plan adds racers only while some core runs no search (decision 104)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.running = 0

    def claim(self, wanted: int, cores: int) -> int:
        """Counts one search of the caller's and up to `wanted` racers beside it, as many as leave no
        more searches running than `cores`; returns how many racers it may start."""
        with self._lock:
            racers = max(0, min(wanted, cores - self.running - 1))
            self.running += 1 + racers
            return racers

    def release(self, racers: int) -> None:
        """The caller's search and its `racers` have ended."""
        with self._lock:
            self.running -= 1 + racers


#: every compiled search of this process
SLOTS = SearchSlots()


@dataclass
class SearchStats:
    """What one search did."""

    iterations: int = 0
    start_tree: int = 0
    goal_tree: int = 0
    lazy_checks: int = 0  # whole edge checks a lazy search deferred to its paths' edges
    lazy_failures: int = 0  # of those, edges cut from their tree (with the states below them)


@dataclass
class CompiledRRTConnect:
    """RRT-Connect in C; `range` as OMPL's (None: OMPL's default, a fifth of the space's diagonal)."""

    # rad, longest edge (Euclidean in joint space, prismatic joints weighted): measured best on
    # the MotionBenchMaker shelves (decision 46); OMPL's fifth of the diagonal is ~6 rad on an
    # arm with +-2 pi joints
    range: float | None = DEFAULT_RANGE
    max_states: int = 1_000_000  # per tree: the search ends when a tree holds this many
    #: the smaller tree grows next (decision 104); False: the trees take turns, as OMPL's
    balance: bool = True
    #: searches racing in threads (None: one per core this process may use; a seeded plan runs one)
    searches: int | None = None
    #: rad: dynamic domains' first radius (0: off), their adaptive step and their least radius
    dd_radius: float = 3.0
    dd_alpha: float = 1e-4
    dd_min_radius: float = 1.0
    #: the trees grow over edges screened at their end and every eighth sample, and only a path's
    #: edges get the whole (certified) check (decision 112); False: every edge whole, at once
    lazy: bool = True
    #: the OMPL planner that plans instead when the compiled engine is unavailable
    fallback: ClassVar[str] = "RRTConnect"
    #: a plan that simplifies gets its path reduced in C, where only the kept edges get the whole
    #: check (decision 116)
    reduces_paths: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if self.range is not None and not self.range > 0:
            raise ConfigError(f"CompiledRRTConnect: range must be > 0, got {self.range}")
        if self.max_states < 2:
            raise ConfigError(f"CompiledRRTConnect: max_states must be >= 2, got {self.max_states}")
        if self.searches is not None and not (isinstance(self.searches, int) and self.searches >= 1):
            raise ConfigError(f"CompiledRRTConnect: searches must be an integer >= 1, got {self.searches!r}")
        if not self.dd_radius >= 0:
            raise ConfigError(f"CompiledRRTConnect: dd_radius must be >= 0 (0: off), got {self.dd_radius}")
        if not 0 <= self.dd_alpha < 1:
            raise ConfigError(f"CompiledRRTConnect: dd_alpha must be in [0, 1), got {self.dd_alpha}")
        if self.dd_radius > 0 and not 0 < self.dd_min_radius <= self.dd_radius:
            raise ConfigError(
                f"CompiledRRTConnect: dd_min_radius must be in (0, dd_radius = {self.dd_radius}], "
                f"got {self.dd_min_radius}"
            )

    @classmethod
    def from_settings(cls, settings: dict | None) -> CompiledRRTConnect:
        """The planner from its YAML settings; an unknown name is an error naming it."""
        settings = dict(settings or {})
        known = {f.name for f in fields(cls)}
        unknown = set(settings) - known
        if unknown:
            raise ConfigError(
                f"planner 'CompiledRRTConnect' has no parameter(s) {sorted(unknown)} (known: {sorted(known)})"
            )
        return cls(**settings)

    def attempts(self, problem: SearchProblem) -> Attempts:
        """One search per call (its path or None) over the plan's compiled edge check, or a race of
        searches over single-threaded checks of their own while cores run no other search
        (`SLOTS`), and what frees those checks. NativeBuildError when the compiled engine is
        unavailable here."""
        _library()
        p = problem.params
        plans_check = problem.check.compiled
        wanted = 0 if p.random_seed is not None else (self.searches or free_cores()) - 1
        own: list = []  # the racers' single-threaded edge checks, made when first needed

        def attempt() -> np.ndarray | None:
            args = (problem.start, problem.goals, problem.limits, p.planning_time)
            racers = SLOTS.claim(wanted, free_cores())  # fewer when other plans search
            try:
                seeds = [problem.rng.getrandbits(64) for _ in range(1 + racers)]
                if racers == 0:  # alone: the plan's own check, its rounds on all cores
                    path, stats = self.solve(plans_check, *args, seeds[0], problem.weights, reduce=p.simplify)
                else:
                    while len(own) < 1 + racers:
                        own.append(
                            problem.checker.edge_check(p.longest_valid_segment, p.near_contact_refinement, False)
                        )
                    checks = [c.compiled for c in own[: 1 + racers]]
                    path, stats = self.race(checks, *args, seeds, problem.weights, p.simplify)
            finally:
                SLOTS.release(racers)
            log.debug("%s: %s", p.planner_id, stats)
            if path is not None:
                for a, b in zip(path[:-1], path[1:]):
                    problem.edges.cover(a, b)  # checked by an edge check of the plan's resolution, in C
            return path

        def done() -> None:
            for c in own:
                c.close()

        return attempt, done

    def fallback_settings(self) -> dict:
        """The settings of the `fallback` planner: the same range (OMPL's default is ours)."""
        return {} if self.range is None else {"range": self.range}

    def solve(
        self,
        edges: CompiledEdges,
        start: np.ndarray,
        goals: np.ndarray,
        limits: np.ndarray,
        budget: float,
        seed: int,
        weights: np.ndarray | None = None,
        stop: np.ndarray | None = None,
        reduce: bool = False,
    ) -> tuple[np.ndarray | None, SearchStats]:
        """A path (N, dof) from start to one of goals (G, dof) within limits (2, dof), or None
        when none was found in `budget` s (or a tree filled up, or `stop`, an int32 flag, was
        raised: the search raises it when it ends on a path or an error); distances weigh each
        joint's change by `weights` (None: all 1). With `reduce` the path's waypoints are reduced
        (`shortcut.reduce_vertices`) and only its kept edges checked whole, not every edge found."""
        start = np.ascontiguousarray(start, dtype=np.float64)
        goals = np.ascontiguousarray(goals, dtype=np.float64).reshape(-1, len(start))
        lower = np.ascontiguousarray(limits[0], dtype=np.float64)
        upper = np.ascontiguousarray(limits[1], dtype=np.float64)
        weight = np.ascontiguousarray(np.ones(len(start)) if weights is None else weights, dtype=np.float64)
        reach = self.range if self.range is not None else default_range(limits * weight)
        config = _Config(len(start), lower.ctypes.data, upper.ctypes.data, weight.ctypes.data, reach, max(budget, 0.0))
        config.seed = seed & 0xFFFFFFFFFFFFFFFF
        config.max_states = min(self.max_states, 2**31 - 1)
        config.balance = int(bool(self.balance))
        config.stop = None if stop is None else stop.ctypes.data
        config.dd_radius, config.dd_alpha, config.dd_min_radius = self.dd_radius, self.dd_alpha, self.dd_min_radius
        config.reduce = int(reduce)
        out = ctypes.c_void_p()
        counts = np.zeros(len(fields(SearchStats)), dtype=np.int64)
        lib = _library()
        n = lib.mf_rrt_connect(
            ctypes.byref(config),
            edges.function,
            edges.screen if self.lazy else None,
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
            path = native.array_at(out.value, (n, len(start)), np.float64).copy()
        finally:
            lib.mf_free(out)
        return path, stats

    def race(
        self,
        checks: list[CompiledEdges],
        start: np.ndarray,
        goals: np.ndarray,
        limits: np.ndarray,
        budget: float,
        seeds: list[int],
        weights: np.ndarray | None = None,
        reduce: bool = False,
    ) -> tuple[np.ndarray | None, SearchStats]:
        """`solve` by one search per check (each its own seed) in threads: the first path found
        (the others stop), and the searches' stats summed."""
        stop = np.zeros(1, dtype=np.int32)
        outcomes: list[tuple[np.ndarray | None, SearchStats] | BaseException | None] = [None] * len(checks)

        def run(k: int) -> None:
            try:
                outcomes[k] = self.solve(checks[k], start, goals, limits, budget, seeds[k], weights, stop, reduce)
            except BaseException as exc:  # re-raised in the caller's thread
                outcomes[k] = exc
                stop[0] = 1

        for check in checks:  # a racer that lost ends within a state of the edge it is checking
            check.give_up_on(stop)
        threads = [threading.Thread(target=run, args=(k,), name=f"rrt_connect_{k}") for k in range(1, len(checks))]
        try:
            for t in threads:
                t.start()
            run(0)
            for t in threads:
                t.join()
        finally:
            for check in checks:
                check.give_up_on(None)
        for outcome in outcomes:
            if isinstance(outcome, BaseException):
                raise outcome
        done = [o for o in outcomes if o is not None]
        total = SearchStats(*(sum(getattr(s, f.name) for _, s in done) for f in fields(SearchStats)))
        return next((path for path, _ in done if path is not None), None), total


def default_range(limits: np.ndarray) -> float:
    """OMPL's default RRT range: a fifth of the state space's longest extent (its diagonal)."""
    return 0.2 * math.dist(limits[0], limits[1])


PLANNERS.register("CompiledRRTConnect")(
    PlannerSpec(CompiledRRTConnect.from_settings, frozenset(f.name for f in fields(CompiledRRTConnect)))
)
