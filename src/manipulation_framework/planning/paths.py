"""Joint-space polylines: length and dense resampling (whether each edge passes a motion check:
`collision.path_free`)."""

from __future__ import annotations

import math

import numpy as np


def segment_lengths(path: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """The Euclidean lengths (M - 1,) of the segments of a (M, dof) path, each joint's change times
    its weight (`KinematicChain.distance_weights`; None: all 1)."""
    steps = np.diff(path, axis=0)
    return np.linalg.norm(steps if weights is None else steps * weights, axis=1)


def path_length(path: np.ndarray, weights: np.ndarray | None = None) -> float:
    """Sum of the segments' lengths (`segment_lengths`) of a (M, dof) path (0 for fewer than 2 points)."""
    return float(np.sum(segment_lengths(path, weights))) if len(path) >= 2 else 0.0


def densify(path: np.ndarray, resolution: float) -> np.ndarray:
    """The path's states with every segment split so no joint moves more than `resolution` per step."""
    states = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, math.ceil(float(np.max(np.abs(b - a))) / resolution))
        states.append(a + (np.arange(1, n + 1) / n)[:, None] * (b - a))
    return np.concatenate(states)
