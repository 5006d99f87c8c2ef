"""An OctoMap occupancy tree as one scene collision object; immutable once built (copy on insert)."""

from __future__ import annotations

import functools
import math
import os
import tempfile

import fcl
import numpy as np
import octomap

from ..collision import OccupancyGrid, occupancy_grid
from ..model.point_cloud import finite_points
from .objects import SceneError

#: m: how far beyond a workspace's box a cropped occupancy grid keeps voxels (the widest sphere it answers for)
CROP = 0.25


class OctomapLayer:
    """Occupied voxels of an octomap.OcTree, with its FCL twin and voxel centres for fast checks."""

    def __init__(
        self,
        resolution: float,
        tree: octomap.OcTree | None = None,
        voxels: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        if not (np.isfinite(resolution) and resolution > 0):
            raise SceneError(f"octomap resolution must be positive, got {resolution}")
        self.resolution = float(resolution)
        self._tree = tree if tree is not None else octomap.OcTree(self.resolution)
        self._grids: dict[tuple | None, OccupancyGrid] = {}  # by workspace
        if voxels is not None:  # the tree's occupied leaves, known by whoever built it
            self.__dict__["occupied_voxels"] = voxels

    def inserted(self, points: np.ndarray, origin: np.ndarray, max_range: float = -1.0) -> OctomapLayer:
        """A new layer with a point cloud (N, 3, planning frame) ray-cast in from `origin`: the
        beams clear the voxels they cross. Into an empty layer only the end points are marked (the
        same occupied voxels, about 7 times faster: there is nothing to clear)."""
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise SceneError(f"point cloud must have shape (N, 3), got {pts.shape}")
        pts = finite_points(pts)
        org = np.asarray(origin, dtype=float)
        if org.shape != (3,) or not np.all(np.isfinite(org)):
            raise SceneError("point cloud origin must be 3 finite values")
        empty = not self._tree.size()
        # copy on write: snapshots holding this layer keep the old tree. The full format keeps each
        # voxel's log-odds (the binary one keeps occupied or free only, which makes every voxel
        # certain at each copy: later beams through it could never clear it)
        tree = octomap.OcTree(self.resolution) if empty else octomap.OcTree.read(self._tree.write())
        if empty and max_range > 0:
            pts = pts[np.linalg.norm(pts - org, axis=1) <= max_range]  # a beam's end beyond it marks nothing
        if len(pts) and empty:
            tree.updateNodes(pts, True, lazy_eval=True)
            tree.updateInnerOccupancy()
            # one hit makes a voxel occupied and nothing is pruned: the voxels are the points' keys
            # (OctoMap's coordToKey: floor(coordinate * 1 / resolution)), without a walk over leaves
            keys = _unique_rows(np.floor(pts * (1.0 / self.resolution)).astype(np.int64))
            voxels = ((keys + 0.5) * self.resolution, np.full(len(keys), 0.5 * self.resolution))
            return OctomapLayer(self.resolution, tree, voxels)
        if len(pts):
            tree.insertPointCloud(pts, org, maxrange=max_range)
            tree.updateInnerOccupancy()
        return OctomapLayer(self.resolution, tree)

    @functools.cached_property
    def occupied_voxels(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres (M, 3) and half edge lengths (M,) of the occupied leaves (pruned leaves are larger)."""
        centers, halves = [], []
        for leaf in self._tree.begin_leafs():
            if self._tree.isNodeOccupied(leaf):
                centers.append(leaf.getCoordinate())
                halves.append(0.5 * leaf.getSize())
        return np.asarray(centers, dtype=float).reshape(-1, 3), np.asarray(halves, dtype=float)

    def binary_data(self) -> bytes:
        """The tree in OctoMap's binary stream (what octomap_msgs/Octomap's `data` holds: the .bt file
        without its text header)."""
        handle, path = tempfile.mkstemp(suffix=".bt")
        os.close(handle)
        try:
            self._tree.writeBinary(path.encode())
            with open(path, "rb") as f:
                raw = f.read()
        finally:
            os.unlink(path)
        marker = raw.find(b"\ndata\n")
        if marker < 0:
            raise SceneError("octomap: the binary file has no data section")
        return raw[marker + len(b"\ndata\n") :]

    @property
    def occupied_count(self) -> int:
        """Number of occupied leaves."""
        return len(self.occupied_voxels[1])

    def occupancy_grid(self, within: tuple[np.ndarray, float] | None = None) -> OccupancyGrid:
        """The occupied voxels as an occupancy grid (cached per `within`) on their lattice: each leaf
        voxel is one cell and a pruned one exactly the cells it spans, so the cells are the voxels (the
        kernel's triangle tests against them are FCL's answers).

        `within`: a centre and radius holding every sphere centre that will be tested against it (the
        robot's workspace). Then only the voxels within CROP of that sphere's box are in the grid, and
        it answers only for spheres up to CROP wide: it never clears a sphere that could reach a voxel
        left out."""
        key = None if within is None else (*np.round(within[0], 9), round(within[1], 9))
        if key in self._grids:
            return self._grids[key]
        centers, halves = self.occupied_voxels
        answers = math.inf
        if within is not None:
            answers = CROP
            keep = np.all(np.abs(centers - within[0]) <= within[1] + CROP + halves[:, None], axis=1)
            centers, halves = centers[keep], halves[keep]
        res = self.resolution
        if len(centers):
            lo_cell = np.floor((centers - halves[:, None]).min(axis=0) / res + 1e-6)
            hi_cell = np.ceil((centers + halves[:, None]).max(axis=0) / res - 1e-6)
        else:
            lo_cell = hi_cell = np.zeros(3)
        shape = np.maximum((hi_cell - lo_cell).astype(int), 1)
        occupied = np.zeros(tuple(shape), dtype=bool)
        a = np.clip(np.round((centers - halves[:, None]) / res - lo_cell).astype(int), 0, shape - 1)
        b = np.clip(np.round((centers + halves[:, None]) / res - lo_cell).astype(int), 1, shape)
        single = np.all(b - a == 1, axis=1)  # leaf voxels: one cell each
        occupied[tuple(a[single].T)] = True
        for lo, hi in zip(a[~single], b[~single]):  # pruned leaves fill all the cells they span
            occupied[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = True
        self._grids[key] = occupancy_grid(occupied, lo_cell * res, res, answers)
        return self._grids[key]

    @functools.cached_property
    def fcl_object(self) -> fcl.CollisionObject | None:
        """The tree as an FCL collision object, None when empty."""
        if self.occupied_count == 0:
            return None
        raw = self._tree.writeBinary()
        body = raw[raw.index(b"data\n") + 5 :]
        # python-fcl reads the binary body through a vector<char>: it wants signed bytes
        geometry = fcl.OcTree(self.resolution, np.frombuffer(body, dtype=np.int8).tolist())
        return fcl.CollisionObject(geometry, fcl.Transform())


def _unique_rows(keys: np.ndarray) -> np.ndarray:
    """The distinct rows of an (N, 3) integer array (one flat key per row: a 1-D sort, not a row sort)."""
    low = keys.min(axis=0)
    span = keys.max(axis=0) - low + 1
    flat = np.unique(((keys[:, 0] - low[0]) * span[1] + keys[:, 1] - low[1]) * span[2] + keys[:, 2] - low[2])
    return np.column_stack(np.unravel_index(flat, tuple(span))) + low
