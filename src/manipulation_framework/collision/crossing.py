"""Do two arms' timed motions cross? A time-indexed check of several groups moving at once (each along its
trajectory from its start time), certified between its samples by the links' speed bounds: at every
sample, each pair of links of different groups is farther apart than what their speeds can close in half a
sample period (with slack), or the motions are said to cross at that time."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import fcl
import numpy as np

from ..robot.body import RobotBody, collision_points
from .fcl_shapes import link_objects, place_links

#: s between the samples of a crossing check
SAMPLE = 0.02
#: m every pair keeps beyond what the speeds require (tracking error, the time a goal takes to start)
PAD = 0.01
#: the speeds' slack over half a sample period (they change little in 10 ms)
SLACK = 1.25


@dataclass(frozen=True)
class Motion:
    """A group's timed motion: joint names, times from `start` (monotonic s), positions, velocities."""

    group: str
    joint_names: tuple[str, ...]
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    start: float

    @property
    def end(self) -> float:
        return self.start + float(self.times[-1])

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities at absolute time t (held at the ends outside the motion)."""
        local = float(np.clip(t - self.start, 0.0, self.times[-1]))
        q = np.array([np.interp(local, self.times, self.positions[:, j]) for j in range(len(self.joint_names))])
        if t - self.start < 0.0 or t - self.start > self.times[-1]:
            return q, np.zeros_like(q)
        v = np.array([np.interp(local, self.times, self.velocities[:, j]) for j in range(len(self.joint_names))])
        return q, v


@dataclass(frozen=True)
class Crossing:
    """Where two motions come too close: the time, the groups and links, their distance and the margin."""

    time: float
    groups: tuple[str, str]
    links: tuple[str, str]
    distance: float
    margin: float


class CrossingCheck:
    """The time-indexed check of a robot's groups moving at once (links moved by each group's joints)."""

    def __init__(self, body: RobotBody, groups: Mapping[str, Sequence[str]]) -> None:
        """`groups`: each group's joints (the links below them move with it)."""
        self.body = body
        model = body.model
        self.joints = {g: tuple(j) for g, j in groups.items()}
        self.links: dict[str, list[str]] = {}
        self.ancestors: dict[str, list[str]] = {}  # link -> the group's joints that move it
        for group, joints in self.joints.items():
            moved = []
            for link in body.links:
                chain = self._joints_above(model, link)
                mine = [j for j in joints if j in chain]
                if mine:
                    moved.append(link)
                    self.ancestors[link] = mine
            self.links[group] = moved
        self.objects = link_objects(body)
        self.spheres = {name: _sphere(body, name) for name in body.links}
        self._everyone = {j for joints in self.joints.values() for j in joints}

    @staticmethod
    def _joints_above(model, link: str) -> set[str]:
        out, current = set(), link
        while (joint := model.parent_joint(current)) is not None:
            out.add(joint.name)
            current = joint.parent
        return out

    def clearance(self, values: Mapping[str, float]) -> tuple[float, tuple[str, str]]:
        """The smallest distance between links of different groups at joint values (m; 0 in contact), and
        the two links: exact (FCL) for the pairs whose bounding spheres come nearest, the spheres' gap (a
        lower bound) for the others."""
        known = {k: v for k, v in values.items() if k in self.body.tree.defaults}
        poses = self.body.tree.link_poses(known)
        centre = {n: (poses[n] @ np.append(c, 1.0))[:3] for n, (c, _) in self.spheres.items()}
        gaps = []
        groups = list(self.links)
        for i, a in enumerate(groups):
            for b in groups[i + 1 :]:
                for la in self.links[a]:
                    for lb in self.links[b]:
                        gap = np.linalg.norm(centre[la] - centre[lb]) - self.spheres[la][1] - self.spheres[lb][1]
                        gaps.append((float(gap), la, lb))
        gaps.sort()
        best, pair = np.inf, ("", "")
        placed: set[str] = set()
        for gap, la, lb in gaps:
            if gap >= best:
                break  # every remaining pair is farther apart than the nearest found
            d = self._exact(la, lb, poses, placed)
            if d < best:
                best, pair = d, (la, lb)
        return float(best), pair

    def _exact(self, a: str, b: str, poses: Mapping[str, np.ndarray], placed: set[str]) -> float:
        """FCL's distance between two links at `poses` (their objects moved there once per check)."""
        for link in (a, b):
            if link not in placed:
                place_links(self.body, {link: self.objects[link]}, poses)
                placed.add(link)
        return _distance(self.objects[a], self.objects[b])

    def first_crossing(self, motions: Sequence[Motion], others: Mapping[str, float] | None = None) -> Crossing | None:
        """The first time two of the motions (of different groups) come within their margin, from the first
        motion's start until every motion has ended (each holds its last position once it has); None when
        they never do. `others`: every other joint's value."""
        if len(motions) < 2:
            return None
        first = motions[0]
        span = max(m.end for m in motions) - first.start
        times = first.start + np.append(np.arange(0.0, span, SAMPLE), span)
        for t in times:
            values, speeds = dict(others or {}), {}
            for m in motions:
                q, v = m.at(float(t))
                values.update(zip(m.joint_names, q.tolist()))
                speeds.update(zip(m.joint_names, np.abs(v).tolist()))
            crossing = self._check(float(t), motions, values, speeds)
            if crossing is not None:
                return crossing
        return None

    def _check(self, t: float, motions: Sequence[Motion], values: dict, speeds: dict) -> Crossing | None:
        known = {k: v for k, v in values.items() if k in self.body.tree.defaults}
        poses = self.body.tree.link_poses(known)
        origins = {j.name: (poses[j.parent] @ j.origin)[:3, 3] for j in self.body.model.joints.values()}
        bound = {}  # link -> how fast any of its points can move now (m/s)
        for m in motions:
            for link in self.links[m.group]:
                centre = poses[link] @ np.append(self.spheres[link][0], 1.0)
                radius = self.spheres[link][1]
                bound[link] = sum(
                    speeds.get(j, 0.0)
                    * (
                        1.0
                        if self.body.model.joints[j].type == "prismatic"
                        else np.linalg.norm(centre[:3] - origins[j]) + radius
                    )
                    for j in self.ancestors[link]
                )
        placed = set()
        for i, a in enumerate(motions):
            for b in motions[i + 1 :]:
                if a.group == b.group:
                    continue
                for la in self.links[a.group]:
                    for lb in self.links[b.group]:
                        margin = SLACK * (bound[la] + bound[lb]) * SAMPLE / 2 + PAD
                        ca, ra = self.spheres[la]
                        cb, rb = self.spheres[lb]
                        pa, pb = poses[la] @ np.append(ca, 1.0), poses[lb] @ np.append(cb, 1.0)
                        if np.linalg.norm(pa[:3] - pb[:3]) - ra - rb > margin:
                            continue  # their bounding spheres are apart by more than the margin
                        distance = self._exact(la, lb, poses, placed)
                        if distance <= margin:
                            return Crossing(t, (a.group, b.group), (la, lb), distance, margin)
        return None


def _sphere(body: RobotBody, link: str) -> tuple[np.ndarray, float]:
    """A sphere around a link's collision shapes, in the link frame (centre, radius)."""
    points = collision_points(body.model, link)
    if not len(points):
        return np.zeros(3), 0.0
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    return centre, float(np.max(np.linalg.norm(points - centre, axis=1))) + body.links[link].padding


def _distance(a: list[fcl.CollisionObject], b: list[fcl.CollisionObject]) -> float:
    best = np.inf
    request = fcl.DistanceRequest()
    for x in a:
        for y in b:
            result = fcl.DistanceResult()
            best = min(best, fcl.distance(x, y, request, result))
            if best <= 0.0:
                return 0.0
    return float(best)
