"""Checkers kept while what they depend on is unchanged, so that a re-plan on an unchanged world
pays no build.

A checker depends on the robot body, the move group's chain, the world's objects, the attached
objects, the OctoMap, the allowed collisions and the values of the joints outside the group; not
on the group's own joints (the robot moving along its plans). A world snapshot replaces what
changed and keeps the rest (the scene's SceneState), so the parts are compared by identity, the
joint values by value. Checkers are not shared between threads: each thread keeps its own few.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from ..robot.body import RobotBody
from ..robot.chain import KinematicChain
from .assembly import outside_joints
from .checker import CollisionChecker
from .scene_view import SceneView

#: checkers kept per thread (a plan, the re-plan after a world change, one more group)
KEPT = 3


@dataclass(frozen=True)
class _Entry:
    body: RobotBody
    chain: KinematicChain
    parts: tuple  # world, attached, OctoMap, allowed: compared by identity
    outside: tuple[tuple[str, float], ...]  # the joints outside the group, by value
    checker: CollisionChecker


class CheckerCache:
    """The checker of a (body, world, chain), reused while its dependencies are the same objects."""

    def __init__(self, kept: int = KEPT) -> None:
        self.kept = kept
        self._local = threading.local()
        self.built = 0  # checkers built, for the benches and tests

    def checker(self, body: RobotBody, state: SceneView, chain: KinematicChain) -> CollisionChecker:
        """A checker for `state`: a kept one when nothing it depends on changed, else a new one."""
        entries: list[_Entry] = self._local.__dict__.setdefault("entries", [])
        parts = (state.world, state.attached, state.octomap, state.allowed)
        outside = outside_joints(state, chain)
        for index, entry in enumerate(entries):
            if (
                entry.body is body
                and entry.chain is chain
                and all(a is b for a, b in zip(entry.parts, parts))
                and entry.outside == outside
            ):
                entries.insert(0, entries.pop(index))
                return entry.checker
        checker = CollisionChecker(body, state, chain)
        self.built += 1
        entries.insert(0, _Entry(body, chain, parts, outside, checker))
        del entries[self.kept :]
        return checker

    def clear(self) -> None:
        """Forgets this thread's checkers."""
        self._local.__dict__.pop("entries", None)


#: the process's checkers (PlanningContext.checker takes them from here)
CHECKERS = CheckerCache()
