"""Path shortening: collinear waypoints joined, greedy vertex removal, then random shortcuts
between points on the path.

The edge check is certified (decision 99): an edge it passes is free in the continuum, not only
at its samples. So a piece of a free edge is free, and so is the union of two free edges on one
line: neither needs a check of its own, and both are entered into the memory of checked edges
(`RememberedEdges.cover`), so that the plan's final check of the path does not repeat them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from ..collision.edges import path_free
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
            valid.cover(a, c, (a, b), (b, c))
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


#: what a memory of checked edges knows of an edge (`RememberedEdges`)
BLOCKED, SCREENED, FREE = 0, 1, 2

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
    w = np.ones(path.shape[1]) if weights is None else np.asarray(weights, dtype=float)
    failures, lengths = 0, segment_lengths(path, weights)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])  # path length up to each waypoint
    draws = _Draws(rng)
    while len(path) > 2 and failures < 2 * len(path) and time.perf_counter() < deadline:
        i, j, ua, ub = draws.next(len(path))
        a = path[i] + ua * (path[i + 1] - path[i])
        b = path[j] + ub * (path[j + 1] - path[j])
        # the pieces replaced are straight: their lengths are shares of their segments'
        old = cumulative[j] - cumulative[i] - ua * lengths[i] + ub * lengths[j]
        step = (b - a) * w
        gain = old - math.sqrt(float(step @ step))
        if gain > max(1e-6, MIN_GAIN * cumulative[-1]) and valid(a, b):
            valid.cover(path[i], a, (path[i], path[i + 1]))
            valid.cover(b, path[j + 1], (path[j], path[j + 1]))
            path = np.concatenate([path[: i + 1], [a, b], path[j + 1 :]])
            failures, lengths = 0, segment_lengths(path, weights)
            cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
        else:
            failures += 1
    return path


class _Draws:
    """The random shortcuts' draws, taken from `rng` in blocks (one call each, not four per try):
    two different segments (i < j) of a path of `waypoints` and a point on each."""

    BLOCK = 64

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng, self._k, self._block = rng, self.BLOCK, np.empty((0, 4))

    def next(self, waypoints: int) -> tuple[int, int, float, float]:
        if self._k == self.BLOCK:
            self._block, self._k = self._rng.random((self.BLOCK, 4)), 0
        u, v, ua, ub = self._block[self._k].tolist()
        self._k += 1
        i = int(u * (waypoints - 1))
        j = int(v * (waypoints - 2))
        j += j >= i  # two different segments
        return min(i, j), max(i, j), ua, ub


def shorten(
    path: np.ndarray,
    valid: MotionCheck,
    budget: float,
    seed: int | None = None,
    weights: np.ndarray | None = None,
    reduced: bool = False,
) -> np.ndarray:
    """Collinear waypoints joined and greedy vertex removal (skipped when `reduced`: the planner
    did both), then random shortcuts (lengths weighted by `weights`) until `budget` seconds pass
    or no gain is found; `valid` must be a certified edge check (module docstring). When `valid`
    is a RememberedEdges with a screen, shortcuts are taken on the screen and the edges kept are
    certified at the end; where one fails, the passes run again with the same draws, and that
    edge is refused."""
    deadline = time.perf_counter() + budget
    if not isinstance(valid, RememberedEdges):
        valid = RememberedEdges(valid)  # the second vertex pass repeats most of the first one's checks
    screened = _Screened(valid)
    while True:
        short = _passes(path, screened, seed, deadline, weights, reduced)
        refused = valid.refused
        # nothing newly refused: no pass can do better (an edge of the given path is blocked, which
        # the caller's own check of the path reports)
        if path_free(valid, short) or valid.refused == refused:
            return short


def _passes(
    path: np.ndarray,
    valid: RememberedEdges | _Screened,
    seed: int | None,
    deadline: float,
    weights: np.ndarray | None,
    reduced: bool,
) -> np.ndarray:
    """The shortcutter's passes (`shorten`) over the edge check `valid`."""
    if not reduced:
        path = reduce_vertices(join_collinear(path, valid), valid)
    path = random_shortcuts(path, valid, np.random.default_rng(seed), deadline, weights)
    return reduce_vertices(path, valid)


class _Screened:
    """`edges` answering by its screen: the shortcutter's check when the kept edges are certified
    at the end."""

    def __init__(self, edges: RememberedEdges) -> None:
        self._edges = edges
        self.cover = edges.cover

    def __call__(self, a: np.ndarray, b: np.ndarray) -> bool:
        return self._edges.screened(a, b)


class RememberedEdges:
    """A motion check that answers an edge it has checked before (either way round) from memory.

    An edge checked at a fixed resolution is sampled at the same states in both directions, so
    one answer serves both. With a `screen` (`CompiledEdges.triaged`: 0 blocked, 1 free at the
    samples it looked at, 2 certified free), `screened` answers from it, and a piece of an edge
    only screened is as uncertain as that edge: certifying the piece certifies the edge it was
    cut from, so that an edge found blocked is never taken again (decision 117).
    """

    def __init__(self, valid: MotionCheck, screen: Callable[[np.ndarray, np.ndarray], int] | None = None) -> None:
        self._valid, self.screen = valid, screen
        self._level: dict[bytes, int] = {}  # edges checked or screened, and pieces of free ones
        self._origins: dict[bytes, tuple[bytes, ...]] = {}  # pieces of screened edges: those edges
        self._ends: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}  # the screened edges' ends
        self.refused = 0  # edges found blocked so far

    def __call__(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Is the edge a -> b free (certified)?"""
        key = a.tobytes() + b.tobytes()
        if key not in self._level and key in self._origins:
            return all(self._certified(k, *self._ends[k]) for k in self._origins[key])
        return self._certified(key, a, b)

    def screened(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Does the edge a -> b pass the screen (or a check made before)? Without a screen: `self(a, b)`."""
        if self.screen is None:
            return self(a, b)
        key = a.tobytes() + b.tobytes()
        level = self._level.get(key)
        if level is None and key in self._origins:
            level = min(self._level[k] for k in self._origins[key])
        if level is None:
            level = (BLOCKED, SCREENED, FREE)[self.screen(a, b)]
            self._remember(a, b, level)
            if level == SCREENED:
                self._ends[key] = (a, b)
        return level != BLOCKED

    def cover(self, a: np.ndarray, b: np.ndarray, *parts: tuple[np.ndarray, np.ndarray]) -> None:
        """Remember a -> b without a check: as a piece of the edges `parts` (on one line with it,
        covering it; parts never seen are the caller's path's, free), or free when none is named."""
        origins: set[bytes] = set()
        for p, q in parts:
            part = p.tobytes() + q.tobytes()
            level = self._level.get(part)
            if level == SCREENED:
                origins.add(part if part in self._ends else q.tobytes() + p.tobytes())
            elif level is None and part in self._origins:
                origins.update(self._origins[part])
        if origins:
            self._origins[a.tobytes() + b.tobytes()] = self._origins[b.tobytes() + a.tobytes()] = tuple(origins)
        else:
            self._remember(a, b, FREE)

    def _certified(self, key: bytes, a: np.ndarray, b: np.ndarray) -> bool:
        level = self._level.get(key)
        if level is None or level == SCREENED:
            level = FREE if self._valid(a, b) else BLOCKED
            self._remember(a, b, level)
        return level == FREE

    def _remember(self, a: np.ndarray, b: np.ndarray, level: int) -> None:
        self.refused += level == BLOCKED
        self._level[a.tobytes() + b.tobytes()] = level
        self._level[b.tobytes() + a.tobytes()] = level
