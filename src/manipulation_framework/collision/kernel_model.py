"""What the compiled pre-check reads of an assembly (`KernelModel`: contiguous arrays and the ctypes
view of them, pair tables' blocks kept per set of tables) and what it is asked: states, margins,
contact witnesses."""

from __future__ import annotations

import ctypes
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from .kernel_bounds import joint_groups
from .occupancy_grid import LEVELS as GRID_LEVELS
from .pair_tables import LEVELS as TABLE_LEVELS
from .sphere_kernel import TRI_BUDGET, MarginsStruct, ModelStruct, library


def _affine(m: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(m, dtype=float)[..., :3, :4])


@dataclass
class KernelModel:
    """Everything the kernel reads, as contiguous arrays kept alive for the C side."""

    root: np.ndarray  # (4, 4) planning frame <- chain base
    pre: np.ndarray  # (dof, 4, 4)
    axis: np.ndarray  # (dof, 3)
    prismatic: np.ndarray  # (dof,)
    parent: np.ndarray  # (dof,) each joint's parent joint, -1 the base
    node_c: np.ndarray
    node_r: np.ndarray
    node_l: np.ndarray
    node_rt: np.ndarray
    node_tri_start: np.ndarray
    node_tri_count: np.ndarray
    tri: np.ndarray  # (T, 3, 3) triangles of mesh leaves, in their tree's frame
    body_joint: np.ndarray
    body_root: np.ndarray
    body_capsule: np.ndarray  # (B, 7) segment ends (joint frame) and radius of a capsule holding each tree
    check: np.ndarray  # (B, O) bool
    part_kind: np.ndarray
    part_owner: np.ndarray
    part_pose: np.ndarray  # (P, 4, 4)
    part_size: np.ndarray  # (P, 3)
    part_root: np.ndarray
    part_bound: np.ndarray  # (P, 4)
    pair_a: np.ndarray
    pair_b: np.ndarray
    grids: list = field(default_factory=list)  # OccupancyGrid per grid part (part_root indexes it)
    tables: list = field(default_factory=list)  # PairTable
    pair_table: np.ndarray | None = None  # (pairs,) table index or -1
    bo_table: np.ndarray | None = None  # (B, O) table index or -1
    table_tri: np.ndarray | None = None  # (T, 2) first triangle of each table's two trees
    tri_budget: int = TRI_BUDGET
    body_levers: np.ndarray | None = None  # (B, dof) m per rad a joint's turn can move each body
    pair_levers: np.ndarray | None = None  # (pairs, dof) ... each pair relative to each other
    # per pair: nodes of the outer body left out of its table's sweep, whether that body is pair_b,
    # and how far (m) those nodes reach beyond the sweep
    pair_residual: list[tuple[np.ndarray, bool, float]] | None = None
    body_probes: list[np.ndarray] | None = None  # per body, (P, 3) mesh vertices (joint frame)
    # the ctypes view and the arrays it points into: made anew by dataclasses.replace
    _keep: list = field(default_factory=list, init=False, repr=False)
    _struct: ModelStruct | None = field(default=None, init=False, repr=False)

    def struct(self) -> ModelStruct:
        """The ctypes view (built once)."""
        if self._struct is not None:
            return self._struct
        self._check_sizes()

        def arr(a, dtype):
            return _kept_address(self._keep, a, dtype)

        f64, i32 = np.float64, np.int32
        m = ModelStruct()
        m.dof = len(self.prismatic)
        m.root, m.pre = arr(_affine(self.root), f64), arr(_affine(self.pre), f64)
        m.axis, m.prismatic = arr(self.axis, f64), arr(self.prismatic, i32)
        m.parent = arr(self.parent, i32)
        m.node_c, m.node_r = arr(self.node_c, f64), arr(self.node_r, f64)
        m.node_l, m.node_rt = arr(self.node_l, i32), arr(self.node_rt, i32)
        m.node_tri_start, m.node_tri_count = arr(self.node_tri_start, i32), arr(self.node_tri_count, i32)
        m.tri = arr(self.tri.reshape(-1, 9), f64)
        m.n_bodies = len(self.body_joint)
        m.body_joint, m.body_root = arr(self.body_joint, i32), arr(self.body_root, i32)
        m.body_capsule = arr(self.body_capsule, f64)
        probes = self.body_probes or [np.zeros((0, 3))] * m.n_bodies
        counts = np.array([len(p) for p in probes], dtype=np.int32)
        m.body_probe_count = arr(counts, i32)
        m.body_probe_start = arr(np.concatenate([[0], np.cumsum(counts)[:-1]]), i32)
        m.probe = arr(np.concatenate(probes + [np.zeros((0, 3))]).reshape(-1, 3), f64)
        group_joint, group_sphere, group_capsule, body_group = joint_groups(self.body_joint, self.body_capsule)
        m.n_groups = len(group_joint)
        m.body_group, m.group_joint = arr(body_group, i32), arr(group_joint, i32)
        m.group_sphere, m.group_capsule = arr(group_sphere, f64), arr(group_capsule, f64)
        m.n_obstacles = self.check.shape[1]
        m.check = arr(self.check, np.uint8)
        m.n_parts = len(self.part_kind)
        m.part_kind, m.part_owner = arr(self.part_kind, i32), arr(self.part_owner, i32)
        m.part_pose = arr(_affine(self.part_pose.reshape(-1, 4, 4)), f64)
        m.part_size, m.part_root = arr(self.part_size, f64), arr(self.part_root, i32)
        m.part_bound = arr(self.part_bound, f64)
        m.n_pairs = len(self.pair_a)
        m.pair_a, m.pair_b = arr(self.pair_a, i32), arr(self.pair_b, i32)
        if self.grids:
            g = self.grids
            m.grid_origin = arr([x.origin for x in g], f64)
            m.grid_shape = arr([x.shape for x in g], i32)
            m.grid_cell = arr([x.cell for x in g], f64)
            m.grid_margin = arr([x.margin for x in g], f64)
            m.grid_levels = arr([len(x.levels) for x in g], i32)
            shapes, pointers = np.zeros((len(g), GRID_LEVELS, 3), np.int32), np.zeros((len(g), GRID_LEVELS), np.uintp)
            for k, x in enumerate(g):
                for level, cells in enumerate(x.levels):
                    shapes[k, level] = cells.shape
                    pointers[k, level] = arr(cells, np.uint8)
            m.grid_level_shape, m.grid_occ = arr(shapes, i32), arr(pointers, np.uintp)
        if self.tables:
            block = _table_block(self.tables, self.table_tri)
            for name, value in block.fields.items():
                setattr(m, name, value)
            self._keep.append(block)
        pairs, shape = len(self.pair_a), (len(self.body_joint), self.check.shape[1])
        no_pair, no_bo = np.full(pairs, -1), np.full(shape, -1)
        m.pair_table = arr(no_pair if self.pair_table is None else self.pair_table, i32)
        m.bo_table = arr(no_bo if self.bo_table is None else self.bo_table, i32)
        m.tri_budget = self.tri_budget
        dof = len(self.prismatic)
        no_levers = np.zeros((len(self.body_joint), dof)), np.zeros((len(self.pair_a), dof))
        m.body_levers = arr(no_levers[0] if self.body_levers is None else self.body_levers, f64)
        m.pair_levers = arr(no_levers[1] if self.pair_levers is None else self.pair_levers, f64)
        residual = self.pair_residual or [(np.zeros(0), False, 0.0)] * pairs
        counts = [len(nodes) for nodes, _, _ in residual]
        m.pair_residual_start = arr(np.cumsum([0, *counts[:-1]]), i32)
        m.pair_residual_count = arr(counts, i32)
        m.pair_residual_in_b = arr([in_b for _, in_b, _ in residual], i32)
        m.pair_residual_reach = arr([reach for _, _, reach in residual], f64)
        m.residual_node = arr(np.concatenate([nodes for nodes, _, _ in residual] + [[0]]), i32)
        self._struct = m
        return m

    def _check_sizes(self) -> None:
        """Every per-joint, per-body, per-part and per-pair array has its count (C reads them unchecked:
        a short one would be read past its end)."""
        dof, bodies, parts, pairs = len(self.prismatic), len(self.body_joint), len(self.part_kind), len(self.pair_a)
        obstacles = self.check.shape[1] if self.check.ndim == 2 else 0
        expected = {
            "pre": (self.pre, dof),
            "axis": (self.axis, dof),
            "parent": (self.parent, dof),
            "body_root": (self.body_root, bodies),
            "body_capsule": (self.body_capsule, bodies),
            "check": (self.check, bodies),
            "part_owner": (self.part_owner, parts),
            "part_pose": (self.part_pose, parts),
            "part_size": (self.part_size, parts),
            "part_root": (self.part_root, parts),
            "part_bound": (self.part_bound, parts),
            "pair_b": (self.pair_b, pairs),
            "pair_table": (self.pair_table, pairs),
            "pair_residual": (self.pair_residual, pairs),
            "body_levers": (self.body_levers, bodies),
            "pair_levers": (self.pair_levers, pairs),
        }
        wrong = [f"{k} {len(a)} (expected {n})" for k, (a, n) in expected.items() if a is not None and len(a) != n]
        if self.bo_table is not None and np.shape(self.bo_table) != (bodies, obstacles):
            wrong.append(f"bo_table {np.shape(self.bo_table)} (expected {(bodies, obstacles)})")
        read = [j for t in self.tables for j in t.joints]
        if read and not 0 <= min(read) <= max(read) < dof:
            wrong.append(f"a pair table read at joints {sorted(set(read))} of {dof}")
        parents = np.asarray(self.parent)
        if np.any(parents >= np.arange(dof)) or np.any(parents < -1):
            wrong.append(f"parent {parents.tolist()} (each joint's parent comes before it)")
        if wrong:
            raise ValueError("kernel model: " + "; ".join(wrong))

    def witness(self, states: np.ndarray, body: int, other: int, other_is_body: bool) -> np.ndarray:
        """Per state, two intersecting triangles of the pair (global a << 32 | b), or -1 when none do."""
        states = np.ascontiguousarray(states, dtype=np.float64)
        model, lib = self.struct(), library()
        return np.array(
            [lib.mf_witness(ctypes.byref(model), q.ctypes.data, body, other, int(other_is_body)) for q in states],
            dtype=np.int64,
        )

    def state_margins(self, q: np.ndarray, step: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """How far half of the joint step `step` (dof, signed) can move each body from state q,
        against obstacles (B,) and each body pair apart (pairs,): the margins the edge check
        certifies a sample at."""
        q = np.ascontiguousarray(q, dtype=np.float64)
        step = np.ascontiguousarray(step, dtype=np.float64)
        model = self.struct()
        body, pair = np.zeros(max(model.n_bodies, 1)), np.zeros(max(model.n_pairs, 1))
        pointers = (q.ctypes.data, step.ctypes.data, body.ctypes.data, pair.ctypes.data)
        library().mf_state_margins(ctypes.byref(model), *pointers)
        return body[: model.n_bodies], pair[: model.n_pairs]

    def check_states(
        self,
        states: np.ndarray,
        body_margin: np.ndarray | None = None,
        pair_margin: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Joint frames (S, dof, 3, 4), suspect rows (state, body, other, is_body), the states in
        collision for certain (a mesh triangle in a box or sphere, a table's contact witness),
        which have no rows, and the states near contact: not certified farther apart than the
        margins (per body vs obstacles, per body pair; without margins, a leaf touched)."""
        states = np.ascontiguousarray(states, dtype=np.float64)
        n, dof = states.shape
        frames = np.empty((n, dof, 3, 4))
        given = (body_margin, pair_margin)
        keep = [None if m is None else np.ascontiguousarray(m, dtype=np.float64) for m in given]
        margins = MarginsStruct(*[None if m is None else m.ctypes.data for m in keep])
        model = self.struct()
        per_state = max(model.n_bodies * model.n_obstacles + model.n_pairs, 1)
        out = np.empty((n, per_state, 3), dtype=np.int32)
        counts = np.empty(n, dtype=np.int32)
        near = np.empty(n, dtype=np.uint8)
        library().mf_check(
            ctypes.byref(model),
            n,
            states.ctypes.data,
            ctypes.byref(margins),
            frames.ctypes.data,
            out.ctypes.data,
            counts.ctypes.data,
            near.ctypes.data,
            per_state,
        )
        colliding = counts < 0
        near = near.view(np.bool_) | colliding
        counts[colliding] = 0
        return frames, _suspects(out, counts), colliding, near


def _suspects(out: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Rows (state, body, other, is_body) of the states' suspects, in state order."""
    if not counts.any():
        return np.zeros((0, 4), dtype=np.int32)
    width = int(counts.max())
    mask = np.arange(width)[None, :] < counts[:, None]
    rows = out[:, :width][mask]
    states_of = np.repeat(np.arange(len(counts), dtype=np.int32), counts)
    return np.column_stack([states_of, rows])


def _kept_address(keep: list, a, dtype) -> int | None:
    """The address of `a` as a contiguous array of `dtype`, which `keep` holds alive (None when empty)."""
    a = np.ascontiguousarray(a, dtype=dtype)
    keep.append(a)
    return a.ctypes.data if a.size else None


@dataclass
class _TableBlock:
    """The ctypes fields of a set of pair tables and the arrays they point into."""

    tables: tuple  # held: the key's ids stay theirs
    fields: dict[str, int | None]
    keep: list


#: table blocks by their tables' identities: a robot's tables serve every world's checker
_TABLE_BLOCKS: OrderedDict[tuple, _TableBlock] = OrderedDict()
TABLE_BLOCKS_KEPT = 8


def _table_block(tables: list, table_tri: np.ndarray) -> _TableBlock:
    """The pair tables' part of the kernel's struct, made once per set of tables."""
    key = (*map(id, tables), table_tri.tobytes())
    block = _TABLE_BLOCKS.get(key)
    if block is not None:
        _TABLE_BLOCKS.move_to_end(key)
        return block
    keep: list = []

    def arr(a, dtype):
        return _kept_address(keep, a, dtype)

    f64, i32, t = np.float64, np.int32, tables
    fields = {
        "table_count": arr([len(x.joints) for x in t], i32),
        "table_joints": arr([list(x.joints) + [0] * (2 - len(x.joints)) for x in t], i32),
        "table_lower": arr([list(x.lower) + [0.0] * (2 - len(x.joints)) for x in t], f64),
        "table_levers": arr([list(x.levers) + [0.0] * (2 - len(x.joints)) for x in t], f64),
        "table_step": arr([x.step for x in t], f64),
        "table_size": arr([x.size for x in t], i32),
        "table_tri_a": arr(table_tri[:, 0], np.int64),
        "table_tri_b": arr(table_tri[:, 1], np.int64),
    }
    for kind, dtype in (("distance", np.float32), ("child", i32), ("witness", np.int64)):
        levels = [list(getattr(x, kind)) + [None] * (TABLE_LEVELS - len(x.distance)) for x in t]
        pointers = [[0 if a is None else arr(a, dtype) or 0 for a in row] for row in levels]
        fields[f"table_{kind}"] = arr(pointers, np.uintp)
    block = _TABLE_BLOCKS[key] = _TableBlock(tuple(tables), fields, keep)
    while len(_TABLE_BLOCKS) > TABLE_BLOCKS_KEPT:
        _TABLE_BLOCKS.popitem(last=False)
    return block
