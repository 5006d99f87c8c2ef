"""What the collision engine reads of a planning scene's snapshot (`SceneView`), as protocols, so that
the engine stands under the scene and imports nothing of it."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol

import fcl
import numpy as np

from ..model.shapes import Geometry
from .occupancy_grid import OccupancyGrid


class Shaped(Protocol):
    """Shapes posed in their object's frame, the object placed by `pose`."""

    shapes: tuple[tuple[Geometry, np.ndarray], ...]
    pose: np.ndarray


class Carried(Protocol):
    """An object attached to a robot link (`object.pose`: link -> object)."""

    object: Shaped
    link: str
    touch_links: frozenset[str]


class Allowed(Protocol):
    """The allowed collisions: pairs of names that may touch."""

    def allowed(self, a: str, b: str) -> bool: ...


class Occupancy(Protocol):
    """An OctoMap: its FCL octree (None when empty) and occupancy grids of its occupied voxels."""

    @property
    def fcl_object(self) -> fcl.CollisionObject | None: ...

    def occupancy_grid(self, within: tuple[np.ndarray, float] | None = None) -> OccupancyGrid: ...


class SceneView(Protocol):
    """One immutable view of the world (the scene's SceneState)."""

    world: Mapping[str, Shaped]
    attached: Mapping[str, Carried]
    octomap: Occupancy | None
    allowed: Allowed
    robot_state: Mapping[str, float]
