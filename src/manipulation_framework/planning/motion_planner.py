"""Joint-space planning with OMPL over one collision checker (one scene snapshot)."""

from __future__ import annotations

import dataclasses
import logging
import math
import random
import time
from dataclasses import dataclass, field

import numpy as np

from ..collision import path_free
from ..model.codes import Code
from ..model.errors import ConfigError, UnknownNameError
from ..model.names import capped, number
from ..runtime.native import NativeBuildError
from . import escape
from .compiled_planners import PlannerError  # and registers the compiled planners
from .params import PlanningParams
from .paths import path_length
from .planners import PLANNERS, SearchProblem, planner_name
from .result import PlanResult
from .shortcut import RememberedEdges, shorten
from .validity import Certifying, MotionValidator, StateValidity

log = logging.getLogger(__name__)
#: goals planned to at once (the nearest usable ones), and how many are checked per batch
MAX_GOALS = 64
GOAL_CHUNK = 256
#: PlanResult.planner when no search ran
START_IS_GOAL = "none (the start is a goal)"
STRAIGHT_LINE = "straight line (no search)"


def _limits_problem(chain, q: np.ndarray) -> str | None:
    """A message naming the first joint of q outside its limits, or None."""
    for name, value, lo, hi in zip(chain.joint_names, q, chain.lower, chain.upper):
        if value < lo - 1e-9 or value > hi + 1e-9:
            excess = lo - value if value < lo else value - hi
            return (
                f"joint {name!r} = {number(value)} is outside its limits [{number(lo)}, {number(hi)}] by {excess:.2e}"
            )
    return None


def _snap_to_limits(
    chain, goals: np.ndarray, tolerance: float, within: str = "goal_joint_tolerance"
) -> tuple[np.ndarray, dict[int, str]]:
    """Configurations (goals, or a start) with each joint that is past a limit by at most `tolerance`
    (the parameter `within`) moved onto that limit (as saved configurations write -3.141593 for a limit of
    -3.14159, and a driver reports a joint a hair past it), and per moved configuration what moved."""
    lower, upper = np.asarray(chain.lower, float), np.asarray(chain.upper, float)
    below = (goals < lower) & (goals >= lower - tolerance)
    above = (goals > upper) & (goals <= upper + tolerance)
    moved = below | above
    if not moved.any():
        return goals, {}
    out = np.where(below, lower, np.where(above, upper, goals))
    notes = {}
    for k in np.nonzero(moved.any(axis=1))[0].tolist():
        joints = [
            f"joint {chain.joint_names[j]!r} = {number(goals[k, j])} planned to its limit {number(out[k, j])}"
            f" ({abs(goals[k, j] - out[k, j]):.2e} past it, within {within})"
            for j in np.nonzero(moved[k])[0].tolist()
        ]
        notes[k] = "; ".join(joints)
    return out, notes


def check_planner(planner_id: str) -> str:
    """The registry name of a planner id; raises UnknownNameError naming the known planners."""
    name = planner_name(planner_id)
    if name not in PLANNERS:
        raise UnknownNameError(f"unknown planner {planner_id!r} (known: {', '.join(sorted(PLANNERS.names()))})")
    return name


class MotionPlanner:
    """Plans from a start configuration to any of several goal configurations."""

    def __init__(self, checker: StateValidity, params: PlanningParams | None = None) -> None:
        self.checker = checker
        self.chain = checker.chain
        self.params = params or PlanningParams()

    def plan(self, start: np.ndarray, goals: np.ndarray) -> PlanResult:
        """A collision-free path to the cheapest reachable goal of `goals` (G, dof), or why not."""
        t0 = time.perf_counter()
        p, chain, dof = self.params, self.chain, self.chain.dof
        start = np.asarray(start, dtype=float)
        goals = np.asarray(goals, dtype=float).reshape(-1, dof) if np.size(goals) else np.zeros((0, dof))
        if start.shape != (dof,) or not np.all(np.isfinite(start)):
            shown = "[" + ", ".join(number(v) for v in start.reshape(-1)[: dof + 1].tolist()) + "]"
            return PlanResult(Code.INVALID_ROBOT_STATE, f"start must be {dof} finite joint values, got {shown}")
        # a start a hair past a limit is planned from the limit, and said so (MoveIt's bounds error)
        moved, start_notes = _snap_to_limits(
            chain, start[None], p.start_state_max_bounds_error, "start_state_max_bounds_error"
        )
        start = moved[0]
        problem = _limits_problem(chain, start)
        if problem:
            return PlanResult(
                Code.INVALID_ROBOT_STATE,
                f"start state: {problem} (more than start_state_max_bounds_error "
                f"{p.start_state_max_bounds_error:g}: it is not moved)",
            )
        if not self.checker.is_valid(start):  # exact; naming the contacts costs a full FCL pass
            pairs = ", ".join(f"{c.a}-{c.b}" for c in self.checker.contacts(start))
            return PlanResult(Code.START_STATE_IN_COLLISION, f"start state is in collision: {pairs}")
        goals, snapped = _snap_to_limits(chain, goals, p.goal_joint_tolerance)
        usable, reasons = self._usable_goals(goals, start)
        if len(usable) == 0:
            code = Code.GOAL_IN_COLLISION if any("collision" in r for r in reasons) else Code.INVALID_GOAL_CONSTRAINTS
            return PlanResult(code, "no usable goal: " + ("; ".join(capped(reasons)) or "none given"))
        try:
            search = self._solve(start, goals[usable])
        except (UnknownNameError, ConfigError, PlannerError) as exc:
            return PlanResult(Code.FAILURE, str(exc))
        path = search.path
        if path is None:
            return PlanResult(
                Code.PLANNING_FAILED if search.time < p.planning_time * p.num_planning_attempts else Code.TIMED_OUT,
                f"{search.planner} found no path in {search.time:.3f} s",
                planning_time=search.time,
                planner=search.planner,
            )
        goal_index = int(usable[np.argmin(np.linalg.norm(goals[usable] - path[-1], axis=1))])
        path[-1] = goals[goal_index]
        note = f"; goal {goal_index}: {snapped[goal_index]}" if goal_index in snapped else ""
        if start_notes:
            note += f"; start: {start_notes[0]}"
        return PlanResult(
            Code.SUCCESS,
            f"path of {len(path)} waypoints to goal {goal_index} ({search.planner}){note}",
            path=path,
            goal_index=goal_index,
            planning_time=time.perf_counter() - t0 - search.simplify_time,
            simplify_time=search.simplify_time,
            planner=search.planner,
        )

    def _usable_goals(self, goals: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, list[str]]:
        """Indices of the goals worth planning to, nearest the start first, and why others are not.

        Goals are checked nearest first, in chunks, until MAX_GOALS are usable: a far goal
        cannot be the cheapest when that many nearer ones are free (and a goal set of thousands
        would cost more to check than to plan).
        """
        reasons: list[str] = []
        finite = np.all(np.isfinite(goals), axis=1)
        reasons += [f"goal {k} has NaN or inf" for k in np.nonzero(~finite)[0].tolist()]
        inside = np.zeros(len(goals), dtype=bool)
        inside[finite] = self.chain.within_limits(goals[finite])
        for k in np.nonzero(finite & ~inside)[0].tolist():
            reasons.append(f"goal {k}: {_limits_problem(self.chain, goals[k])}")
        order = np.nonzero(inside)[0]
        if len(order):
            distance = np.linalg.norm((goals[order] - start) * self.chain.distance_weights, axis=1)
            order = order[np.argsort(distance, kind="stable")]
        keep: list[int] = []
        colliding: list[int] = []
        for first in range(0, len(order), GOAL_CHUNK):
            chunk = order[first : first + GOAL_CHUNK]
            free = self.checker.valid_states(goals[chunk])
            keep += chunk[free].tolist()
            colliding += chunk[~free].tolist()
            if len(keep) >= MAX_GOALS:
                break
        for k in colliding[:3]:  # naming the contacts costs a full FCL pass: a few are enough
            pairs = ", ".join(f"{c.a}-{c.b}" for c in self.checker.contacts(goals[k]))
            reasons.append(f"goal {k} is in collision: {pairs}")
        if len(colliding) > 3:
            reasons.append(f"{len(colliding) - 3} more goals in collision")
        return np.array(keep[:MAX_GOALS], dtype=int), reasons

    def _limits(self, start: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """The planning bounds (2, dof): the joint limits, and a turn around the start and the
        goals for continuous joints."""
        limits = np.stack([self.chain.lower, self.chain.upper]).astype(float)
        for i in np.nonzero(~np.isfinite(limits[0] - limits[1]))[0]:
            limits[0, i] = min(start[i], goals[:, i].min()) - math.pi
            limits[1, i] = max(start[i], goals[:, i].max()) + math.pi
        return limits

    def _solve(self, start: np.ndarray, goals: np.ndarray) -> _Search:
        """The shortest path over the attempts (simplified when asked), the times spent, and who found it."""
        p = self.params
        rng = random.Random(p.random_seed)  # this plan's own: random_seed makes it reproducible
        name = check_planner(p.planner_id)
        planner = PLANNERS.get(name).create(p.planner_settings)
        t0 = time.perf_counter()
        # trivial: the start already is a goal
        near = np.max(np.abs(goals - start), axis=1) <= p.goal_joint_tolerance
        if np.any(near):
            return _Search(np.stack([start, goals[int(np.argmax(near))]]), time.perf_counter() - t0, 0.0, START_IS_GOAL)
        # one edge check for the plan, and one memory of its answers for the planner, the shortcuts
        # (on the kernel's triage, decision 117) and the final check: the path's edges were all
        # checked on the way
        check = self.checker.edge_check(p.longest_valid_segment, p.near_contact_refinement)
        try:
            return self._search(check, RememberedEdges(check, check.triage), planner, start, goals, rng, t0)
        finally:
            check.close()

    def _search(
        self,
        check: MotionValidator,
        edges: RememberedEdges,
        planner,
        start: np.ndarray,
        goals: np.ndarray,
        rng: random.Random,
        t0: float,
    ) -> _Search:
        p = self.params
        simplify_time = 0.0
        # direct: no path is shorter than the straight line to the nearest goal, so when that
        # line is free it is the answer (goals come nearest first)
        if edges(start, goals[0]):
            return _Search(np.stack([start, goals[0]]), time.perf_counter() - t0, 0.0, STRAIGHT_LINE)
        limits, weights = self._limits(start, goals), self.chain.distance_weights
        ends = self._ends(check, edges, start, goals, limits, rng)
        if ends.time > 0.0:  # the escapes' time is the search's budget's
            p = dataclasses.replace(p, planning_time=max(p.planning_time - ends.time, 1e-3))
        problem = SearchProblem(self.checker, p, check, edges, ends.start, ends.goals, limits, rng, weights)
        planner_id = p.planner_id
        try:
            search, done = planner.attempts(problem)
        except NativeBuildError:  # no compiled engine here (logged where found): its OMPL twin instead
            planner_id = planner.fallback
            if p.planner_id not in _FALLBACK_WARNED:
                _FALLBACK_WARNED.add(p.planner_id)
                log.warning(
                    "%s needs the compiled engine, unavailable here: planning with OMPL's %s instead",
                    p.planner_id,
                    planner_id,
                )
            planner = PLANNERS.get(planner_id).create(planner.fallback_settings())
            search, done = planner.attempts(problem)
        best = None
        try:
            for _ in range(p.num_planning_attempts):
                states = search()
                if states is None:
                    continue
                states = ends.joined(states)
                if p.simplify:
                    t_s = time.perf_counter()
                    seed = rng.getrandbits(64)
                    states = shorten(states, edges, p.simplify_time, seed, weights, planner.reduces_paths)
                    simplify_time += time.perf_counter() - t_s
                # the returned path must pass the edge check itself, whatever the planner did
                if not path_free(edges, states):
                    log.warning("%s returned a path that fails the edge check; attempt dropped", planner_id)
                    continue
                if best is None or path_length(states, weights) < path_length(best, weights):
                    best = states
        finally:
            done()
        return _Search(best, time.perf_counter() - t0, simplify_time, planner_id)

    def _ends(
        self,
        check: MotionValidator,
        edges: RememberedEdges,
        start: np.ndarray,
        goals: np.ndarray,
        limits: np.ndarray,
        rng: random.Random,
    ) -> _Ends:
        """The search's start and goals: the plan's, but for those no edge of the kernel's leaves
        (escape.py), each replaced by a state near it joined to it by an edge FCL certifies (an
        endpoint with no such state found is kept: the search may reach another goal)."""
        ends = _Ends(start, goals)
        if not isinstance(self.checker, Certifying):  # its edges certify by its own answers: none is stuck
            return ends
        blocked = escape.stuck(self.checker, np.vstack([start[None], goals]))
        if not blocked.any():
            return ends
        t0 = time.perf_counter()
        deadline = t0 + escape.TIME_SHARE * self.params.planning_time
        exact = self.checker.exact_edge_check(check.resolution, check.refine)
        weights = self.chain.distance_weights
        goals = goals.copy()
        for k in np.nonzero(blocked)[0].tolist():
            q = start if k == 0 else goals[k - 1].copy()  # not a view: its row is replaced below
            left = escape.escape(self.checker, q, limits, weights, rng, exact, deadline)
            if left is None:
                log.info("no certified edge found out of the %s %s", "start" if k == 0 else "goal", q.tolist())
                continue
            edges.cover(q, left)  # certified, by FCL's distances
            if k == 0:
                ends.start, ends.before = left, start
            else:
                goals[k - 1] = left
                ends.after.append((left, q))
        ends.goals, ends.time = goals, time.perf_counter() - t0
        return ends


@dataclass
class _Ends:
    """A search's start and goals, and the certified edges that join them to the plan's own."""

    start: np.ndarray
    goals: np.ndarray
    before: np.ndarray | None = None  # the plan's start, when the search starts from a state near it
    after: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)  # (search's goal, plan's goal)
    time: float = 0.0  # s spent finding them

    def joined(self, path: np.ndarray) -> np.ndarray:
        """A path of the search's, from the plan's start to the plan's goal."""
        if self.before is not None:
            path = np.vstack([self.before[None], path])
        for left, goal in self.after:
            if np.array_equal(path[-1], left):
                return np.vstack([path, goal[None]])
        return path


@dataclass(frozen=True)
class _Search:
    """What `_solve` found: the path (None: none), the time it took, its shortcutting part, who found it."""

    path: np.ndarray | None
    time: float
    simplify_time: float
    planner: str


_FALLBACK_WARNED: set[str] = set()  # compiled planners already reported as unavailable (warn once)
