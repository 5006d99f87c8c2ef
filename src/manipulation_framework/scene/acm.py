"""The allowed-collision matrix: link pairs (and link-object pairs) whose contact is ignored."""

from __future__ import annotations

import itertools
import json
import logging
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import fcl
import numpy as np

from ..collision import link_objects, place_links
from ..robot.body import RobotBody
from ..robot.srdf import disabled_pairs
from ..runtime.cache import cache_dir, cached, content_key

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class AllowedCollisions:
    """Unordered name pairs allowed to touch."""

    pairs: frozenset[frozenset[str]] = frozenset()

    def allowed(self, a: str, b: str) -> bool:
        """True when contact between `a` and `b` is ignored."""
        return frozenset((a, b)) in self.pairs

    def with_pairs(self, pairs: Iterable[tuple[str, str]]) -> AllowedCollisions:
        """A copy that also allows `pairs`."""
        return AllowedCollisions(self.pairs | {frozenset(p) for p in pairs})

    def without_pairs(self, pairs: Iterable[tuple[str, str]]) -> AllowedCollisions:
        """A copy that checks `pairs` again."""
        return AllowedCollisions(self.pairs - {frozenset(p) for p in pairs})


def adjacent_pairs(body: RobotBody) -> set[tuple[str, str]]:
    """Each link with geometry and its nearest ancestor with geometry."""
    out = set()
    model = body.model
    for name in body.links:
        link = name
        while (joint := model.parent_joint(link)) is not None:
            link = joint.parent
            if link in body.links:
                out.add((name, link))
                break
    return out


def _in_collision(a: list[fcl.CollisionObject], b: list[fcl.CollisionObject]) -> bool:
    request = fcl.CollisionRequest()
    return any(fcl.collide(x, y, request, fcl.CollisionResult()) > 0 for x in a for y in b)


def related_joints(body: RobotBody) -> dict[str, frozenset[str]]:
    """Per link, the actuated joints that move it and those below it (an arm's base: its arm's)."""
    model = body.model
    above: dict[str, set[str]] = {}
    for name in model.links:
        joints, link = set(), name
        while (joint := model.parent_joint(link)) is not None:
            if joint.type != "fixed":
                joints.add(joint.name)
            link = joint.parent
        above[name] = joints
    below: dict[str, set[str]] = {name: set() for name in model.links}
    for joint in model.joints.values():
        if joint.type == "fixed":
            continue
        link = joint.child
        while (parent := model.parent_joint(link)) is not None:  # every link above the joint's child
            link = parent.parent
            below[link].add(joint.name)
    return {name: frozenset(above[name] | below[name]) for name in body.links}


def sampled_pairs(body: RobotBody, samples: int, seed: int = 0) -> set[tuple[str, str]]:
    """Link pairs that never touch, or always touch, over `samples` random joint states. Two links of
    independent branches (no joint moves both or is below both: two arms, or an arm and the other's
    base) are never called apart by sampling: random states of two arms seldom bring them together
    where their tasks do."""
    rng = np.random.default_rng(seed)
    names = sorted(body.links)
    related = related_joints(body)
    pairs = [
        (a, b)
        for a, b in itertools.combinations(names, 2)
        if not (related[a] and related[b] and related[a].isdisjoint(related[b]))
    ]
    hits = dict.fromkeys(pairs, 0)
    objects = link_objects(body)
    joints = [body.model.joints[j] for j in body.tree.variable_joints]
    lo = np.array([j.limits.lower if np.isfinite(j.limits.lower) else -np.pi for j in joints])
    hi = np.array([j.limits.upper if np.isfinite(j.limits.upper) else np.pi for j in joints])
    for q in rng.uniform(lo, hi, size=(samples, len(joints))):
        place_links(body, objects, body.tree.link_poses(dict(zip(body.tree.variable_joints, q))))
        for pair in pairs:
            if _in_collision(objects[pair[0]], objects[pair[1]]):
                hits[pair] += 1
    return {p for p, n in hits.items() if n == 0 or n == samples}


def default_allowed(
    body: RobotBody,
    urdf_text: str,
    srdf: str | Path | Iterable[tuple[str, str]] | None = None,
    samples: int = 2000,
) -> AllowedCollisions:
    """Adjacent links + the SRDF's disabled pairs + sampled never/always-in-collision pairs.

    `srdf` is an SRDF file or its pairs already read (`Robot.disabled_collisions`); pairs
    naming a link the body does not have are left out with a warning.

    The sampled set is cached on disk by a hash of the URDF, the padding and the sample count
    (checksum and load test, `runtime/cache.py`: a damaged file is logged and rebuilt once).
    """
    pairs = adjacent_pairs(body)
    if srdf is not None:
        disabled = disabled_pairs(srdf) if isinstance(srdf, (str, Path)) else {(a, b) for a, b in srdf}
        absent = sorted(p for p in disabled if not set(p) <= body.model.links.keys())
        if absent:
            log.warning("%d SRDF pair(s) name links robot %r lacks, ignored: %s", len(absent), body.model.name, absent)
        pairs |= disabled - set(absent)
    if samples > 0:
        pads = sorted((n, b.padding) for n, b in body.links.items())
        key = content_key("acm", urdf_text, f"{pads}", f"{samples}", sources=[Path(__file__)])

        def load(data: bytes) -> set[tuple[str, str]]:  # the load test: a list of pairs of link names
            loaded = json.loads(data.decode())
            if not isinstance(loaded, list) or not all(_is_link_pair(p, body) for p in loaded):
                raise ValueError("not a list of pairs of link names of this robot")
            return {tuple(p) for p in loaded}

        def dump(sampled: set[tuple[str, str]]) -> bytes:
            return json.dumps(sorted(sampled)).encode()

        pairs |= cached(cache_dir("acm") / f"{key}.json", load, lambda: sampled_pairs(body, samples), dump)
    return AllowedCollisions(frozenset(frozenset(p) for p in pairs))


def _is_link_pair(pair: object, body: RobotBody) -> bool:
    """Is `pair` a list of two link names of the body?"""
    return isinstance(pair, list) and len(pair) == 2 and all(isinstance(n, str) and n in body.links for n in pair)
