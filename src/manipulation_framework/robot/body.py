"""The robot's collision bodies: per-link shapes with padding over the tree's kinematics."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..model.shapes import Geometry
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
