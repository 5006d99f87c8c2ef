"""Distance tables of robot link pairs that depend on at most two joints (cached on disk).

Some link pairs sit a centimetre apart in most states (the UR upper arm over its base, the
forearm over wrist 2); sphere trees cannot clear them cheaply. Their relative pose depends on
one or two joints only, so their exact (FCL) distance is tabulated once over those joints, on
a periodic grid. Moving a joint k by delta moves the pair apart or together by at most
lever_k * |delta|, so at a configuration q the nearest node's distance minus
sum_k lever_k * |q_k - node_k| is a certified lower bound. Cells where that bound can reach
zero are tabulated again on a 4x finer grid of their own. A state whose bound is positive
is free for that pair without any other test. Nodes in contact keep a witness, two
intersecting triangles: nearby states in contact are very often in contact there too, so
one triangle test settles them.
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
#: sub-nodes per joint in a refined cell
SUB = 4
SAMPLES = 24
VERSION = 5
_ARRAYS = ("node", "block", "fine", "witness", "fine_witness")
_LOADED: dict[str, PairTable | None] = {}  # tables (or "not near") by key, for this process


@dataclass(frozen=True)
class PairTable:
    """Lower bounds of a pair's distance at the nodes of a grid on its joints, refined where needed."""

    joints: tuple[int, ...]  # chain joint indices the pair's relative pose depends on (0-2)
    levers: np.ndarray  # m per rad: how fast each joint can change the pair's distance
    lower: np.ndarray  # angle of the first grid node, per joint
    step: float  # rad between nodes (2 pi / size)
    size: int  # nodes per joint
    node: np.ndarray  # float32 (size,) * n: distance at each node (never above the exact one)
    block: np.ndarray  # int32 (size,) * n: row of `fine` refining the node's cell, -1 none
    fine: np.ndarray  # float32 (blocks, SUB ** n): distances at the sub-nodes of refined cells
    witness: np.ndarray  # int64 like `node`: intersecting triangles (a << 32 | b) at contact nodes, -1
    fine_witness: np.ndarray  # int64 like `fine`

    def certified(self, q: np.ndarray) -> np.ndarray:
        """A lower bound (m) of the pair's distance at configurations q (S, dof)."""
        index = np.zeros(len(q), dtype=np.int64)
        sub = np.zeros(len(q), dtype=np.int64)
        coarse_loss = np.zeros(len(q))
        fine_loss = np.zeros(len(q))
        for k, j in enumerate(self.joints):
            f = (q[:, j] - self.lower[k]) / self.step
            nearest = np.floor(f + 0.5)
            u = f - nearest  # in [-0.5, 0.5): offset from the node, in cells
            index = index * self.size + nearest.astype(np.int64) % self.size
            cell = np.minimum(np.floor((u + 0.5) * SUB), SUB - 1)
            sub = sub * SUB + cell.astype(np.int64)
            coarse_loss += self.levers[k] * self.step * np.abs(u)
            fine_loss += self.levers[k] * self.step * np.abs(u - (-0.5 + (cell + 0.5) / SUB))
        bound = self.node.reshape(-1)[index] - coarse_loss
        block = self.block.reshape(-1)[index]
        refined = block >= 0
        if self.fine.size:
            fine = self.fine[block[refined], sub[refined]] - fine_loss[refined]
            bound[refined] = np.maximum(bound[refined], fine)
        return bound


def grid_size(joints: tuple[int, ...], levers: np.ndarray, median_distance: float) -> int:
    """Nodes per joint so that half a cell moves the pair by at most LOSS_SHARE of its distance."""
    if not joints:
        return 1
    loss = LOSS_SHARE * max(median_distance, 1e-3)
    need = math.ceil(math.pi * float(np.sum(levers)) / loss)
    return int(np.clip(need, 16, MAX_NODES[len(joints)]))


def _round_down(distance: np.ndarray) -> np.ndarray:
    """float32 distances that are never above the float64 ones."""
    return np.nextafter(distance.astype(np.float32), np.float32(-np.inf))


Measure = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def pair_table(
    measure: Measure, joints: tuple[int, ...], levers: np.ndarray, samples: np.ndarray, key: str
) -> PairTable | None:
    """The pair's table over `joints`, or None when the pair is not near enough to need one.

    `measure(states) -> (distance, witness)` gives, per state, the pair's exact distance
    (<= 0 in contact) and, in contact, two intersecting triangles (else -1); `samples`
    are the states its nearness is judged on. Both outcomes are cached under `key`, so this
    runs once per robot.
    """
    if key in _LOADED:  # every checker of a robot asks again: answer from memory
        return _LOADED[key]
    path = cache_dir("pair_tables") / f"{key}.npz"
    if path.exists():
        try:
            with np.load(path) as data:
                arrays = {name: data[name] for name in _ARRAYS}
            _LOADED[key] = _table(joints, levers, **arrays) if arrays["node"].size else None
            return _LOADED[key]
        except (OSError, ValueError, KeyError) as exc:
            log.warning("unreadable pair table %s (%s): building it again", path, exc)
    median = float(np.median(measure(samples)[0]))
    arrays = {name: np.zeros(0) for name in _ARRAYS}
    if 0.0 < median < NEAR:
        arrays = _tabulate(measure, joints, levers, samples.shape[1], grid_size(joints, levers, median))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, **arrays)
        tmp.replace(path)
    except OSError as exc:
        log.warning("cannot cache a pair table in %s: %s", path, exc)
    _LOADED[key] = _table(joints, levers, **arrays) if arrays["node"].size else None
    return _LOADED[key]


def _tabulate(
    measure: Measure, joints: tuple[int, ...], levers: np.ndarray, dof: int, size: int
) -> dict[str, np.ndarray]:
    """Node distances and witnesses on the grid, and the same at sub-nodes of the cells where the
    bound can reach zero."""
    lower, step = _grid(joints, size)
    n = len(joints)

    def at(offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # at grid coordinates (k, n), in cells
        states = np.zeros((len(offsets), dof))
        states[:, list(joints)] = lower + step * offsets
        distance, witness = measure(states)
        return _round_down(distance), witness.astype(np.int64)

    if not n:  # the pair is rigid: one distance
        node, witness = at(np.zeros((1, 0)))
        return {
            "node": node.reshape(()),
            "block": np.full((), -1, np.int32),
            "fine": np.zeros((0, 1), np.float32),
            "witness": witness.reshape(()),
            "fine_witness": np.zeros((0, 1), np.int64),
        }
    shape = (size,) * n
    nodes = np.stack(np.meshgrid(*[np.arange(size)] * n, indexing="ij"), axis=-1).reshape(-1, n)
    node, witness = at(nodes.astype(float))
    # cells in contact are refined too: their sub-nodes' witnesses cover them better (and cost
    # no FCL call: the kernel finds the contact)
    worst = node - 0.5 * step * float(np.sum(levers))  # the bound at a cell's corner
    refine = np.nonzero(worst <= 0)[0]
    block = np.full(node.size, -1, dtype=np.int32)
    block[refine] = np.arange(len(refine))
    subs = np.stack(np.meshgrid(*[np.arange(SUB)] * n, indexing="ij"), axis=-1).reshape(-1, n)
    within = -0.5 + (subs + 0.5) / SUB  # sub-node offsets from the cell's node, in cells
    fine, fine_witness = at((nodes[refine][:, None, :] + within[None, :, :]).reshape(-1, n))
    log.info(
        "pair table over joints %s: %d nodes, %d refined cells, %.1f %% of nodes free",
        joints,
        node.size,
        len(refine),
        100 * np.mean(node > 0),
    )
    return {
        "node": node.reshape(shape),
        "block": block.reshape(shape),
        "fine": fine.reshape(len(refine), SUB**n),
        "witness": witness.reshape(shape),
        "fine_witness": fine_witness.reshape(len(refine), SUB**n),
    }


def _grid(joints: tuple[int, ...], size: int) -> tuple[np.ndarray, float]:
    """First node angle per joint and the step: nodes cover one turn around zero."""
    return np.full(len(joints), -math.pi), 2.0 * math.pi / size


def _table(joints: tuple[int, ...], levers: np.ndarray, **arrays: np.ndarray) -> PairTable:
    size = arrays["node"].shape[0] if joints else 1
    lower, step = _grid(joints, size)
    return PairTable(joints, np.asarray(levers, dtype=float), lower, step, size, **arrays)


def table_key(*parts: bytes | str) -> str:
    """A cache key from the pair's geometry, its relative poses and the grid."""
    digest = hashlib.sha256(f"pair-table v{VERSION}".encode())
    for part in parts:
        digest.update(part if isinstance(part, bytes) else part.encode())
    return digest.hexdigest()[:32]
