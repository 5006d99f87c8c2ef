"""Path shortening: collinear waypoints joined, greedy vertex removal, then random shortcuts
between points on the path.

The edge check is certified (decision 99): an edge it passes is free in the continuum, not only
at its samples. So a piece of a free edge is free, and so is the union of two free edges on one
line: neither needs a check of its own, and both are entered into the memory of checked edges
(`RememberedEdges.cover`), so that the plan's final check of the path does not repeat them.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from .paths import segment_lengths

MotionCheck = Callable[[np.ndarray, np.ndarray], bool]
#: rad: a waypoint this close to the line through its neighbours lies on it (the connect steps of
#: RRT-Connect put theirs on one line up to rounding, ~1e-15)
COLLINEAR = 1e-12


def join_collinear(path: np.ndarray, valid: RememberedEdges) -> np.ndarray:
    """The path without the waypoints that lie on the line between their neighbours (between
    them, not beyond), each joined edge covered in `valid`: it is the union of two free edges."""
    kept = [0]
    for k in range(1, len(path) - 1):
        a, b, c = path[kept[-1]], path[k], path[k + 1]
        chord = c - a
        u = float((b - a) @ chord) / max(float(chord @ chord), 1e-300)
        if 0.0 < u < 1.0 and float(np.max(np.abs(a + u * chord - b))) <= COLLINEAR:
            valid.cover(a, c)
        else:
            kept.append(k)
    kept.append(len(path) - 1)
    return path[kept]


def reduce_vertices(path: np.ndarray, valid: MotionCheck) -> np.ndarray:
    """From each kept waypoint, jump to the farthest later waypoint reachable in a straight line.

    Far edges are tried first: a blocked edge usually fails at its first samples, so walking
    back costs less than a binary search, whose middle edges pass and cost their full check.
    """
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


def random_shortcuts(
    path: np.ndarray,
    valid: RememberedEdges,
    rng: np.random.Generator,
    deadline: float,
    weights: np.ndarray | None = None,
) -> np.ndarray:
    """Join random points of two different segments when the straight line between them is free
    and shorter (lengths weighted by `weights`, as `path_length`); the pieces kept of the two
    segments are free as parts of them.

    Stops at the deadline or after 2 x (waypoints) tries in a row without a gain of MIN_GAIN
    of the path length (smaller gains are not worth their edge checks).
    """
    path = path.copy()
    failures, lengths = 0, segment_lengths(path, weights)
    length = float(lengths.sum())
    while len(path) > 2 and failures < 2 * len(path) and time.perf_counter() < deadline:
        i, j = int(rng.integers(len(path) - 1)), int(rng.integers(len(path) - 2))
        j += j >= i  # two different segments
        i, j = min(i, j), max(i, j)
        ua, ub = rng.uniform(), rng.uniform()
        a = path[i] + ua * (path[i + 1] - path[i])
        b = path[j] + ub * (path[j + 1] - path[j])
        # the pieces replaced are straight: their lengths are shares of their segments'
        old = (1.0 - ua) * lengths[i] + float(lengths[i + 1 : j].sum()) + ub * lengths[j]
        gain = old - float(segment_lengths(np.stack([a, b]), weights)[0])
        if gain > max(1e-6, MIN_GAIN * length) and valid(a, b):
            valid.cover(path[i], a)
            valid.cover(b, path[j + 1])
            path = np.concatenate([path[: i + 1], [a, b], path[j + 1 :]])
            failures, lengths = 0, segment_lengths(path, weights)
            length = float(lengths.sum())
        else:
            failures += 1
    return path


def shorten(
    path: np.ndarray,
    valid: MotionCheck,
    budget: float,
    seed: int | None = None,
    weights: np.ndarray | None = None,
) -> np.ndarray:
    """Collinear waypoints joined, greedy vertex removal, then random shortcuts (lengths weighted
    by `weights`) until `budget` seconds pass or no gain is found; `valid` must be a certified
    edge check (module docstring)."""
    deadline = time.perf_counter() + budget
    if not isinstance(valid, RememberedEdges):
        valid = RememberedEdges(valid)  # the second vertex pass repeats most of the first one's checks
    path = reduce_vertices(join_collinear(path, valid), valid)
    path = random_shortcuts(path, valid, np.random.default_rng(seed), deadline, weights)
    return reduce_vertices(path, valid)


class RememberedEdges:
    """A motion check that answers an edge it has checked before (either way round) from memory.

    An edge checked at a fixed resolution is sampled at the same states in both directions, so
    one answer serves both.
    """

    def __init__(self, valid: MotionCheck) -> None:
        self._valid = valid
        self._seen: dict[bytes, bool] = {}

    def __call__(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Is the edge a -> b free?"""
        free = self._seen.get(a.tobytes() + b.tobytes())
        if free is None:
            free = self._valid(a, b)
            self._remember(a, b, free)
        return free

    def cover(self, a: np.ndarray, b: np.ndarray) -> None:
        """Remember a -> b as free without a check: its samples are those of an edge found free."""
        self._remember(a, b, True)

    def _remember(self, a: np.ndarray, b: np.ndarray, free: bool) -> None:
        self._seen[a.tobytes() + b.tobytes()] = free
        self._seen[b.tobytes() + a.tobytes()] = free
