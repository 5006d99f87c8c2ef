"""A point cloud as numpy arrays: points, frame, stamp and the sensor's origin."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

_ONES = np.ones(3)


def finite_points(points: np.ndarray) -> np.ndarray:
    """The rows of an (N, 3) array with three finite coordinates (depth sensors mark misses with NaN);
    the array itself when all are."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    # a NaN or inf coordinate makes its row's sum non-finite: one product instead of 3N isfinite tests
    finite = np.isfinite(pts @ _ONES)
    if finite.all():
        return pts
    suspect = ~finite  # or a sum of finite coordinates overflowed: those rows are tested one by one
    finite[suspect] = np.isfinite(pts[suspect]).all(axis=1)
    return pts[finite]


@dataclass(frozen=True)
class PointCloud:
    """Points (N, 3) in `frame`, seen from `origin` (the sensor's position in the same frame)."""

    points: np.ndarray
    frame: str
    stamp: float = 0.0
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __len__(self) -> int:
        return len(self.points)

    def transformed(self, matrix: np.ndarray, frame: str) -> PointCloud:
        """The same cloud in `frame`, given `matrix` = frame <- self.frame."""
        rot, shift = matrix[:3, :3], matrix[:3, 3]
        return PointCloud(self.points @ rot.T + shift, frame, self.stamp, rot @ self.origin + shift)

    def with_points(self, points: np.ndarray) -> PointCloud:
        """The same frame, stamp and origin with other points."""
        return PointCloud(points, self.frame, self.stamp, self.origin)
