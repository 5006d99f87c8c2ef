"""PCL's point-cloud filters on numpy arrays: the voxel grid, the statistical outlier removal and the
removal of small clusters (Euclidean clustering).

The first two run compiled (cloud_filters.c, built and cached as the collision kernel is) when a C compiler
is there, and on numpy and scipy's KD-tree otherwise; the two give the same leaves and the same
neighbour distances (decision 91).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..runtime import native

SOURCE = Path(__file__).with_name("cloud_filters.c")
FLAGS = ["-O3", "-fPIC", "-shared", "-fno-math-errno", "-pthread"]
#: the interface version of cloud_filters.c these bindings are written for (its mf_abi_version())
ABI_VERSION = 1
#: threads of the neighbour search (it joins them before it returns: nothing spins)
THREADS = max(1, min(4, len(os.sched_getaffinity(0))))
_P = ctypes.c_void_p
_LIB: list[ctypes.CDLL | None] = []


def _library() -> ctypes.CDLL | None:
    """The compiled filters, or None without a compiler (reported once by the loader)."""
    if not _LIB:
        lib = None
        with contextlib.suppress(native.NativeBuildError):
            lib = native.load(SOURCE, FLAGS, ABI_VERSION)
            lib.mf_voxel_grid.restype = ctypes.c_int
            lib.mf_voxel_grid.argtypes = [_P, ctypes.c_int64, ctypes.c_double, _P, _P]
            lib.mf_knn_mean.restype = ctypes.c_int
            lib.mf_knn_mean.argtypes = [_P, ctypes.c_int64, ctypes.c_int32, ctypes.c_double, ctypes.c_int32, _P, _P]
        _LIB.append(lib)
    return _LIB[0]


def prepare() -> native.NativeStatus:
    """Builds or loads the compiled filters now (call once at start, not inside a request) and says
    in one line whether they run compiled; never raises."""
    _library()
    status = native.status(SOURCE, FLAGS, ABI_VERSION)
    if status.available:
        return status
    return native.NativeStatus(False, f"{status.message}: point-cloud filters run on numpy and scipy")


def _check(status: int, what: str) -> bool:
    """True on success; False when the compiled path declines the input (the general path takes it)."""
    if status == -1:
        raise MemoryError(f"no memory for the compiled {what}")
    return status == 0


def voxel_downsample(points: np.ndarray, leaf: float, compiled: bool = True) -> np.ndarray:
    """PCL's VoxelGrid: the points of each cubic leaf of edge `leaf` replaced by their centroid."""
    if len(points) == 0:
        return points.reshape(0, 3)
    lib = _library() if compiled else None
    if lib is not None:
        pts = np.ascontiguousarray(points, dtype=np.float64)
        out = np.empty_like(pts)
        count = ctypes.c_int64()
        if _check(
            lib.mf_voxel_grid(pts.ctypes.data, len(pts), leaf, out.ctypes.data, ctypes.byref(count)), "voxel grid"
        ):
            return out[: count.value].copy()
    keys = np.floor(points / leaf).astype(np.int64)
    keys -= keys.min(axis=0)
    span = keys.max(axis=0) + 1
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]
    _, inverse, counts = np.unique(flat, return_inverse=True, return_counts=True)
    sums = np.stack([np.bincount(inverse, weights=points[:, d], minlength=len(counts)) for d in range(3)], axis=1)
    return sums / counts[:, None]


def neighbour_distances(points: np.ndarray, neighbours: int, compiled: bool = True) -> np.ndarray:
    """The mean distance from each point to its `neighbours` nearest other points (len > neighbours)."""
    pts = np.ascontiguousarray(points, dtype=np.float64)
    mean = np.empty(len(pts))
    todo = np.ones(len(pts), dtype=bool)
    lib = _library() if compiled else None
    if lib is not None:
        resolved = np.zeros(len(pts), dtype=np.uint8)
        status = lib.mf_knn_mean(
            pts.ctypes.data, len(pts), neighbours, 0.0, THREADS, mean.ctypes.data, resolved.ctypes.data
        )
        if _check(status, "neighbour search"):
            todo = resolved == 0
    if todo.any():  # the strays far from everything (or everything, without a compiler)
        # an unbalanced tree builds twice as fast and answers as fast on surface samples
        tree = cKDTree(pts, balanced_tree=False, compact_nodes=False)
        distances, _ = tree.query(pts[todo], k=neighbours + 1, workers=-1)
        mean[todo] = distances[:, 1:].mean(axis=1)  # the first neighbour is the point itself
    return mean


def statistical_inliers(
    points: np.ndarray, neighbours: int, std_multiplier: float, compiled: bool = True
) -> np.ndarray:
    """PCL's StatisticalOutlierRemoval: True for points whose mean distance to their `neighbours`
    nearest points is within the mean of those distances plus `std_multiplier` standard deviations."""
    if len(points) <= neighbours:
        return np.ones(len(points), dtype=bool)
    mean = neighbour_distances(points, neighbours, compiled)
    return mean <= mean.mean() + std_multiplier * mean.std()


#: the 13 cell offsets that, with their opposites, make a cell's 26 neighbours
_HALF_NEIGHBOURS = np.array(
    [(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1) if (i, j, k) > (0, 0, 0)], dtype=np.int64
)


def cluster_sizes(points: np.ndarray, tolerance: float) -> np.ndarray:
    """Per point, how many points its cluster holds: points in the same or touching cubic cells of edge
    `tolerance` (26 neighbours) are joined, so two points within `tolerance` always share a cluster
    (as PCL's EuclideanClusterExtraction joins them) and points up to 2 sqrt(3) `tolerance` apart may."""
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    keys = np.floor(np.asarray(points, dtype=float) / tolerance).astype(np.int64)
    keys -= keys.min(axis=0) - 1  # a cell of margin on every side: neighbours' keys stay >= 0
    span = keys.max(axis=0) + 2
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]
    cells, point_cell, counts = np.unique(flat, return_inverse=True, return_counts=True)
    rows, cols = [], []
    for di, dj, dk in _HALF_NEIGHBOURS:
        neighbour = cells + (di * span[1] + dj) * span[2] + dk
        at = np.searchsorted(cells, neighbour)
        found = at < len(cells)
        found[found] = cells[at[found]] == neighbour[found]
        rows.append(np.nonzero(found)[0])
        cols.append(at[found])
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(len(cells), len(cells)))
    _, label = connected_components(graph, directed=False)
    size = np.bincount(label, weights=counts).astype(np.int64)
    return size[label[point_cell.ravel()]]


def cluster_inliers(points: np.ndarray, tolerance: float, min_points: int) -> np.ndarray:
    """True for points whose cluster (`cluster_sizes`) holds at least `min_points` points: surfaces stay,
    small isolated groups (a sensor's strays, dust, a speck) go."""
    return cluster_sizes(points, tolerance) >= min_points
