"""The robot's collision bodies: per-link shapes with padding over the tree's kinematics."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere
from ..runtime.meshes import load_mesh
from .tree import TreeKinematics
from .urdf_model import RobotModel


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


def collision_points(model: RobotModel, link: str) -> np.ndarray:
    """Points of a link's collision shapes (corners, rims, vertices) in the link frame."""
    out = []
    for collision in model.links[link].collisions:
        g = collision.geometry
        if isinstance(g, Box):
            local = 0.5 * np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * g.size
        elif isinstance(g, Cylinder):
            a = np.linspace(0, 2 * np.pi, 16, endpoint=False)
            ring = np.stack([g.radius * np.cos(a), g.radius * np.sin(a)], axis=1)
            local = np.vstack([np.column_stack([ring, np.full(16, z)]) for z in (-0.5 * g.length, 0.5 * g.length)])
        elif isinstance(g, Sphere):
            local = g.radius * np.vstack([np.eye(3), -np.eye(3)])
        elif isinstance(g, Mesh):
            local = np.asarray(load_mesh(g.filename, g.scale).vertices)
        else:
            continue
        out.append(local @ collision.origin[:3, :3].T + collision.origin[:3, 3])
    return np.vstack(out) if out else np.zeros((0, 3))
