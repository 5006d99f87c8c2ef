"""Distance tables of robot link pairs that depend on at most two joints (cached on disk).

Some link pairs sit a centimetre apart in most states (the UR upper arm over its base, the
forearm over wrist 2); sphere trees cannot clear them cheaply. Their relative pose depends on
one or two joints only, so their exact (FCL) distance is tabulated once over those joints, on
a periodic grid. Moving a joint k by delta moves the pair apart or together by at most
lever_k * |delta|, so each table entry stores the distance at its grid node minus what half a
cell can change: a certified lower bound over the whole cell. A state whose cell bound is
positive is free for that pair without any other test.
"""

from __future__ import annotations

import hashlib
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.cache import cache_dir

log = logging.getLogger(__name__)

#: a pair is tabulated when its median sampled distance is below this (m): farther pairs are
#: cleared by the sphere trees near the root already
NEAR = 0.03
#: the grid makes half a cell cost at most this share of the median distance ...
LOSS_SHARE = 0.5
#: ... within these grid sizes per joint (one-joint, two-joint tables)
MAX_NODES = {0: 1, 1: 1024, 2: 128}
SAMPLES = 24
VERSION = 1
_LOADED: dict[str, PairTable | None] = {}  # tables (or "not near") by key, for this process


@dataclass(frozen=True)
class PairTable:
    """Certified lower bounds of a pair's distance over the cells of a grid on its joints."""

    joints: tuple[int, ...]  # chain joint indices the pair's relative pose depends on (0-2)
    lower: np.ndarray  # angle of the first grid node, per joint
    step: float  # rad between nodes (2 pi / size)
    size: int  # nodes per joint
    bound: np.ndarray  # float32, (size,) * len(joints)

    def certified(self, q: np.ndarray) -> np.ndarray:
        """The cell bound (m) at configurations q (S, dof)."""
        index = np.zeros(len(q), dtype=np.int64)
        for k, j in enumerate(self.joints):
            cell = np.floor((q[:, j] - self.lower[k]) / self.step + 0.5).astype(np.int64) % self.size
            index = index * self.size + cell
        return self.bound.reshape(-1)[index]


def grid_size(joints: tuple[int, ...], levers: np.ndarray, median_distance: float) -> int:
    """Nodes per joint so that half a cell moves the pair by at most LOSS_SHARE of its distance."""
    if not joints:
        return 1
    loss = LOSS_SHARE * max(median_distance, 1e-3)
    need = math.ceil(math.pi * float(np.sum(levers)) / loss)
    return int(np.clip(need, 16, MAX_NODES[len(joints)]))


def pair_table(
    distance: Callable[[np.ndarray], np.ndarray],
    joints: tuple[int, ...],
    levers: np.ndarray,
    samples: np.ndarray,
    key: str,
) -> PairTable | None:
    """The pair's table over `joints`, or None when the pair is not near enough to need one.

    `distance(states) -> (S,)` gives the pair's exact distance; `samples` are the states its
    nearness is judged on. Both outcomes are cached under `key`, so this runs once per robot.
    """
    if key in _LOADED:  # every checker of a robot asks again: answer from memory
        return _LOADED[key]
    path = cache_dir("pair_tables") / f"{key}.npy"
    if path.exists():
        try:
            bound = np.load(path)
            _LOADED[key] = _table(joints, bound) if bound.size else None
            return _LOADED[key]
        except (OSError, ValueError) as exc:
            log.warning("unreadable pair table %s (%s): building it again", path, exc)
    median = float(np.median(distance(samples)))
    bound = np.zeros(0, dtype=np.float32)
    if 0.0 < median < NEAR:
        size = grid_size(joints, levers, median)
        lower, step = _grid(joints, size)
        axes = [lower[k] + step * np.arange(size) for k in range(len(joints))]
        states = np.zeros((size ** len(joints), samples.shape[1]))
        if joints:
            nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(joints))
            states[:, list(joints)] = nodes
        loss = 0.5 * step * float(np.sum(levers)) if joints else 0.0
        # a contact gives a negative distance: those cells are never certified
        bound = (distance(states) - loss).astype(np.float32).reshape((size,) * len(joints))
        bound = np.nextafter(bound, np.float32(-np.inf))  # float32 rounding never raises a bound
        log.info("pair table over joints %s: %d nodes, %.1f %% certified", joints, bound.size, 100 * np.mean(bound > 0))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npy")
        np.save(tmp, bound)
        tmp.replace(path)
    except OSError as exc:
        log.warning("cannot cache a pair table in %s: %s", path, exc)
    _LOADED[key] = _table(joints, bound) if bound.size else None
    return _LOADED[key]


def _grid(joints: tuple[int, ...], size: int) -> tuple[np.ndarray, float]:
    """First node angle per joint and the step: nodes cover one turn around zero."""
    return np.full(len(joints), -math.pi), 2.0 * math.pi / size


def _table(joints: tuple[int, ...], bound: np.ndarray) -> PairTable:
    size = bound.shape[0] if joints else 1
    lower, step = _grid(joints, size)
    return PairTable(joints, lower, step, size, bound)


def table_key(*parts: bytes | str) -> str:
    """A cache key from the pair's geometry, its relative poses and the grid."""
    digest = hashlib.sha256(f"pair-table v{VERSION}".encode())
    for part in parts:
        digest.update(part if isinstance(part, bytes) else part.encode())
    return digest.hexdigest()[:32]
