"""Distance tables of robot link pairs that depend on at most two joints (cached on disk).

Some link pairs sit a centimetre apart in most states (the UR upper arm over its base, the
forearm over wrist 2); sphere trees cannot clear them cheaply. Their relative pose depends on
one or two joints only, so their exact (FCL) distance is tabulated once over those joints, on
a periodic grid. Moving a joint k by delta moves the pair apart or together by at most
lever_k * |delta|, so at a configuration q the nearest node's distance minus
sum_k lever_k * |q_k - node_k| is a certified lower bound. Cells where that bound can reach
zero are tabulated again on a 4x finer grid of their own, and the free ones among those
sub-cells once more (levels). A state whose bound is positive is free for that pair without
any other test. Nodes in contact keep a witness, two intersecting triangles: nearby states in
contact are very often in contact there too, so one triangle test settles them. A pair over
three joints can be tabulated over two of them with the solid its outer link sweeps about the
third (`swept.py`).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..runtime.cache import array_bytes, byte_arrays, cache_dir, cached, content_key

log = logging.getLogger(__name__)

#: m: a pair this close in enough of its sampled states is near (`pair_table`; `table_build` asks a
#: tenth of a sweep's states, and for a link pair a fifth within a wider 5 cm): farther pairs are
#: cleared by the sphere trees near the root already
NEAR = 0.03
#: the grid makes half a cell cost at most this share of the distance that made the pair near ...
LOSS_SHARE = 0.5
#: ... within these grid sizes per joint (one-joint, two-joint tables)
MAX_NODES = {0: 1, 1: 1024, 2: 128}
#: sub-nodes per joint in a refined cell
SUB = 4
#: grid levels: the grid, its refined cells, and their refined free sub-cells
LEVELS = 3
#: levels below which cells in contact are refined too (their sub-nodes' witnesses cover them
#: better); deeper, only free cells are: free states near contact there are what FCL is asked
REFINE_CONTACT_BELOW = 1
#: the code a table's entries depend on: an edit to it is a new key (runtime/cache.content_key)
SOURCES = tuple(
    Path(__file__).with_name(name)
    for name in (
        "pair_tables.py",
        "table_build.py",
        "assembly.py",
        "exact.py",
        "swept.py",
        "sphere_trees.py",
        "sphere_kernel.c",
    )
)
# tables (or "not near") by key and the joints they are read at, for this process: one cached table
# serves an arm as a group of its own and as a branch of a group of groups, at that group's joint indices
_LOADED: dict[tuple[str, tuple[int, ...]], PairTable | None] = {}


@dataclass(frozen=True)
class PairTable:
    """Lower bounds of a pair's distance at the nodes of a grid on its joints, refined where needed.

    Level 0 is the grid itself, arrays shaped (size,) * n; level L > 0 has one row of SUB ** n
    sub-nodes per refined cell of level L - 1, arrays shaped (rows, SUB ** n).
    """

    joints: tuple[int, ...]  # chain joint indices the pair's relative pose depends on (0-2)
    levers: np.ndarray  # m per rad: how fast each joint can change the pair's distance
    lower: np.ndarray  # angle of the first grid node, per joint
    step: float  # rad between nodes (2 pi / size)
    size: int  # nodes per joint
    distance: tuple[np.ndarray, ...]  # float32 per level: distance at each node (never above the exact one)
    child: tuple[np.ndarray, ...]  # int32 per level: row of the next level refining the node's cell, -1 none
    witness: tuple[np.ndarray, ...]  # int64 per level: intersecting triangles (a << 32 | b) at contact nodes, -1

    def certified(self, q: np.ndarray) -> np.ndarray:
        """A lower bound (m) of the pair's distance at configurations q (S, dof)."""
        index = np.zeros(len(q), dtype=np.int64)
        loss = np.zeros(len(q))
        offsets = []
        for k, j in enumerate(self.joints):
            f = (q[:, j] - self.lower[k]) / self.step
            nearest = np.floor(f + 0.5)
            offsets.append(f - nearest)  # in [-0.5, 0.5): offset from the node, in cells
            index = index * self.size + nearest.astype(np.int64) % self.size
            loss += self.levers[k] * self.step * np.abs(offsets[-1])
        bound = self.distance[0].reshape(-1)[index] - loss
        row = self.child[0].reshape(-1)[index]
        scale = self.step
        for level in range(1, len(self.distance)):
            scale /= SUB
            sub = np.zeros(len(q), dtype=np.int64)
            loss = np.zeros(len(q))
            for k in range(len(self.joints)):
                cell = np.clip(np.floor((offsets[k] + 0.5) * SUB), 0, SUB - 1)
                offsets[k] = (offsets[k] + 0.5) * SUB - cell - 0.5
                sub = sub * SUB + cell.astype(np.int64)
                loss += self.levers[k] * scale * np.abs(offsets[k])
            refined = row >= 0
            entry = row[refined] * SUB ** len(self.joints) + sub[refined]
            bound[refined] = np.maximum(bound[refined], self.distance[level].reshape(-1)[entry] - loss[refined])
            following = np.full(len(q), -1, dtype=np.int64)
            following[refined] = self.child[level].reshape(-1)[entry]
            row = following
        return bound


def grid_size(joints: tuple[int, ...], levers: np.ndarray, typical_distance: float) -> int:
    """Nodes per joint so that half a cell moves the pair by at most LOSS_SHARE of its distance."""
    if not joints:
        return 1
    loss = LOSS_SHARE * max(typical_distance, 1e-3)
    need = math.ceil(math.pi * float(np.sum(levers)) / loss)
    return int(np.clip(need, 16, MAX_NODES[len(joints)]))


def _round_down(distance: np.ndarray) -> np.ndarray:
    """float32 distances that are never above the float64 ones."""
    return np.nextafter(distance.astype(np.float32), np.float32(-np.inf))


Measure = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def pair_table(
    measure: Measure,
    joints: tuple[int, ...],
    levers: np.ndarray,
    samples: np.ndarray,
    key: str,
    near_share: float,
    near: float = NEAR,
) -> PairTable | None:
    """The pair's table over `joints`, or None when the pair is not near enough to need one.

    `measure(states) -> (distance, witness)` gives, per state, the pair's exact distance
    (<= 0 in contact) and, in contact, two intersecting triangles (else -1); `samples`
    are the states its nearness is judged on: the pair is near when at least `near_share`
    of them are closer than `near` (and the pair is not in contact in as many). Both outcomes
    are cached under `key` (checksum and load test, `runtime/cache.py`: a damaged file is logged
    and rebuilt once), so this runs once per robot.
    """
    memo = (key, tuple(joints))
    if memo in _LOADED:  # every checker of a robot asks again: answer from memory
        return _LOADED[memo]

    def build() -> dict[str, np.ndarray]:
        typical = float(np.quantile(measure(samples)[0], near_share))
        if 0.0 < typical < near:
            return _tabulate(measure, joints, levers, samples.shape[1], grid_size(joints, levers, typical))
        return {"near": np.zeros(0)}  # "not near": no levels

    def load(data: bytes) -> dict[str, np.ndarray]:  # the load test: the arrays make a table
        arrays = byte_arrays(data)
        _table(joints, levers, arrays)
        return arrays

    arrays = cached(cache_dir("pair_tables") / f"{key}.arrays", load, build, array_bytes)
    _LOADED[memo] = _table(joints, levers, arrays)
    return _LOADED[memo]


def _tabulate(
    measure: Measure, joints: tuple[int, ...], levers: np.ndarray, dof: int, size: int
) -> dict[str, np.ndarray]:
    """Each level's node distances, witnesses and refining rows: the grid, then the sub-nodes of
    the cells where the bound can reach zero, level by level."""
    lower, step = _grid(joints, size)
    n = len(joints)

    def at(offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # at grid coordinates (k, n), in cells
        states = np.zeros((len(offsets), dof))
        states[:, list(joints)] = lower + step * offsets
        distance, witness = measure(states)
        return _round_down(distance), witness.astype(np.int64)

    shape = (size,) * n
    centres = _lattice(size, n).astype(float)
    within = -0.5 + (_lattice(SUB, n) + 0.5) / SUB  # sub-node offsets from the cell's node, in its width
    arrays: dict[str, np.ndarray] = {}
    cell = 1.0  # cell width of the level, in grid cells
    for level in range(LEVELS):
        distance, witness = at(centres)
        worst = distance - 0.5 * cell * step * float(np.sum(levers))  # the bound at a cell's corner
        refine = worst <= 0
        if level >= REFINE_CONTACT_BELOW:
            refine &= distance > 0
        if level == LEVELS - 1 or not n:
            refine[:] = False
        rows = np.nonzero(refine)[0]
        child = np.full(len(distance), -1, dtype=np.int32)
        child[rows] = np.arange(len(rows))
        level_shape = shape if level == 0 else (-1, SUB**n)
        arrays[f"distance{level}"] = distance.reshape(level_shape)
        arrays[f"witness{level}"] = witness.reshape(level_shape)
        arrays[f"child{level}"] = child.reshape(level_shape)
        log.info(
            "pair table over joints %s, level %d: %d nodes, %.1f %% free, %d cells refined",
            joints,
            level,
            len(distance),
            100 * np.mean(distance > 0),
            len(rows),
        )
        if not len(rows):
            break
        centres = (centres[rows][:, None, :] + cell * within[None, :, :]).reshape(-1, n)
        cell /= SUB
    return arrays


def _lattice(k: int, n: int) -> np.ndarray:
    """The points of {0 .. k-1} ** n, (k ** n, n), the last coordinate fastest."""
    if not n:
        return np.zeros((1, 0), dtype=int)
    return np.stack(np.meshgrid(*[np.arange(k)] * n, indexing="ij"), axis=-1).reshape(-1, n)


def _grid(joints: tuple[int, ...], size: int) -> tuple[np.ndarray, float]:
    """First node angle per joint and the step: nodes cover one turn around zero."""
    return np.full(len(joints), -math.pi), 2.0 * math.pi / size


def _table(joints: tuple[int, ...], levers: np.ndarray, arrays: dict[str, np.ndarray]) -> PairTable | None:
    """The table of the cached arrays, None for a pair cached as not near."""
    if "distance0" not in arrays:
        return None
    levels = sum(1 for name in arrays if name.startswith("distance"))
    size = arrays["distance0"].shape[0] if joints else 1
    lower, step = _grid(joints, size)
    per_level = {kind: tuple(arrays[f"{kind}{k}"] for k in range(levels)) for kind in ("distance", "child", "witness")}
    return PairTable(joints, np.asarray(levers, dtype=float), lower, step, size, **per_level)


def table_key(*parts: bytes | str) -> str:
    """A cache key from the pair's geometry, its relative poses and the grid, and the code that
    builds tables."""
    return content_key("pair-table", *parts, sources=SOURCES)
