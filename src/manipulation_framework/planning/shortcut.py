"""Path shortening: greedy vertex removal, then random shortcuts between points on the path."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from .paths import segment_lengths

MotionCheck = Callable[[np.ndarray, np.ndarray], bool]
#: (p, q, u) -> u snapped to a sample of p -> q, and whether the pieces before and after it are
#: sampled at the edge's own samples (EdgeCheck.snap)
Snap = Callable[[np.ndarray, np.ndarray, float], tuple[float, bool, bool]]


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
    snap: Snap | None = None,
    weights: np.ndarray | None = None,
) -> np.ndarray:
    """Join random points of two different segments when the straight line between them is free
    and shorter (lengths weighted by `weights`, as `path_length`).

    Stops at the deadline or after 2 x (waypoints) tries in a row without a gain of MIN_GAIN
    of the path length (smaller gains are not worth their edge checks). With the edge check's
    `snap`, the points are taken at samples of their segments: the pieces kept of them are then
    sampled exactly as the segments were and need no check of their own.
    """
    path = path.copy()
    failures, lengths = 0, segment_lengths(path, weights)
    length = float(lengths.sum())
    while len(path) > 2 and failures < 2 * len(path) and time.perf_counter() < deadline:
        i, j = int(rng.integers(len(path) - 1)), int(rng.integers(len(path) - 2))
        j += j >= i  # two different segments
        i, j = min(i, j), max(i, j)
        ua, head_a, tail_a = _snapped(snap, path[i], path[i + 1], rng.uniform())
        ub, head_b, tail_b = _snapped(snap, path[j], path[j + 1], rng.uniform())
        a = path[i] + ua * (path[i + 1] - path[i])
        b = path[j] + ub * (path[j + 1] - path[j])
        # the pieces replaced are straight: their lengths are shares of their segments'
        old = (1.0 - ua) * lengths[i] + float(lengths[i + 1 : j].sum()) + ub * lengths[j]
        gain = old - float(segment_lengths(np.stack([a, b]), weights)[0])
        # the pieces kept of segments i and j must pass too: sampled anew, a piece's samples
        # differ from the samples its whole segment passed with (unless they are the same)
        if (
            gain > max(1e-6, MIN_GAIN * length)
            and valid(a, b)
            and (head_a or valid(path[i], a))
            and (tail_b or valid(b, path[j + 1]))
        ):
            if head_a:
                valid.cover(path[i], a)
            if tail_b:
                valid.cover(b, path[j + 1])
            path = np.concatenate([path[: i + 1], [a, b], path[j + 1 :]])
            failures, lengths = 0, segment_lengths(path, weights)
            length = float(lengths.sum())
        else:
            failures += 1
    return path


def _snapped(snap: Snap | None, p: np.ndarray, q: np.ndarray, u: float) -> tuple[float, bool, bool]:
    return (u, False, False) if snap is None else snap(p, q, u)


def shorten(
    path: np.ndarray,
    valid: MotionCheck,
    budget: float,
    seed: int | None = None,
    snap: Snap | None = None,
    weights: np.ndarray | None = None,
) -> np.ndarray:
    """Greedy vertex removal, then random shortcuts (lengths weighted by `weights`) until `budget`
    seconds pass or no gain is found."""
    deadline = time.perf_counter() + budget
    if not isinstance(valid, RememberedEdges):
        valid = RememberedEdges(valid)  # the second vertex pass repeats most of the first one's checks
    path = reduce_vertices(path, valid)
    path = random_shortcuts(path, valid, np.random.default_rng(seed), deadline, snap, weights)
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
