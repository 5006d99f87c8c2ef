"""The robot's collision bodies: per-link shapes with padding, and their FCL objects."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import fcl
import numpy as np

from ..model.shapes import Geometry
from ..robot.tree import TreeKinematics
from ..robot.urdf_model import RobotModel
from .fcl_shapes import fcl_geometry, fcl_transform


@dataclass(frozen=True)
class LinkBody:
    """The collision shapes of one link (in the link frame) and their padding."""

    link: str
    shapes: tuple[tuple[Geometry, np.ndarray], ...]
    padding: float


class RobotBody:
    """Collision description of every link that has collision geometry."""

    def __init__(self, model: RobotModel, padding: float | Mapping[str, float] = 0.0) -> None:
        self.model = model
        self.tree = TreeKinematics(model)
        self.links: dict[str, LinkBody] = {}
        for name, link in model.links.items():
            if not link.collisions:
                continue
            pad = float(padding.get(name, 0.0) if isinstance(padding, Mapping) else padding)
            shapes = tuple((c.geometry, c.origin) for c in link.collisions)
            self.links[name] = LinkBody(name, shapes, pad)

    def fcl_objects(self) -> dict[str, list[fcl.CollisionObject]]:
        """Fresh FCL objects per link (each checker moves its own; the geometry is shared)."""
        return {
            name: [fcl.CollisionObject(fcl_geometry(g, body.padding), fcl_transform(o)) for g, o in body.shapes]
            for name, body in self.links.items()
        }

    def place(self, objects: dict[str, list[fcl.CollisionObject]], poses: Mapping[str, np.ndarray]) -> None:
        """Move the FCL objects of every link to `poses` (root->link)."""
        for name, objs in objects.items():
            link_pose = poses[name]
            for obj, (_, origin) in zip(objs, self.links[name].shapes):
                pose = link_pose @ origin
                obj.setTransform(fcl_transform(pose))
