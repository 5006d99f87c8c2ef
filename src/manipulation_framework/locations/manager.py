"""The Locations Manager (first paper, section II-B1): locations with cached IK, plan to the best one.

Locations are resolved to the planning frame and solved for every move group when added;
a plan goes to all IK solutions of all candidate locations at once, on one scene snapshot,
and reports which location (and which of its solutions) it reached.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np

from ..model.codes import Code
from ..model.errors import (
    DuplicateNameError,
    InvalidRequestError,
    UnknownGroupError,
    UnknownNameError,
    UnreachableError,
)
from ..model.names import capped, check_name, check_names, listed, shown
from ..model.world_model import Location, Phase
from ..planning.context import PlanningContext, group_params
from ..planning.params import PlanningParams
from ..planning.paths import path_length
from ..planning.result import PlanResult
from ..robot.move_group import MoveGroup
from ..scene.planning_scene import PlanningScene
from .transforms import SceneFrames, TransformProvider

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class LocationIk:
    """IK of one location for one group: row k of approach and leave is found from row k of pose."""

    joint_names: tuple[str, ...]
    pose: np.ndarray  # (K, dof), nearest the preferred configuration first
    approach: np.ndarray
    leave: np.ndarray
    costs: np.ndarray  # weighted distance of each pose solution to the preferred configuration

    def phase(self, phase: Phase) -> np.ndarray:
        """The solutions of one phase, (K, dof)."""
        return {Phase.APPROACH: self.approach, Phase.POSE: self.pose, Phase.LEAVE: self.leave}[phase]


@dataclass(frozen=True)
class StoredLocation:
    """A location as added, its three poses in the planning frame, and its IK per group."""

    location: Location
    targets: Mapping[Phase, np.ndarray]
    ik: Mapping[str, LocationIk]


@dataclass(frozen=True)
class LocationPlan:
    """A plan to one of several locations: which one was reached, with which solution, at what cost."""

    result: PlanResult
    location: str = ""
    solution: int = -1
    cost: float = float("nan")  # joint-space length of the path (rad)
    total_time: float = 0.0

    def __bool__(self) -> bool:
        return bool(self.result)

    @property
    def code(self) -> Code:
        """The result code of the plan."""
        return self.result.code

    @property
    def message(self) -> str:
        """What happened, for people."""
        return self.result.message


class LocationsManager:
    """Locations of one or more move groups over one shared planning scene; thread-safe."""

    def __init__(
        self,
        scene: PlanningScene,
        groups: Mapping[str, MoveGroup],
        params: PlanningParams | None = None,
        transforms: TransformProvider | None = None,
        max_pair_jump: float = 1.0,
    ) -> None:
        if not groups:
            raise ValueError("a Locations Manager needs at least one move group")
        self.scene = scene
        self.groups = dict(groups)
        self.params = params or PlanningParams()
        self.transforms = transforms or SceneFrames(scene)
        self.max_pair_jump = (
            max_pair_jump  # rad: an approach/leave solution farther from its pose solution is not paired
        )
        self._contexts = {
            name: PlanningContext(scene, group, group_params(self.params, group)) for name, group in self.groups.items()
        }
        self._locations: Mapping[str, StoredLocation] = MappingProxyType({})
        self._lock = threading.Lock()

    # ---- reading -------------------------------------------------------------------------
    def names(self) -> list[str]:
        """Names of the stored locations, sorted."""
        return sorted(self._locations)

    def get(self, name: str) -> StoredLocation:
        """The stored location `name`; raises UnknownNameError."""
        try:
            return self._locations[name]
        except (KeyError, TypeError):
            check_name(name, "location name")
            raise UnknownNameError(f"no location {shown(name)} ({len(self._locations)} locations stored)") from None

    def ik(self, name: str, group: str) -> LocationIk:
        """The cached IK of location `name` for `group`."""
        self.group(group)
        stored = self.get(name)
        if group not in stored.ik:
            raise UnknownNameError(
                f"location {shown(name)} was not solved for group {shown(group)} (solved: {listed(sorted(stored.ik))})"
            )
        return stored.ik[group]

    def group(self, name: str) -> MoveGroup:
        """The move group `name`; raises UnknownGroupError."""
        try:
            return self.groups[name]
        except (KeyError, TypeError):
            check_name(name, "group name")
            raise UnknownGroupError(
                f"unknown move group {shown(name)} (managed: {listed(sorted(self.groups))})"
            ) from None

    def warm_up(self) -> float:
        """Builds (or loads) every group's collision checker for the current scene, its FCL meshes
        included; returns the seconds."""
        t0 = time.perf_counter()
        for name in sorted(self.groups):
            self.context(name).checker().warm()  # tables and meshes made now: the first plan does not wait
        return time.perf_counter() - t0

    def context(self, group: str) -> PlanningContext:
        """The planning context of `group` (on the shared scene, with the manager's parameters)."""
        self.group(group)
        return self._contexts[group]

    # ---- adding and removing ---------------------------------------------------------------
    def add_locations(
        self, locations: Sequence[Location], groups: Iterable[str] | None = None, skip_unreachable: bool = False
    ) -> list[str]:
        """Resolve, solve and store all `locations`, or none of them (the error names the one that failed).
        With `skip_unreachable`, a location is kept for the groups that reach it (logged when some do not)
        and left out when none does (the names returned are those stored)."""
        if not locations:
            raise InvalidRequestError("no locations given: nothing added")
        if groups is None:  # every group with an end link of its own (a group of groups is solved as its members)
            group_names = [name for name, group in self.groups.items() if not group.members]
        else:
            group_names = check_names(groups, "group name")
        for g in group_names:
            self.group(g)
        names = check_names([loc.name for loc in locations], "location name")
        targets = [self._targets(loc) for loc in locations]
        solved = {g: self._solve(self.groups[g], locations, targets, skip_unreachable) for g in group_names}
        stored, partial = {}, {}
        for i, (loc, t) in enumerate(zip(locations, targets)):
            reached = {g: solved[g][i] for g in group_names if solved[g][i] is not None}
            if not reached:
                continue
            stored[loc.name] = StoredLocation(loc, MappingProxyType(t), MappingProxyType(reached))
            if len(reached) < len(group_names):
                partial.setdefault(tuple(sorted(reached)), []).append(loc.name)
        for reached, kept in partial.items():  # said once per set of groups: a world model adds many
            missed = [g for g in group_names if g not in reached]
            log.warning(
                "%d location(s) kept for %s only (%s reach none of their poses): %s",
                len(kept),
                ", ".join(reached),
                ", ".join(missed),
                ", ".join(capped(kept)),
            )
        names = [n for n in names if n in stored]
        with self._lock:
            taken = [n for n in names if n in self._locations]
            if taken:
                raise DuplicateNameError(f"location {shown(taken[0])} already exists: nothing added")
            self._locations = MappingProxyType({**self._locations, **stored})
        log.info("added %d locations for groups %s", len(stored), group_names)
        return names

    def add_location(self, location: Location, groups: Iterable[str] | None = None) -> None:
        """Add one location (see add_locations)."""
        self.add_locations([location], groups)

    def remove_locations(self, names: Sequence[str]) -> None:
        """Remove all `names`, or none when one is unknown or named twice."""
        if not names:
            raise InvalidRequestError("no location names given: nothing removed")
        check_names(names, "location name")
        with self._lock:
            unknown = [n for n in names if n not in self._locations]
            if unknown:
                more = f" (and {len(unknown) - 1} more unknown)" if len(unknown) > 1 else ""
                raise UnknownNameError(f"no location {shown(unknown[0])}{more}: nothing removed")
            self._locations = MappingProxyType({k: v for k, v in self._locations.items() if k not in set(names)})

    def _targets(self, location: Location) -> dict[Phase, np.ndarray]:
        """The location's three poses in the planning frame."""
        matrices = location.matrices()
        frame = self.transforms.transform(self.scene.frame, location.frame)
        return {phase: frame @ m for phase, m in matrices.items()}

    def _solve(
        self, group: MoveGroup, locations: Sequence[Location], targets: list[dict], skip: bool = False
    ) -> list[LocationIk | None]:
        """IK of every location's pose, approach and leave for `group`, index-paired; raises UnreachableError
        (with `skip`, an unreachable location's entry is None)."""
        planning2base = self.scene.planning2base(group.config.base_link)
        phases = (Phase.POSE, Phase.APPROACH, Phase.LEAVE)
        stacked = np.array([planning2base @ t[p] for t in targets for p in phases])
        results = group.ik_batch(stacked)
        out = []
        for i, loc in enumerate(locations):
            pose, approach, leave = results[3 * i : 3 * i + 3]
            if not pose and skip:
                out.append(None)
                continue
            if not pose:
                raise UnreachableError(
                    f"location {shown(loc.name)}: no IK solution of its pose for group {group.name!r}: nothing added"
                )
            rows = []
            for k, q in enumerate(pose.solutions):
                a = self._paired(group, approach.solutions, q, stacked[3 * i + 1])
                b = self._paired(group, leave.solutions, q, stacked[3 * i + 2])
                if a is not None and b is not None:
                    rows.append((q, a, b, pose.costs[k]))
            if not rows and skip:
                out.append(None)
                continue
            if not rows:
                missing = "approach" if not approach else "leave"
                raise UnreachableError(
                    f"location {shown(loc.name)}: no {missing} solution pairs with a pose solution for group "
                    f"{group.name!r}: nothing added"
                )
            q, a, b, c = (np.array(x) for x in zip(*rows))
            for arr in (q, a, b, c):
                arr.setflags(write=False)
            out.append(LocationIk(tuple(group.joint_names), q, a, b, c))
        return out

    def _paired(self, group: MoveGroup, solutions: np.ndarray, seed: np.ndarray, target: np.ndarray):
        """The solution on the same branch as `seed`: the nearest one, else a seeded IK call."""
        if len(solutions):
            nearest = solutions[np.argmin(np.max(np.abs(solutions - seed), axis=1))]
            if np.max(np.abs(nearest - seed)) <= self.max_pair_jump:
                return nearest
        seeded = group.ik(target, max_solutions=1, seed=seed)
        if seeded and np.max(np.abs(seeded.solutions[0] - seed)) <= self.max_pair_jump:
            return seeded.solutions[0]
        return None

    # ---- planning --------------------------------------------------------------------------
    def plan_to(
        self,
        group: str,
        names: Sequence[str],
        phase: Phase | str = Phase.POSE,
        start: np.ndarray | None = None,
        cartesian: bool = False,
        solution: int | None = None,
        exclude: Collection[tuple[str, int]] = (),
    ) -> LocationPlan:
        """A trajectory to the cheapest reachable of the candidate locations' `phase` poses.

        The scene is read once (a snapshot); candidate goals in collision there are dropped and
        the planner goes to all remaining IK solutions at once. With `cartesian`, the end link
        moves on a straight line instead (approach -> pose, pose -> leave). `solution` keeps
        only that solution index of each candidate (the one an approach reached, for example);
        `exclude` drops (location, solution) goals (ones found unusable).
        """
        t0 = time.perf_counter()
        move_group = self.group(group)
        phase = Phase.parse(phase)
        if not names:
            raise InvalidRequestError("plan_to needs at least one candidate location")
        stored = [self.get(n) for n in check_names(names, "location name")]
        solved = [s for s in stored if group in s.ik]  # candidates another arm reaches are not this one's
        if not solved:
            what = f"location {shown(stored[0].location.name)} was not" if len(stored) == 1 else "no candidate was"
            raise UnreachableError(f"{what} solved for group {shown(group)}: it reaches none of the poses")
        stored = solved
        context = self._contexts[group]
        if cartesian:
            return self._plan_cartesian(context, move_group, stored, phase, start, solution, t0)
        goals, owners = [], []
        for s in stored:
            sols = s.ik[group].phase(phase)
            indices = range(len(sols)) if solution is None else [solution] if solution < len(sols) else []
            for k in indices:
                if (s.location.name, k) in exclude:
                    continue
                goals.append(sols[k])
                owners.append((s.location.name, k))
        if not goals:
            return LocationPlan(
                PlanResult(Code.INVALID_GOAL_CONSTRAINTS, f"no IK solution with index {solution} at {listed(names)}")
            )
        result = context.plan_to_joints(np.array(goals), start)
        if not result:
            return LocationPlan(result, total_time=time.perf_counter() - t0)
        name, k = owners[result.goal_index]
        return LocationPlan(result, name, k, result.length, time.perf_counter() - t0)

    def _plan_cartesian(self, context, group, stored, phase, start, solution, t0) -> LocationPlan:
        begin = context.current_configuration() if start is None else np.asarray(start, dtype=float)
        planning2base = self.scene.planning2base(group.config.base_link)
        best: LocationPlan | None = None
        reasons = []
        checker = context.checker()
        for s in stored:
            line = context.cartesian_path(planning2base @ s.targets[phase], begin, checker=checker)
            if line.fraction < 1.0:
                reasons.append(f"{s.location.name}: {line.message}")
                continue
            cost = path_length(line.path)
            if best is None or cost < best.cost:
                k = solution if solution is not None else -1
                result = PlanResult(
                    Code.SUCCESS, f"straight line to {s.location.name}", path=line.path, planner="straight line"
                )
                best = LocationPlan(result, s.location.name, k, cost)
        if best is None:
            return LocationPlan(
                PlanResult(Code.PLANNING_FAILED, "no straight line completes: " + "; ".join(capped(reasons))),
                total_time=time.perf_counter() - t0,
            )
        trajectory = context.parameterize(best.result.path, checker)
        return replace(best, result=replace(best.result, trajectory=trajectory), total_time=time.perf_counter() - t0)
