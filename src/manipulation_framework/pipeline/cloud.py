"""PCL's point-cloud filters on numpy arrays: the voxel grid and the statistical outlier removal."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def finite_points(points: np.ndarray) -> np.ndarray:
    """The rows of an (N, 3) array with three finite coordinates (depth sensors mark misses with NaN)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    return pts[np.all(np.isfinite(pts), axis=1)]


def voxel_downsample(points: np.ndarray, leaf: float) -> np.ndarray:
    """PCL's VoxelGrid: the points of each cubic leaf of edge `leaf` replaced by their centroid."""
    if len(points) == 0:
        return points.reshape(0, 3)
    keys = np.floor(points / leaf).astype(np.int64)
    keys -= keys.min(axis=0)
    span = keys.max(axis=0) + 1
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]
    _, inverse, counts = np.unique(flat, return_inverse=True, return_counts=True)
    sums = np.stack([np.bincount(inverse, weights=points[:, d], minlength=len(counts)) for d in range(3)], axis=1)
    return sums / counts[:, None]


def statistical_inliers(points: np.ndarray, neighbours: int, std_multiplier: float) -> np.ndarray:
    """PCL's StatisticalOutlierRemoval: True for points whose mean distance to their `neighbours`
    nearest points is within the mean of those distances plus `std_multiplier` standard deviations."""
    if len(points) <= neighbours:
        return np.ones(len(points), dtype=bool)
    # an unbalanced tree builds twice as fast and answers as fast on surface samples
    tree = cKDTree(points, balanced_tree=False, compact_nodes=False)
    distances, _ = tree.query(points, k=neighbours + 1, workers=-1)
    mean = distances[:, 1:].mean(axis=1)  # the first neighbour is the point itself
    return mean <= mean.mean() + std_multiplier * mean.std()
