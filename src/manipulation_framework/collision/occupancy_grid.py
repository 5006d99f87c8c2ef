"""Occupancy grids: an OctoMap's occupied voxels as the cells of a grid on their lattice, with coarser
levels above (a cell occupied when one of the 2 x 2 x 2 below it is), so that the kernel tests a
sphere against the few cells of the level near its size and a leaf against the voxels themselves.
Building one is marking cells and pooling them: no distance transform."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: most levels a grid holds (the kernel's MF_GRID_LEVELS): 2 cm voxels pool up to 41 m cells
LEVELS = 12


@dataclass(frozen=True)
class OccupancyGrid:
    """Occupied cells, finest first: level L's cells have edge `cell` * 2**L, from `origin` (the corner
    of cell (0, 0, 0), grid frame). Nothing is occupied outside the grid; it answers for spheres up to
    `margin` wide (a grid cropped to a workspace leaves out voxels farther than that)."""

    origin: np.ndarray
    cell: float
    levels: tuple[np.ndarray, ...]  # uint8, (nx, ny, nz) per level
    margin: float

    @property
    def shape(self) -> np.ndarray:
        """Level 0's cells per axis."""
        return np.array(self.levels[0].shape)

    @property
    def occupied(self) -> np.ndarray:
        """Level 0's occupancy, bool (the voxels)."""
        return self.levels[0].astype(bool)

    def bound(self) -> tuple[np.ndarray, float]:
        """Centre and radius of a sphere holding the whole grid (grid frame)."""
        half = 0.5 * self.cell * np.asarray(self.shape, dtype=float)
        return np.asarray(self.origin, dtype=float) + half, float(np.linalg.norm(half))


def occupancy_grid(marked: np.ndarray, origin: np.ndarray, cell: float, margin: float) -> OccupancyGrid:
    """The grid of the `marked` cells (boolean (nx, ny, nz)) and its pooled levels."""
    levels = [np.ascontiguousarray(marked, dtype=np.uint8)]
    while len(levels) < LEVELS and max(levels[-1].shape) > 1:
        below = levels[-1]
        if any(n % 2 for n in below.shape):
            below = np.pad(below, [(0, n % 2) for n in below.shape])
        pooled = below[0::2] | below[1::2]  # axis by axis: 50 times faster than a max over a 6-d reshape
        pooled = pooled[:, 0::2] | pooled[:, 1::2]
        levels.append(np.ascontiguousarray(pooled[:, :, 0::2] | pooled[:, :, 1::2]))
    for level in levels:
        level.setflags(write=False)
    return OccupancyGrid(np.asarray(origin, dtype=float), float(cell), tuple(levels), float(margin))
