"""Planners by name, in one registry: OMPL's geometric planners behind an adapter, and the
compiled ones (compiled_planners.py), all with the same interface.

A planner is made from its YAML settings (`PlannerSpec.create`) and answers a `SearchProblem`
with a function that runs one attempt (a path, or None) and one that frees what the attempts held.
Names are MoveIt's planner_id, with or without 'kConfigDefault' or 'geometric::'.
"""

from __future__ import annotations

import random
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from ..model.errors import ConfigError
from ..model.registry import Registry
from .params import PlanningParams
from .shortcut import RememberedEdges
from .validity import MotionValidator, StateValidity

#: one attempt: a path (N, dof) or None; and what frees the attempts' resources
Attempts = tuple[Callable[[], "np.ndarray | None"], Callable[[], None]]


@dataclass(frozen=True)
class SearchProblem:
    """What a planner searches: start to any goal within limits, over the plan's edge check
    (`edges` remembers its answers), with the plan's own random generator."""

    checker: StateValidity
    params: PlanningParams
    check: MotionValidator
    edges: RememberedEdges
    start: np.ndarray
    goals: np.ndarray  # (G, dof), nearest first
    limits: np.ndarray  # (2, dof)
    rng: random.Random
    weights: np.ndarray  # (dof,): of each joint's change in the search's distance (chain.distance_weights)


class Planner(Protocol):
    """A planner made from its settings."""

    #: its paths come with their waypoints reduced as `shortcut.reduce_vertices` leaves them
    #: (when the plan simplifies), so the shortcutter skips its first pass
    reduces_paths: bool

    def attempts(self, problem: SearchProblem) -> Attempts:
        """One attempt per call of the first function; the second frees what they held."""


@dataclass(frozen=True)
class PlannerSpec:
    """A registered planner: how to make it from settings, and the settings it takes."""

    create: Callable[[dict | None], Planner]
    settings: frozenset[str]


PLANNERS: Registry[PlannerSpec] = Registry("planner")


def planner_name(planner_id: str) -> str:
    """The registry name of a MoveIt-style planner id."""
    return planner_id.removeprefix("geometric::").removesuffix("kConfigDefault")


def nothing() -> None:
    """Nothing to free."""


# ---- OMPL ------------------------------------------------------------------------------------

#: planners that ask the motion validator for the last valid state of a failed edge; ours does
#: not report it, so these run with OMPL's own state-by-state motion validator
NEEDS_LAST_VALID = frozenset({"KPIECE", "BKPIECE", "LBKPIECE"})
_NOT_SETTINGS = {"problem_definition", "name"}


def _snake(setter: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", setter.removeprefix("set")).lower()


class _BatchedMotionValidator(ob.MotionValidator):
    """Edges checked as one batch of states at the configured resolution (not state by state)."""

    def __init__(self, si, check: RememberedEdges, joints: Callable) -> None:
        super().__init__(si)
        self._check, self._joints = check, joints

    def checkMotion(self, s1, s2, *last_valid) -> bool:  # noqa: N802  (OMPL's name)
        return self._check(self._joints(s1), self._joints(s2))


_OMPL_SEEDED: list[int] = []  # OMPL's generator is the process's own: seeded once, by the first seed


def _prepare_ompl(seed: int | None) -> None:
    """OMPL quiet below warnings, and its generator seeded when this is the process's first seed:
    OMPL seeds it once per process, before its first use, and its planners keep their own
    generators out of reach of the Python bindings. So OMPL planners are reproducible only in a
    process whose first plan sets random_seed (the compiled ones in every plan)."""
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    if seed is not None and not _OMPL_SEEDED:
        ou.RNG.setSeed(seed or 1)  # OMPL refuses 0 (and says so)
        _OMPL_SEEDED.append(seed)


def make_planner(planner_id: str, space_information, settings: dict | None = None):
    """An OMPL planner object for `planner_id` ('RRTConnect', 'RRTConnectkConfigDefault', ...).

    `settings` are the planner's own parameters by their MoveIt / OMPL names (`range`,
    `goal_bias`, ...), applied through the planner's setters; an unknown name is an error.
    """
    planner = _OMPL[planner_name(planner_id)](space_information)
    for key, value in (settings or {}).items():
        setter = getattr(planner, "set" + "".join(part.capitalize() for part in key.split("_")), None)
        if setter is None:
            raise ConfigError(f"planner {planner_id!r} has no parameter {key!r}")
        setter(value)
    return planner


@dataclass(frozen=True)
class OmplPlanner:
    """An OMPL geometric planner behind the common interface."""

    name: str
    settings: dict
    reduces_paths: ClassVar[bool] = False

    def attempts(self, problem: SearchProblem) -> Attempts:
        """One OMPL solve per call on a SimpleSetup of the problem. OMPL's space holds the joints
        times their distance weights, so that its Euclidean distance is the weighted one."""
        p, dof, weights = problem.params, len(problem.start), problem.weights
        limits = problem.limits * weights

        def joints(s) -> np.ndarray:
            return np.array([s[i] for i in range(dof)]) / weights

        _prepare_ompl(p.random_seed)
        space = ob.RealVectorStateSpace(dof)
        bounds = ob.RealVectorBounds(dof)
        for i in range(dof):
            bounds.setLow(i, float(limits[0, i]))
            bounds.setHigh(i, float(limits[1, i]))
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        si = ss.getSpaceInformation()
        if self.name in NEEDS_LAST_VALID:
            checker = problem.checker
            ss.setStateValidityChecker(lambda s: checker.is_valid(joints(s)))
            extent = float(np.linalg.norm(np.diff(limits, axis=0)))
            step = p.longest_valid_segment * float(np.min(weights))  # at most that in every joint
            si.setStateValidityCheckingResolution(min(1.0, step / max(extent, 1e-9)))
        else:
            # Every state OMPL keeps is the end of an edge, and edges are checked end first by the
            # motion validator; a per-state check would only repeat that work one state at a time.
            ss.setStateValidityChecker(lambda s: True)
            si.setMotionValidator(_BatchedMotionValidator(si, problem.edges, joints))
        start = space.allocState()
        for i in range(dof):
            start[i] = float(problem.start[i] * weights[i])
        ss.setStartState(start)
        goal = ob.GoalStates(si)
        for g in problem.goals:
            state = space.allocState()
            for i in range(dof):
                state[i] = float(g[i] * weights[i])
            goal.addState(state)  # OMPL keeps a copy
        goal.setThreshold(p.goal_joint_tolerance * float(np.min(weights)))  # within it in every joint
        ss.setGoal(goal)

        def attempt() -> np.ndarray | None:
            ss.clear()
            ss.setPlanner(make_planner(self.name, si, self.settings))
            if not ss.solve(p.planning_time) or not ss.haveExactSolutionPath():
                return None
            path = ss.getSolutionPath()
            return np.array([joints(path.getState(k)) for k in range(path.getStateCount())])

        return attempt, nothing


_OMPL = {
    "RRTConnect": og.RRTConnect,
    "RRT": og.RRT,
    "RRTstar": og.RRTstar,
    "InformedRRTstar": og.InformedRRTstar,
    "PRM": og.PRM,
    "PRMstar": og.PRMstar,
    "BITstar": og.BITstar,
    "KPIECE": og.KPIECE1,
    "BKPIECE": og.BKPIECE1,
    "LBKPIECE": og.LBKPIECE1,
}
for _name, _cls in _OMPL.items():
    _setters = frozenset(_snake(a) for a in dir(_cls) if a.startswith("set") and a != "setup") - _NOT_SETTINGS
    PLANNERS.register(_name)(PlannerSpec(lambda settings, n=_name: OmplPlanner(n, dict(settings or {})), _setters))
