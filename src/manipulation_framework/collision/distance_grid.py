"""Distance grids: a lower bound on the distance to a static geometry (the OctoMap's voxels)
from any point of a cell; sphere trees are tested against them one node at a time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .sphere_kernel import distance_transform


@dataclass(frozen=True)
class DistanceGrid:
    """Distance from each grid cell centre to the nearest marked cell centre.

    A sphere centred anywhere in a cell is clear of the geometry when its radius is below
    `distance - slack` (slack covers the cell half-diagonals and how the marks sample the
    geometry). Points outside the grid are at least `margin` from the geometry.
    """

    origin: np.ndarray
    cell: float
    shape: np.ndarray
    distance: np.ndarray
    slack: float
    margin: float

    def bound(self) -> tuple[np.ndarray, float]:
        """Centre and radius of a sphere holding the whole grid (grid frame)."""
        half = 0.5 * self.cell * np.asarray(self.shape, dtype=float)
        return np.asarray(self.origin, dtype=float) + half, float(np.linalg.norm(half))


def marked_distance_grid(
    marked: np.ndarray, origin: np.ndarray, cell: float, slack: float, margin: float, cap: float | None = None
) -> DistanceGrid:
    """The grid of distances to the `marked` cells (boolean array), with the given slack; with `cap`,
    no clearance (distance - slack) above it."""
    if marked.any():
        distance = distance_transform(marked, cell)  # compiled: several times faster
        if distance is None:
            distance = ndimage.distance_transform_edt(~marked, sampling=cell).astype(np.float32)
    else:
        distance = np.full(marked.shape, 1e6, dtype=np.float32)
    # float32 rounds to nearest: 1e-6 more slack covers that at grid distances (< 10 m)
    slack += 1e-6
    if cap is not None:
        # the cap less the rounding headroom: a clearance never above it, after float32 rounding either
        np.minimum(distance, np.float32(cap + slack - 1e-6), out=distance)
        margin = min(margin, cap)
    distance.setflags(write=False)
    return DistanceGrid(np.asarray(origin, dtype=float), cell, np.array(marked.shape), distance, slack, margin)
