"""Path shortening: greedy vertex removal, then random shortcuts between points on the path."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

MotionCheck = Callable[[np.ndarray, np.ndarray], bool]


def reduce_vertices(path: np.ndarray, valid: MotionCheck) -> np.ndarray:
    """From each kept waypoint, jump to the farthest later waypoint reachable in a straight line."""
    kept = [0]
    while kept[-1] < len(path) - 1:
        i = kept[-1]
        j = len(path) - 1
        while j > i + 1 and not valid(path[i], path[j]):
            j -= 1
        kept.append(j)
    return path[kept]


#: a shortcut must shorten the path by at least this share of its length to count as progress
MIN_GAIN = 0.005


def random_shortcuts(path: np.ndarray, valid: MotionCheck, rng: np.random.Generator, deadline: float) -> np.ndarray:
    """Join random points of two different segments when the straight line between them is free.

    Stops at the deadline or after 2 x (waypoints) tries in a row without a gain of MIN_GAIN
    of the path length (smaller gains are not worth their edge checks).
    """
    path = path.copy()
    failures = 0
    while len(path) > 2 and failures < 2 * len(path) and time.perf_counter() < deadline:
        i, j = sorted(rng.choice(len(path) - 1, size=2, replace=False))
        a = path[i] + rng.uniform() * (path[i + 1] - path[i])
        b = path[j] + rng.uniform() * (path[j + 1] - path[j])
        old = (
            np.linalg.norm(a - path[i + 1])
            + np.sum(np.linalg.norm(np.diff(path[i + 1 : j + 1], axis=0), axis=1))
            + np.linalg.norm(path[j] - b)
        )
        length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
        gain = old - np.linalg.norm(b - a)
        # the pieces kept of segments i and j are checked too: their samples differ from the
        # samples the whole segments passed with
        if gain > max(1e-6, MIN_GAIN * length) and valid(a, b) and valid(path[i], a) and valid(b, path[j + 1]):
            path = np.concatenate([path[: i + 1], [a, b], path[j + 1 :]])
            failures = 0
        else:
            failures += 1
    return path


def shorten(path: np.ndarray, valid: MotionCheck, budget: float, seed: int | None = None) -> np.ndarray:
    """Greedy vertex removal, then random shortcuts until `budget` seconds pass or no gain is found."""
    deadline = time.perf_counter() + budget
    path = reduce_vertices(path, valid)
    path = random_shortcuts(path, valid, np.random.default_rng(seed), deadline)
    return reduce_vertices(path, valid)
