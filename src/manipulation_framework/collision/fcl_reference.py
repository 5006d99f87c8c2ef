"""A plain python-fcl answer to "is this configuration free?", independent of the collision checker.

Every body the chain moves (its links and what they carry) against everything else (world
objects, the OctoMap's octree, the links it does not move and what they carry) and against each
other, pair by pair with fcl.collide, skipping what the scene's allowed collisions allow: no
sphere trees, hulls, pair tables, occupancy grids or kernel. The checker's tests and benches
compare with it state by state.
"""

from __future__ import annotations

import fcl
import numpy as np

from ..robot.body import RobotBody
from ..robot.chain import KinematicChain
from .assembly import OCTOMAP  # the name contacts with the OctoMap carry
from .fcl_shapes import fcl_geometry, fcl_transform, link_objects, place_links
from .scene_view import SceneView

_REQUEST = fcl.CollisionRequest()


class ReferenceChecker:
    """Exact, slow and simple: what a configuration's contacts are, by FCL alone."""

    def __init__(self, body: RobotBody, state: SceneView, chain: KinematicChain) -> None:
        self.body, self.state, self.chain = body, state, chain
        self._links = link_objects(body)
        rest = dict(state.robot_state)
        moved = {**rest, **{name: rest.get(name, 0.0) + 0.5 for name in chain.joint_names}}
        still, away = body.tree.link_poses(rest), body.tree.link_poses(moved)
        # a link moves with the chain when its pose does
        self.moving = {name for name in self._links if not np.allclose(still[name], away[name])}
        self._attached = {
            oid: [fcl.CollisionObject(fcl_geometry(shape), fcl.Transform()) for shape, _ in a.object.shapes]
            for oid, a in state.attached.items()
        }
        self._fixed: dict[str, list[fcl.CollisionObject]] = {}
        for oid, obj in state.world.items():
            self._fixed[oid] = [
                fcl.CollisionObject(fcl_geometry(shape), fcl_transform(pose))
                for (shape, _), pose in zip(obj.shapes, obj.shape_poses())
            ]
        if state.octomap is not None and state.octomap.fcl_object is not None:
            self._fixed[OCTOMAP] = [state.octomap.fcl_object]
        static = set(self._links) - self.moving  # placed once, at the scene's robot state
        self._place(still, static)
        self._fixed.update({name: self._links[name] for name in static})
        self._fixed.update({oid: self._attached[oid] for oid in self._carried_by(static)})

    def _carried_by(self, links: set[str]) -> list[str]:
        return [oid for oid, a in self.state.attached.items() if a.link in links]

    def _place(self, poses: dict[str, np.ndarray], links: set[str]) -> None:
        place_links(self.body, {name: self._links[name] for name in links}, poses)
        for oid in self._carried_by(links):
            a = self.state.attached[oid]
            for obj, local in zip(self._attached[oid], a.object.shape_poses(poses[a.link] @ a.object.pose)):
                obj.setTransform(fcl_transform(local))

    def _allowed(self, a: str, b: str) -> bool:
        for one, other in ((a, b), (b, a)):
            carried = self.state.attached.get(one)
            if carried is not None and (other == carried.link or other in carried.touch_links):
                return True
        return self.state.allowed.allowed(a, b)

    def contacts(self, q: np.ndarray) -> list[tuple[str, str]]:
        """Every pair in contact at configuration q of the chain (sorted names)."""
        values = dict(self.state.robot_state)
        values.update(zip(self.chain.joint_names, np.asarray(q, dtype=float).tolist()))
        self._place(self.body.tree.link_poses(values), self.moving)
        mine = {name: self._links[name] for name in sorted(self.moving)}
        mine.update({oid: self._attached[oid] for oid in self._carried_by(self.moving)})
        names = list(mine)
        pairs = [(a, b, self._fixed[b]) for a in names for b in self._fixed]
        pairs += [(a, b, mine[b]) for i, a in enumerate(names) for b in names[i + 1 :]]
        found = []
        for a, b, others in pairs:
            if self._allowed(a, b):
                continue
            if any(fcl.collide(x, y, _REQUEST, fcl.CollisionResult()) for x in mine[a] for y in others):
                found.append(tuple(sorted((a, b))))
        return found

    def valid(self, q: np.ndarray) -> bool:
        """True when configuration q has no contact."""
        return not self.contacts(q)
