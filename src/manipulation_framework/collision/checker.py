"""Collision checking of one move group's states and edges against one world snapshot.

Exact answers come from python-fcl (`exact.py`). A compiled pre-check comes first, over many
states at once (sphere_kernel.c): conservative sphere trees of every moving body (leaves of a few
millimetres) against the obstacles' exact primitives, the sphere trees of static meshes, the
OctoMap's occupancy grid, and each other, with pair tables for near link pairs (`table_build.py`)
and exact triangle tests where they settle a pair. Pairs whose trees stay apart are free for
certain; only the pairs whose leaves touch are asked of FCL.

FCL alone: when the kernel library is unavailable (no C compiler, a failed build: see
`sphere_kernel.status()`), the checker gives the same answers from python-fcl, only slower, and
without pair tables (their contact witnesses come from the kernel); the edge check runs its
rounds in Python, and compiled planners, which need the C check, get NativeBuildError.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import fcl
import numpy as np

from ..robot.body import RobotBody
from ..robot.chain import KinematicChain
from ..runtime.native import NativeBuildError
from . import sphere_kernel
from .assembly import Assembly, Body, Obstacle, Pair, assemble
from .compiled_edges import CompiledEdges
from .edges import REFINE_NEAR_CONTACT, SPLIT_EDGES_FROM, EdgeCheck
from .exact import ExactQueries, homogeneous
from .kernel_build import kernel_model
from .kernel_model import KernelModel
from .pair_tables import PairTable
from .scene_view import SceneView
from .table_build import TableSet, build_tables


@dataclass(frozen=True)
class Contact:
    """Two named bodies in contact."""

    a: str
    b: str


@dataclass(frozen=True)
class PairInfo:
    """One checked pair, as the inspection API shows it: a moving body and a body or obstacle."""

    a: str
    b: str
    b_moves: bool  # b is a moving body too
    table: PairTable | None  # the pair table the kernel reads for it
    table_is_whole: bool  # False: the table's sweep leaves some leaves of the outer body to the kernel


@dataclass(frozen=True)
class Precheck:
    """The compiled pre-check's verdict on states, before FCL (inspection API)."""

    suspects: list[tuple[int, str, str]]  # (state, body, other): pairs whose leaves touch, for FCL
    colliding: np.ndarray  # (S,) in collision for certain (no suspects listed for these)
    near: np.ndarray  # (S,) passed near something: a leaf touched, or a table's clearance was small


class CollisionChecker:
    """Checks configurations of `chain` (the move group) in `state`; not shared between threads,
    except by the edge checks of one plan's racing searches (their FCL answers take turns)."""

    def __init__(self, body: RobotBody, state: SceneView, chain: KinematicChain) -> None:
        self.chain = chain
        self.state = state  # the world it checks in
        self._assembly: Assembly = assemble(body, state, chain)
        self._exact = ExactQueries(self._assembly)
        self._exact_lock = threading.Lock()  # FCL's objects are placed per query
        self._tables = TableSet()
        self._edge_checks: dict[tuple[float, int], EdgeCheck] = {}  # motion_valid's, kept
        self._kernel: KernelModel | None = None
        if not sphere_kernel.status().available:
            return  # FCL alone (module docstring)
        kernel, layout = kernel_model(self._assembly, state.octomap)
        self._tables = build_tables(self._assembly, self._exact, kernel, layout)  # the kernel finds witnesses
        self._kernel = self._tables.with_tables(kernel)
        self._kernel.struct()  # built here, not in the first check

    def warm(self) -> None:
        """Builds now what the first exact query would build (the bodies' FCL meshes: ~0.1 s for each
        finely meshed link), so that a node's first request does not wait for it."""
        self._exact.prepare()

    @property
    def uses_kernel(self) -> bool:
        """True when the compiled pre-check runs; False: FCL alone (the kernel library is unavailable)."""
        return self._kernel is not None

    @property
    def bodies(self) -> list[Body]:
        """The bodies the group moves: its links, and objects attached to them."""
        return self._assembly.bodies

    @property
    def obstacles(self) -> list[Obstacle]:
        """What stays put during a plan: world objects, links the group does not move, the OctoMap."""
        return self._assembly.obstacles

    def joint_frames(self, states: np.ndarray) -> np.ndarray:
        """Planning frame -> joint frames, (S, dof, 4, 4)."""
        return self._assembly.joint_frames(states)

    @property
    def body_pairs(self) -> list[tuple[int, int]]:
        """The pairs of moving bodies checked against each other, by index into `bodies`."""
        return self._assembly.body_pairs

    def motion_margins(self, q: np.ndarray, step: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """How far half of the joint step `step` can move each body from state q (B,), and each of
        `body_pairs` apart: the margins the compiled edge check certifies a sample at (None with FCL
        alone, whose rounds take the stretched-out bounds, `Assembly.margins`)."""
        return None if self._kernel is None else self._kernel.state_margins(q, step)

    # ---- public checks ---------------------------------------------------------------------
    def valid_states(self, states: np.ndarray, stop_at_first: bool = False) -> np.ndarray:
        """Collision-free mask (S,) for states (S, dof): exact, accelerated by the sphere trees
        (`stop_at_first`: states after the first colliding one are False, not examined)."""
        return self._classify(states, stop_at_first)[0]

    def clear_of(self, states: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
        """valid_states, and which states have every checked pair certified farther apart than
        `margin` (m; with FCL alone, none is)."""
        states = np.asarray(states, dtype=float).reshape(-1, self.chain.dof)
        if self._kernel is None:
            return self._exact.classify(states)[0], np.zeros(len(states), dtype=bool)
        bodies, pairs = len(self.bodies), len(self._assembly.body_pairs)
        valid, near = self._classify(states, margins=(np.full(bodies, margin), np.full(pairs, margin)))
        return valid, valid & ~near

    def is_valid(self, q: np.ndarray) -> bool:
        """True when configuration q is collision-free."""
        return bool(self.valid_states(q)[0])

    def contacts(self, q: np.ndarray) -> list[Contact]:
        """Every contact at configuration q, from FCL on all checked pairs (no sphere shortcut)."""
        frames = self.joint_frames(np.asarray(q, dtype=float).reshape(1, -1))[0]
        return [Contact(*self._assembly.name(p)) for p in self._assembly.pairs if self._exact.contact(p, frames)]

    def edge_check(self, resolution: float, refine: int = REFINE_NEAR_CONTACT, parallel: bool = True) -> EdgeCheck:
        """A new edge check of straight joint-space edges at `resolution` with `refine` halvings near
        contact (`edges.py`); `parallel`: each edge's rounds of states use all cores."""
        compiled = None
        if self._kernel is not None:
            compiled = CompiledEdges(self._kernel, resolution, refine, SPLIT_EDGES_FROM, self.any_contact, parallel)
        unavailable = "" if compiled is not None else sphere_kernel.status().message
        return EdgeCheck(resolution, refine, compiled, self._near_classify, unavailable)

    def exact_edge_check(self, resolution: float, refine: int = REFINE_NEAR_CONTACT) -> EdgeCheck:
        """A new edge check by FCL's distances alone: the rounds of edges.py as a checker without its
        kernel runs them, certified by exact distances where the kernel's trees give no bound
        (milliseconds an edge: for the few edges the kernel cannot certify, `planning/escape.py`)."""

        def classify(states: np.ndarray, spacing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            states = np.asarray(states, dtype=float).reshape(-1, self.chain.dof)
            return self._exact.classify(states, True, spacing)

        return EdgeCheck(resolution, refine, None, classify, "FCL alone, by request")

    def motion_valid(self, a: np.ndarray, b: np.ndarray, resolution: float, refine: int = REFINE_NEAR_CONTACT) -> bool:
        """True when the straight joint-space segment a -> b passes the edge check at `resolution`
        (one check per resolution and refinement, kept)."""
        check = self._edge_checks.get((resolution, refine))
        if check is None:
            check = self._edge_checks[(resolution, refine)] = self.edge_check(resolution, refine)
        return check(a, b)

    def any_contact(self, frames: np.ndarray, suspects: np.ndarray) -> bool:
        """Is some suspect row (state, body, other, is_body) of the pre-check a contact by FCL? The
        compiled edge check calls this for its rounds' suspects, from any thread."""
        with self._exact_lock:
            return self._exact.any_contact(frames, suspects)

    def _near_classify(self, states: np.ndarray, spacing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._classify(states, True, spacing)

    def _classify(
        self,
        states: np.ndarray,
        stop_at_first: bool = False,
        spacing: np.ndarray | None = None,
        margins: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """valid_states, and which states are near contact: without `spacing`, leaves touched (the
        triangles or FCL cleared the pair); with `spacing` (the joint change to the neighbouring
        samples), some pair is not certified farther apart than half of what that change can move
        it (edges.py: a certified state keeps the pair apart halfway to each neighbour); with
        `margins` (per body against obstacles, per body pair), farther apart than those."""
        states = np.asarray(states, dtype=float).reshape(-1, self.chain.dof)
        if self._kernel is None:
            return self._exact.classify(states, stop_at_first, spacing)
        margins = self._assembly.margins(spacing) if margins is None else margins
        frames, suspects, colliding, near = self._kernel.check_states(states, *margins)
        valid = ~colliding
        if stop_at_first and colliding.any():
            valid[int(np.argmax(colliding)) :] = False  # what follows the first contact is not examined
        current, placed = -1, None
        for s, i, j, is_body in suspects.tolist():  # in state order
            if not valid[s]:
                continue
            if s != current:
                current, placed = s, homogeneous(frames[s])
            if self._exact.contact((i, j, bool(is_body)), placed):
                valid[s] = False
                if stop_at_first:
                    valid[s + 1 :] = False  # not examined: the caller only needs the first failure
                    break
        return valid, near

    # ---- inspection API: what the engine made of the world, for tests and benches ----------------
    @property
    def kernel(self) -> KernelModel | None:
        """The compiled pre-check's model (None with FCL alone)."""
        return self._kernel

    def checked_pairs(self) -> list[PairInfo]:
        """Every checked pair: body / obstacle pairs first, then body / body pairs."""
        return [self._info(p) for p in self._assembly.pairs]

    def pair(self, a: str, b: str) -> PairInfo:
        """The checked pair of body `a` and body or obstacle `b`; KeyError when it is not checked."""
        return self._info(self._pair(a, b))

    def pair_distances(self, a: str, b: str, states: np.ndarray) -> np.ndarray:
        """FCL's distance between body `a` and `b` at each state (in contact: 0 for meshes, -1 for primitives)."""
        return self._exact.distances(self._pair(a, b), np.asarray(states, float).reshape(-1, self.chain.dof))

    def fcl_objects(self, name: str, q: np.ndarray) -> list[fcl.CollisionObject]:
        """The FCL objects of moving body `name`, placed at configuration q."""
        index = [b.name for b in self.bodies].index(name)
        return self._exact.body_objects(index, self.joint_frames(np.asarray(q, float)[None])[0])

    def _compiled(self) -> KernelModel:
        """The kernel model; NativeBuildError with FCL alone."""
        if self._kernel is None:
            raise NativeBuildError(sphere_kernel.status().message)
        return self._kernel

    def precheck(self, states: np.ndarray) -> Precheck:
        """The compiled pre-check of states alone; NativeBuildError with FCL alone."""
        states = np.asarray(states, float).reshape(-1, self.chain.dof)
        _, suspects, colliding, near = self._compiled().check_states(states)
        names = self._assembly.name
        return Precheck([(s, *names((i, j, bool(m)))) for s, i, j, m in suspects.tolist()], colliding, near)

    def witnesses(self, a: str, b: str, states: np.ndarray) -> np.ndarray:
        """Per state, whether the kernel finds two intersecting triangles of the pair (a contact witness)."""
        states = np.asarray(states, float).reshape(-1, self.chain.dof)
        return self._compiled().witness(states, *self._pair(a, b)) >= 0

    def _pair(self, a: str, b: str) -> Pair:
        for pair in self._assembly.pairs:
            if self._assembly.name(pair) in ((a, b), (b, a)) and (pair[2] or self.bodies[pair[0]].name == a):
                return pair
        raise KeyError(f"no checked pair {a!r} / {b!r}")

    def _info(self, pair: Pair) -> PairInfo:
        i, j, is_body = pair
        tables = self._tables
        if is_body:
            p = self._assembly.pair_index[(i, j)]
            index = int(tables.pair_table[p]) if len(tables.pair_table) else -1
            whole = not len(tables.pair_residual[p][0]) if tables.pair_residual else True
        else:
            index = int(tables.bo_table[i, j]) if tables.bo_table.size else -1
            whole = True
        table = tables.tables[index] if index >= 0 else None
        return PairInfo(*self._assembly.name(pair), is_body, table, whole)
