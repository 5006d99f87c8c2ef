"""Collision checking of one move group's states against one scene snapshot.

Exact answers come from python-fcl. A compiled pre-check comes first, over many states at
once (sphere_kernel.c): conservative sphere trees of every moving body (leaves of a few
millimetres) against the obstacles' exact primitives, the sphere trees of static meshes, the
OctoMap's distance grid, and each other, with pair tables for near link pairs and exact
triangle tests where they settle a pair. Pairs whose trees stay apart are free for certain;
only the pairs whose leaves touch are asked of FCL.

FCL alone: when the kernel library is unavailable (no C compiler, a failed build: see
`sphere_kernel.status()`), the checker gives the same answers from python-fcl, only slower, and
without pair tables (their contact witnesses come from the kernel). A pair whose bounding
spheres (a body's tree root; a sphere around an obstacle's parts) stay apart by more than the
margin is clear; every other checked pair is decided by FCL as the kernel's suspects are
(`_exact_pair`; with a margin, FCL distances, after those of the pair's convex stand-ins: the
hull of a mesh, a primitive itself). motion_valid keeps its samples and refinement rounds; a
sample is near contact when some pair is at most half of what the step to the next sample can
move it apart (lever arms) by FCL distance, stand-ins first (GJK on hulls costs microseconds and
settles most pairs). Two neighbouring samples neither of which is near keep every pair apart all
the way between them; near ones are refined as with the kernel. `edge_check()` raises
NativeBuildError then: compiled planners need the kernel.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field

import fcl
import numpy as np

from ..model.forked import map_rows
from ..model.native import NativeBuildError
from ..model.shapes import Box, Cylinder, Geometry, Sphere
from ..robot.body import RobotBody
from ..robot.chain import KinematicChain
from . import sphere_kernel
from .distance_grid import DistanceGrid
from .fcl_shapes import fcl_geometry, fcl_hull, fcl_transform, padded
from .pair_tables import SAMPLES, PairTable, pair_table, table_key
from .sphere_kernel import EdgeCheck, KernelModel, PartKind, sample_steps
from .sphere_trees import SphereTree, shapes_tree, tree_digest
from .swept import SweptSolid, surface_pieces, swept_solid
from .world import World

OCTOMAP = "<octomap>"
#: halvings of the edge resolution around samples that pass near contact
REFINE_NEAR_CONTACT = 4
#: edges of at least this many steps check the end and every eighth sample first
SPLIT_EDGES_FROM = 24
#: a link pair over three joints gets the table of its outer link's sweep when this share of
#: these many random states brings them within pair_tables.NEAR
SWEPT_NEAR_SHARE = 0.1
SWEPT_SAMPLES = 96
_REQUEST = fcl.CollisionRequest()
_DISTANCE = fcl.DistanceRequest()


@dataclass
class _Body:
    """A body moving with the group: a link, or an object attached to a moving link."""

    name: str
    joint: int  # index of the last group joint upstream of it
    shapes: list[tuple[fcl.CollisionGeometry, np.ndarray]]  # geometry, joint frame -> shape
    ignores: frozenset[str]  # names it may touch (its link and touch links, for attached objects)
    hulls: list[fcl.CollisionGeometry | None]  # convex hull per shape (None: a primitive)
    tree: SphereTree  # in the joint frame
    transient: bool = False  # at a pose that changes with every grasp (a finger, a held object)


@dataclass
class _Part:
    """One shape of an obstacle as the kernel sees it, in the planning frame."""

    kind: PartKind
    pose: np.ndarray
    size: np.ndarray  # box half extents; cylinder radius, half length; sphere radius
    bound: np.ndarray  # enclosing sphere: centre, radius
    tree: SphereTree | None = None  # static mesh, in the planning frame
    grid: DistanceGrid | None = None  # OctoMap, in the part's frame (`pose`)


@dataclass
class _Obstacle:
    """Something that does not move during the plan: world object, static link, attached-to-static."""

    name: str
    objects: list[fcl.CollisionObject] = field(default_factory=list)
    hulls: list[fcl.CollisionObject | None] = field(default_factory=list)  # convex hulls of mesh objects
    parts: list[_Part] = field(default_factory=list)
    robot_link: bool = False  # a link the group does not move (its geometry is the robot's)


@dataclass(frozen=True)
class Contact:
    """Two named bodies in contact."""

    a: str
    b: str


def _part(shape: Geometry, pose: np.ndarray, padding: float, transient: bool) -> _Part:
    grown = padded(shape, padding)
    center = pose[:3, 3]
    if isinstance(grown, Box):
        half = 0.5 * np.asarray(grown.size, dtype=float)
        return _Part(PartKind.BOX, pose, half, np.append(center, np.linalg.norm(half)))
    if isinstance(grown, Cylinder):
        size = np.array([grown.radius, 0.5 * grown.length, 0.0])
        return _Part(PartKind.CYLINDER, pose, size, np.append(center, math.hypot(size[0], size[1])))
    if isinstance(grown, Sphere):
        return _Part(PartKind.SPHERE, pose, np.array([grown.radius, 0.0, 0.0]), np.append(center, grown.radius))
    tree = shapes_tree([(shape, pose)], padding, transient)
    bound = np.append(tree.centers[tree.root], tree.radii[tree.root])
    return _Part(PartKind.TREE, np.eye(4), np.zeros(3), bound, tree=tree)


def _grid_part(grid: DistanceGrid, pose: np.ndarray) -> _Part:
    center, radius = grid.bound()
    return _Part(PartKind.GRID, pose, np.zeros(3), np.append(pose[:3, :3] @ center + pose[:3, 3], radius), grid=grid)


def _obstacle(
    name: str, parts: list[tuple[Geometry, np.ndarray]], padding: float, transient: bool = False
) -> _Obstacle:
    """An obstacle from shapes posed in the planning frame (`transient`: at a pose that will not
    come back, as a held object's or a finger's)."""
    obs = _Obstacle(name)
    for shape, pose in parts:
        obs.objects.append(fcl.CollisionObject(fcl_geometry(shape, padding), fcl_transform(pose)))
        hull = fcl_hull(shape, padding)
        obs.hulls.append(None if hull is None else fcl.CollisionObject(hull, fcl_transform(pose)))
        obs.parts.append(_part(shape, pose, padding, transient))
    return obs


def _homogeneous(frames: np.ndarray) -> np.ndarray:
    """(..., 3, 4) affine frames as (..., 4, 4)."""
    out = np.zeros(frames.shape[:-2] + (4, 4))
    out[..., :3, :] = frames
    out[..., 3, 3] = 1.0
    return out


def capsule(tree: SphereTree) -> np.ndarray:
    """A capsule holding every leaf of the tree: segment ends along its main axis and a radius (7,)."""
    return tree.derived("capsule", _capsule)


def _capsule(tree: SphereTree) -> np.ndarray:
    leaves = tree.leaves
    centers, radii = tree.centers[leaves], tree.radii[leaves]
    mean = centers.mean(axis=0)
    axis = np.linalg.svd(centers - mean, full_matrices=False)[2][0] if len(leaves) > 1 else np.array([1.0, 0, 0])
    along = (centers - mean) @ axis
    ends = mean + np.outer([along.min(), along.max()], axis)
    t = np.clip((centers - ends[0]) @ (ends[1] - ends[0]) / max(float(np.sum((ends[1] - ends[0]) ** 2)), 1e-18), 0, 1)
    off_axis = np.linalg.norm(centers - (ends[0] + t[:, None] * (ends[1] - ends[0])), axis=1)
    out = np.concatenate([ends.ravel(), [float(np.max(off_axis + radii)) * (1 + 1e-9)]])
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=16)
def _merged_triangles(trees: tuple[SphereTree, ...]) -> np.ndarray:
    """The triangles of trees that hold some, in one (T, 9) array; cached on its own: the robot's mesh
    triangles (most of them) are the same whatever objects a scene holds or the robot carries."""
    out = np.ascontiguousarray(np.concatenate([t.triangles for t in trees]).reshape(-1, 9), dtype=np.float64)
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=4)
def _merged_trees(trees: tuple[SphereTree, ...]) -> dict[str, np.ndarray]:
    """All trees' nodes in one set of arrays (child and triangle indices shifted), as the kernel
    reads them; cached, since the robot's trees are the same for every checker of a scene. Only a
    few: an entry holds every robot node (3.4 MB for the UR10 cell) and a merge costs about 1 ms,
    while every object attached with a new grip makes a new tuple (64 entries grew a pick/place
    soak by 100 MB)."""
    offsets = np.cumsum([0] + [len(t.radii) for t in trees[:-1]])
    meshed = tuple(t for t in trees if t.triangles is not None and len(t.triangles))
    tri_offsets, start = {}, 0
    for t in meshed:
        tri_offsets[id(t)] = start
        start += len(t.triangles)
    no_tri = [np.zeros(len(t.radii), np.int32) for t in trees]
    out = {
        "node_c": np.concatenate([t.centers for t in trees]),
        "node_r": np.concatenate([t.radii for t in trees]),
        "node_l": np.concatenate([np.where(t.left >= 0, t.left + o, -1) for t, o in zip(trees, offsets)]),
        "node_rt": np.concatenate([np.where(t.right >= 0, t.right + o, -1) for t, o in zip(trees, offsets)]),
        "node_tri_start": np.concatenate(
            [z if t.tri_start is None else t.tri_start + tri_offsets.get(id(t), 0) for t, z in zip(trees, no_tri)]
        ),
        "node_tri_count": np.concatenate([z if t.tri_count is None else t.tri_count for t, z in zip(trees, no_tri)]),
    }
    dtypes = {"node_c": np.float64, "node_r": np.float64}
    for key, value in out.items():
        out[key] = np.ascontiguousarray(value, dtype=dtypes.get(key, np.int32))
        out[key].setflags(write=False)
    out["tri"] = _merged_triangles(meshed) if meshed else np.zeros((0, 9))
    return out


class CollisionChecker:
    """Checks configurations of `chain` (the move group) in `state`; not shared between threads."""

    def __init__(self, body: RobotBody, state: World, chain: KinematicChain) -> None:
        self.chain = chain
        self.state = state
        values = dict(state.robot_state)
        values.update(dict.fromkeys(chain.joint_names, 0.0))
        poses = body.tree.link_poses(values)
        self._root_base = poses[chain.base]
        ref_frames = [self._root_base @ f for f in chain.fk_frames(np.zeros(chain.dof))[:-1]]
        depends = self._dependencies(body, chain)
        self.bodies: list[_Body] = []
        self.obstacles: list[_Obstacle] = []

        loose = self._loose_links(body, chain)

        def add_moving(name, joint, offset, shapes, padding, ignores, transient):
            placed = [(g, offset @ o) for g, o in shapes]
            self.bodies.append(
                _Body(
                    name,
                    joint,
                    [(fcl_geometry(g, padding), pose) for g, pose in placed],
                    ignores,
                    [fcl_hull(g, padding) for g, _ in shapes],
                    shapes_tree(placed, padding, transient),
                    transient,
                )
            )

        for name, link in body.links.items():
            k = depends.get(name, -1)
            if k >= 0:
                offset = np.linalg.inv(ref_frames[k]) @ poses[name]
                add_moving(name, k, offset, link.shapes, link.padding, frozenset(), name in loose)
            else:
                static = _obstacle(name, [(g, poses[name] @ o) for g, o in link.shapes], link.padding, name in loose)
                static.robot_link = True
                self.obstacles.append(static)
        for oid, att in state.attached.items():
            k = depends.get(att.link, -1)
            at = poses[att.link] @ att.object.pose
            if k >= 0:
                offset = np.linalg.inv(ref_frames[k]) @ at
                add_moving(oid, k, offset, att.object.shapes, 0.0, att.touch_links | {att.link}, True)
            else:
                self.obstacles.append(_obstacle(oid, [(g, at @ o) for g, o in att.object.shapes], 0.0, True))
        for oid, obj in state.world.items():
            self.obstacles.append(_obstacle(oid, [(g, obj.pose @ o) for g, o in obj.shapes], 0.0))
        self._octomap_index = -1
        if state.octomap is not None and state.octomap.fcl_object is not None:
            self._octomap_index = len(self.obstacles)
            self.obstacles.append(_Obstacle(OCTOMAP, [state.octomap.fcl_object], [None]))

        allowed = state.allowed
        self._check = np.array(
            [[self._checked(b, o.name, allowed) for o in self.obstacles] for b in self.bodies], dtype=bool
        ).reshape(len(self.bodies), len(self.obstacles))
        self._body_pairs = [
            (i, j)
            for i in range(len(self.bodies))
            for j in range(i + 1, len(self.bodies))
            if self._checked(self.bodies[i], self.bodies[j].name, allowed)
            and self._checked(self.bodies[j], self.bodies[i].name, allowed)
        ]
        self._pair_index = {pair: p for p, pair in enumerate(self._body_pairs)}
        self._edge_checks: dict[tuple[float, int], EdgeCheck] = {}  # motion_valid's, by resolution and refinement
        self._lever_arms()
        self._fcl_bodies = [[fcl.CollisionObject(g, fcl.Transform()) for g, _ in b.shapes] for b in self.bodies]
        self._fcl_hulls = [[h and fcl.CollisionObject(h, fcl.Transform()) for h in b.hulls] for b in self.bodies]
        self._tables: list[PairTable] = []
        self._table_tri: list[tuple[int, int]] = []  # per table: first triangle of its two trees
        self._pair_table = np.full(len(self._body_pairs), -1, dtype=np.int32)
        # per pair: kernel nodes of the outer body that its table's sweep leaves out, whether that
        # body is the pair's second, and how far (m) those nodes reach beyond the sweep
        self._pair_residual = [(np.zeros(0, dtype=np.int64), False, 0.0)] * len(self._body_pairs)
        self._bo_table = np.full((len(self.bodies), len(self.obstacles)), -1, dtype=np.int32)
        # every checked pair: (body, obstacle, False) and (body, body, True)
        self._pairs = [(int(i), int(o), False) for i, o in zip(*np.nonzero(self._check))]
        self._pairs += [(i, j, True) for i, j in self._body_pairs]
        self._kernel: KernelModel | None = None
        if not sphere_kernel.status().available:
            self._bounds = self._bounding_spheres()  # FCL alone (module docstring)
            return
        self._kernel = self._kernel_model()
        self._build_pair_tables(ref_frames)  # the kernel finds their contact witnesses
        if self._tables:
            self._kernel = dataclasses.replace(
                self._kernel,
                tables=self._tables,
                pair_table=self._pair_table,
                bo_table=self._bo_table,
                pair_residual=self._pair_residual,
                table_tri=np.array(self._table_tri, dtype=np.int64).reshape(-1, 2),
                _keep=[],
                _struct=None,
            )
        self._kernel.struct()  # built here, not in the first check

    @property
    def uses_kernel(self) -> bool:
        """True when the compiled pre-check runs; False: FCL alone (the kernel library is unavailable)."""
        return self._kernel is not None

    def _kernel_model(self) -> KernelModel:
        """The flat arrays of the compiled pre-check: chain, all sphere trees, obstacle parts, pairs."""
        trees: list[SphereTree] = []
        self._tri_body: list[int] = []  # first triangle of each body's tree in the kernel's arrays
        self._tri_obstacle: list[int] = []  # ... and of each obstacle's first part tree

        def add(tree: SphereTree) -> int:
            offset = sum(len(t.radii) for t in trees)
            trees.append(tree)
            return offset + tree.root

        self._tree_offset: list[int] = []  # first kernel node of each body's tree

        def triangles() -> int:
            return sum(0 if t.triangles is None else len(t.triangles) for t in trees)

        body_roots = []
        for b in self.bodies:
            self._tri_body.append(triangles())
            body_roots.append(add(b.tree))
            self._tree_offset.append(body_roots[-1] - b.tree.root)
        if self._octomap_index >= 0:
            # outside the grid a centre is at least its margin from every voxel: make that
            # margin exceed every leaf, so that leaves there are clear
            reach = max(float(b.tree.radii[b.tree.leaves].max()) for b in self.bodies)
            grid = self.state.octomap.distance_grid(margin=reach + 0.01, within=self._workspace())
            self.obstacles[self._octomap_index].parts = [_grid_part(grid, np.eye(4))]
        kinds, owners, poses, sizes, roots, bounds, grids = [], [], [], [], [], [], []
        for index, obs in enumerate(self.obstacles):
            self._tri_obstacle.append(triangles())
            for part in obs.parts:
                kinds.append(part.kind), owners.append(index), poses.append(part.pose)
                sizes.append(part.size), bounds.append(part.bound)
                if part.grid is not None:
                    roots.append(len(grids))
                    grids.append(part.grid)
                else:
                    roots.append(add(part.tree) if part.tree is not None else -1)
        merged = _merged_trees(tuple(trees))
        joints = self.chain.joints
        return KernelModel(
            root=self._root_base,
            pre=np.array([j.pre for j in joints]),
            axis=np.array([j.axis for j in joints], dtype=float),
            prismatic=np.array([j.type == "prismatic" for j in joints]),
            **merged,
            body_joint=np.array([b.joint for b in self.bodies]),
            body_root=np.array(body_roots),
            body_capsule=np.array([capsule(b.tree) for b in self.bodies]).reshape(-1, 7),
            body_levers=self._levers,
            pair_levers=self._pair_levers,
            check=self._check,
            part_kind=np.array(kinds),
            part_owner=np.array(owners),
            part_pose=np.array(poses).reshape(-1, 4, 4),
            part_size=np.array(sizes).reshape(-1, 3),
            part_root=np.array(roots),
            part_bound=np.array(bounds).reshape(-1, 4),
            pair_a=np.array([i for i, _ in self._body_pairs]),
            pair_b=np.array([j for _, j in self._body_pairs]),
            grids=grids,
        )

    def _workspace(self) -> tuple[np.ndarray, float] | None:
        """A sphere (planning frame) holding every moving body at every configuration of the group: the
        first joint's origin, and the segments after it, prismatic strokes and each body's reach;
        None when a stroke is unbounded."""
        joints = self.chain.joints
        centre = (self._root_base @ joints[0].pre)[:3, 3]
        stroke = [max(abs(j.lower), abs(j.upper)) if j.type == "prismatic" else 0.0 for j in joints]
        radius = (
            max(
                sum(self._segments[: b.joint]) + sum(stroke[: b.joint + 1]) + reach
                for b, reach in zip(self.bodies, self._reach)
            )
            if self.bodies
            else 0.0
        )
        return (centre, radius) if np.isfinite(radius) else None

    def _lever_arms(self) -> None:
        """Bounds on how far a joint's unit motion moves each body (vs obstacles) and each pair apart."""
        joints = self.chain.joints
        # distance between consecutive joint origins, and each body's reach from its joint origin
        self._segments = [float(np.linalg.norm(joints[m + 1].pre[:3, 3])) for m in range(len(joints) - 1)]
        self._reach = [
            float(np.max(np.linalg.norm(b.tree.centers[b.tree.leaves], axis=1) + b.tree.radii[b.tree.leaves]))
            for b in self.bodies
        ]
        seg = self._segments
        self._levers = np.zeros((len(self.bodies), len(joints)))
        for b, body in enumerate(self.bodies):
            for m in range(body.joint + 1):
                # a point of the body is at most this far from joint m's axis
                revolute = joints[m].type != "prismatic"
                self._levers[b, m] = sum(seg[m : body.joint]) + self._reach[b] if revolute else 1.0
        self._pair_levers = np.zeros((len(self._body_pairs), len(joints)))
        for p, (i, j) in enumerate(self._body_pairs):
            inner, outer = sorted((i, j), key=lambda k: self.bodies[k].joint)
            between = slice(self.bodies[inner].joint + 1, self.bodies[outer].joint + 1)
            self._pair_levers[p, between] = self._levers[outer, between]

    def _build_pair_tables(self, ref_frames: list[np.ndarray]) -> None:
        """Distance tables for near robot link pairs whose relative pose depends on <= 2 joints, and
        for three-joint pairs the table of the inner link against the outer one's sweep (decision 40)."""
        joints = self.chain.joints
        seg, reach = self._segments, self._reach
        samples = self.chain.random_configurations(SAMPLES, np.random.default_rng(0))
        swept_samples = self.chain.random_configurations(SWEPT_SAMPLES, np.random.default_rng(2))
        probes = self.chain.random_configurations(3, np.random.default_rng(1))
        probe_frames = self.joint_frames(probes)

        def tabulate(pair, deps, levers, geometry: bytes, relative: np.ndarray, measure=None) -> int:
            if any(joints[k].type == "prismatic" for k in deps):
                return -1
            key = table_key(geometry, np.round(relative, 9).tobytes(), f"{deps}", np.round(levers, 9).tobytes())
            if measure is None:
                table = pair_table(lambda states: self._measure(pair, states), deps, levers, samples, key)
            else:  # a sweep: near in folded poses only, judged on more of them
                table = pair_table(measure, deps, levers, swept_samples, key, SWEPT_NEAR_SHARE)
            if table is None:
                return -1
            self._tables.append(table)
            self._table_tri.append(self._tri_offsets(pair))
            return len(self._tables) - 1

        for p, (i, j) in enumerate(self._body_pairs):
            inner, outer = sorted((i, j), key=lambda k: self.bodies[k].joint)
            ji, jj = self.bodies[inner].joint, self.bodies[outer].joint
            deps = tuple(range(ji + 1, jj + 1))
            if len(deps) > 3 or not self._is_link(i) or not self._is_link(j):
                continue
            # relative motion: the smaller of the two bodies' lever arms about each joint bounds it
            levers = np.array([min(reach[inner] + sum(seg[ji:k]), self._levers[outer, k]) for k in deps])
            relative = np.linalg.inv(probe_frames[:, ji]) @ probe_frames[:, jj]
            geometry = b"".join(
                self.bodies[k].tree.centers.tobytes() + self.bodies[k].tree.radii.tobytes() for k in (i, j)
            )
            if len(deps) <= 2:
                self._pair_table[p] = tabulate((i, j, True), deps, levers, geometry, relative)
            elif joints[jj].type != "prismatic":  # the outer link's sweep about its joint: two joints left
                solid = swept_solid(self.bodies[outer].tree, joints[jj].axis)
                if not solid.tight:
                    continue
                measure = functools.partial(self._swept_measure, inner, outer, solid)
                # the solid reaches a little farther from the joint than the body (slabs, polygons)
                solid_reach = max(reach[outer], float(np.max(np.linalg.norm(solid.vertices, axis=1))))
                levers = np.array([min(reach[inner] + sum(seg[ji:k]), sum(seg[k:jj]) + solid_reach) for k in deps[:2]])
                geometry += f"swept, near {SWEPT_NEAR_SHARE} of {SWEPT_SAMPLES}".encode() + solid.vertices.tobytes()
                self._pair_table[p] = tabulate((i, j, True), deps[:2], levers, geometry, relative, measure)
                if self._pair_table[p] >= 0 and len(solid.outliers):
                    nodes = self._tree_offset[outer] + solid.outliers
                    self._pair_residual[p] = (nodes, outer == j, solid.outlier_reach)
        origin = ref_frames[0][:3, 3]
        for o, obs in enumerate(self.obstacles):
            if not obs.robot_link:
                continue
            static_reach = max(float(np.linalg.norm(part.bound[:3] - origin) + part.bound[3]) for part in obs.parts)
            parts = b"".join(part.pose.tobytes() + part.size.tobytes() + part.bound.tobytes() for part in obs.parts)
            for b, body in enumerate(self.bodies):
                deps = tuple(range(body.joint + 1))
                if not self._check[b, o] or len(deps) > 2 or not self._is_link(b):
                    continue
                levers = np.array([min(static_reach + sum(seg[0:k]), self._levers[b, k]) for k in deps])
                geometry = parts + tree_digest(body.tree)
                self._bo_table[b, o] = tabulate((b, o, False), deps, levers, geometry, probe_frames[:, body.joint])

    def _is_link(self, index: int) -> bool:
        """Body `index` is a robot link at a lasting pose: not an attached object or a finger, whose
        poses change with every grasp (a table for each would be built, and kept, per grasp)."""
        return not self.bodies[index].ignores and not self.bodies[index].transient

    def _tri_offsets(self, pair: tuple[int, int, bool]) -> tuple[int, int]:
        """First kernel triangle of the pair's two trees (witnesses are stored relative to them)."""
        i, j, other_is_body = pair
        return self._tri_body[i], (self._tri_body if other_is_body else self._tri_obstacle)[j]

    def _measure(self, pair: tuple[int, int, bool], states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per state, the pair's distance (-1 in contact) and two intersecting triangles (relative to
        its trees) or -1: distances by FCL, the triangles of the contacts by the kernel (whose
        exhaustive search costs more than FCL where the pair is apart)."""
        distance = map_rows(functools.partial(self._pair_distances, pair), states)  # FCL only: no OpenMP
        touching = distance <= 0
        distance[touching] = -1.0
        local = np.full(len(states), -1, dtype=np.int64)
        if touching.any():
            found = self._kernel.witness(states[touching], *pair)
            first_a, first_b = self._tri_offsets(pair)
            local[touching] = np.where(
                found < 0, -1, ((found >> 32) - first_a << 32) | ((found & 0xFFFFFFFF) - first_b)
            )
        return distance, local

    def _swept_measure(
        self, inner: int, outer: int, solid: SweptSolid, states: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per state (the outer body's joint at zero), the distance from body `inner` to the solid
        body `outer` sweeps about its joint (-1 in contact), and no witnesses.

        FCL compares surfaces; a point of the inner body inside the solid counts as contact, so
        that an inner body (or a part of it) lying wholly inside the solid is not called apart.
        """
        model = fcl.BVHModel()
        model.beginModel(len(solid.vertices), len(solid.triangles))
        model.addSubModel(solid.vertices, solid.triangles)
        model.endModel()
        swept = fcl.CollisionObject(model, fcl.Transform())
        body = self.bodies[inner]
        # surfaces apart: each connected piece of the inner body is wholly inside or outside
        points = [surface_pieces(body.tree.triangles)] if body.tree.triangles is not None else []
        points += [offset[None, :3, 3] for g, offset in body.shapes if not isinstance(g, fcl.BVHModel)]  # centres
        points = np.concatenate(points)

        def distances(states: np.ndarray) -> np.ndarray:
            out = np.empty(len(states))
            for s, frames in enumerate(self.joint_frames(states)):
                to_outer = np.linalg.inv(frames[self.bodies[outer].joint]) @ frames[body.joint]
                if solid.holds(points @ to_outer[:3, :3].T + to_outer[:3, 3]).any():
                    out[s] = -1.0
                    continue
                swept.setTransform(fcl_transform(frames[self.bodies[outer].joint]))
                mine = self._body_objects(inner, frames)
                out[s] = min(fcl.distance(a, swept, _DISTANCE, fcl.DistanceResult()) for a in mine)
            return out

        distance = map_rows(distances, states)
        distance[distance <= 0] = -1.0
        return distance, np.full(len(states), -1, dtype=np.int64)

    def _pair_distances(self, pair: tuple[int, int, bool], states: np.ndarray) -> np.ndarray:
        """FCL distance of a pair at each of the states (in contact: 0 for meshes, -1 for primitives)."""
        i, j, other_is_body = pair
        out = np.empty(len(states))
        for s, frames in enumerate(self.joint_frames(states)):
            mine = self._body_objects(i, frames)
            others = self._body_objects(j, frames) if other_is_body else self.obstacles[j].objects
            out[s] = min(fcl.distance(a, b, _DISTANCE, fcl.DistanceResult()) for a in mine for b in others)
        return out

    @staticmethod
    def _dependencies(body: RobotBody, chain: KinematicChain) -> dict[str, int]:
        """For each link moved by the group, the index of the last group joint above it."""
        index = {name: i for i, name in enumerate(chain.joint_names)}
        out = {}
        for link in body.model.links:
            joint = body.model.parent_joint(link)
            last = -1
            while joint is not None:
                last = max(last, index.get(joint.name, -1))
                joint = body.model.parent_joint(joint.parent)
            if last >= 0:
                out[link] = last
        return out

    @staticmethod
    def _loose_links(body: RobotBody, chain: KinematicChain) -> set[str]:
        """Links that joints outside the group move (fingers, another arm): their poses in the
        group's frames change with every grasp."""
        group = set(chain.joint_names)
        out = set()
        for link in body.model.links:
            joint = body.model.parent_joint(link)
            while joint is not None:
                if joint.type != "fixed" and joint.name not in group:
                    out.add(link)
                    break
                joint = body.model.parent_joint(joint.parent)
        return out

    @staticmethod
    def _checked(body: _Body, other: str, allowed) -> bool:
        return other not in body.ignores and not allowed.allowed(body.name, other)

    # ---- geometry of states --------------------------------------------------------------
    def joint_frames(self, states: np.ndarray) -> np.ndarray:
        """Planning frame -> joint frames, (S, dof, 4, 4)."""
        frames = self.chain.fk_frames(states)[:-1]
        return self._root_base @ np.stack(frames, axis=-3)

    # ---- exact answers: FCL -------------------------------------------------------------------
    def _body_objects(self, index: int, frames: np.ndarray | None, hulls: bool = False) -> list:
        """FCL objects (or convex hulls, None for primitives) of body `index`, moved to the state
        `frames` (None: where `_place_bodies` put them)."""
        body = self.bodies[index]
        objects = self._fcl_hulls[index] if hulls else self._fcl_bodies[index]
        if frames is None:
            return objects
        frame = frames[body.joint]
        for obj, (_, offset) in zip(objects, body.shapes):
            if obj is not None:
                obj.setTransform(fcl_transform(frame @ offset))
        return objects

    def _place_bodies(self, frames: np.ndarray) -> None:
        """Moves every body's FCL objects and hulls to the state `frames` (FCL alone, once per state)."""
        for index in range(len(self.bodies)):
            self._body_objects(index, frames)
            self._body_objects(index, frames, hulls=True)

    def _exact_pair(self, pair: tuple[int, int, bool], frames: np.ndarray | None, margin: float = 0.0) -> bool:
        """FCL: True when the pair is in contact (or, with a margin, closer than it); `frames` None:
        the bodies are placed already.

        Against obstacles, convex hulls (which contain their meshes) are tried first: shape pairs
        whose hulls are apart are apart; only the others are asked of the meshes. Two moving
        bodies that reach FCL are near each other (their pair table and sphere trees could not
        clear them): their hulls overlap in ~98 % of cases on the UR5, so they go to the meshes.
        """
        i, j, other_is_body = pair
        mine = self._body_objects(i, frames)
        others = self._body_objects(j, frames) if other_is_body else self.obstacles[j].objects
        if margin > 0.0:  # distance is <= 0 in contact
            return any(fcl.distance(a, b, _DISTANCE, fcl.DistanceResult()) <= margin for a in mine for b in others)
        if other_is_body:
            return any(fcl.collide(a, b, _REQUEST, fcl.CollisionResult()) > 0 for a in mine for b in others)
        my_hulls = self._body_objects(i, frames, hulls=True)
        other_hulls = self.obstacles[j].hulls
        for a, ha in zip(mine, my_hulls, strict=True):
            for b, hb in zip(others, other_hulls, strict=True):
                if ha is None and hb is None:
                    if fcl.collide(a, b, _REQUEST, fcl.CollisionResult()) > 0:
                        return True
                elif fcl.collide(ha or a, hb or b, _REQUEST, fcl.CollisionResult()) > 0:
                    if fcl.collide(a, b, _REQUEST, fcl.CollisionResult()) > 0:
                        return True
        return False

    def _name(self, pair: tuple[int, int, bool]) -> Contact:
        i, j, other_is_body = pair
        return Contact(self.bodies[i].name, (self.bodies[j] if other_is_body else self.obstacles[j]).name)

    # ---- public checks ---------------------------------------------------------------------
    def valid_states(
        self, states: np.ndarray, stop_at_first: bool = False, step: np.ndarray | None = None
    ) -> np.ndarray:
        """Collision-free mask (S,) for states (S, dof): exact, accelerated by the sphere trees.

        With `step` (the largest joint change to the neighbouring states), each state must also
        keep every pair apart by half of what the step can move them relative to each other:
        then nothing can touch anywhere between neighbouring states either.
        """
        return self._classify(states, stop_at_first, step)[0]

    def _classify(
        self,
        states: np.ndarray,
        stop_at_first: bool = False,
        step: np.ndarray | None = None,
        spacing: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """valid_states, and which states passed near contact: leaves touched (the triangles or FCL
        cleared the pair), or, with `spacing` (the joint change to the neighbouring samples), a
        pair table's clearance was under half of what that change can move the pair. (Two
        neighbours with clearances c1 and c2 keep the pair apart all the way between them when
        c1 + c2 exceeds that motion: the distance changes at most linearly with it.)"""
        states = np.asarray(states, dtype=float).reshape(-1, self.chain.dof)
        if self._kernel is None:
            return self._classify_by_fcl(states, stop_at_first, step, spacing)
        body_margin, pair_margin = self._margins(step)
        near_body, near_pair = self._margins(spacing)
        frames, suspects, colliding, near = self._kernel.check_states(
            states, body_margin, pair_margin, near_body, near_pair
        )
        valid = ~colliding
        if stop_at_first and colliding.any():
            valid[int(np.argmax(colliding)) :] = False  # what follows the first contact is not examined
        current, placed = -1, None
        for s, i, j, is_body in suspects.tolist():  # in state order
            if not valid[s]:
                continue
            if s != current:
                current, placed = s, _homogeneous(frames[s])
            pair = (i, j, bool(is_body))
            margin = 0.0
            if step is not None:
                margin = float(pair_margin[self._pair_index[(i, j)]] if is_body else body_margin[i])
            if self._exact_pair(pair, placed, margin):
                valid[s] = False
                if stop_at_first:
                    valid[s + 1 :] = False  # not examined: the caller only needs the first failure
                    break
        return valid, near

    # ---- FCL alone (no kernel library) ----------------------------------------------------------
    def _bounding_spheres(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Centre (joint frame) and radius of each body's tree root; centre and radius of a sphere
        around each obstacle's parts (infinite for the OctoMap, whose part the kernel model makes)."""
        body_c = np.array([b.tree.centers[b.tree.root] for b in self.bodies]).reshape(-1, 3)
        body_r = np.array([b.tree.radii[b.tree.root] for b in self.bodies])
        obs_c, obs_r = np.zeros((len(self.obstacles), 3)), np.full(len(self.obstacles), np.inf)
        for o, obs in enumerate(self.obstacles):
            if obs.parts:
                bounds = np.array([part.bound for part in obs.parts])
                obs_c[o] = bounds[:, :3].mean(axis=0)
                obs_r[o] = float(np.max(np.linalg.norm(bounds[:, :3] - obs_c[o], axis=1) + bounds[:, 3]))
        return body_c, body_r, obs_c, obs_r

    def _pair_values(self, per_body: np.ndarray | None, per_pair: np.ndarray | None) -> np.ndarray:
        """Per checked pair, the body's value (against obstacles) or the body pair's; zeros without."""
        if per_body is None:
            return np.zeros(len(self._pairs))
        return np.array([per_pair[self._pair_index[(i, j)]] if b else per_body[i] for i, j, b in self._pairs])

    def _classify_by_fcl(
        self, states: np.ndarray, stop_at_first: bool, step: np.ndarray | None, spacing: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """_classify by FCL alone: each pair within reach of its bounding spheres is decided by FCL;
        near contact: some pair is within the near margin (module docstring)."""
        valid, near = np.ones(len(states), dtype=bool), np.zeros(len(states), dtype=bool)
        if not len(states) or not self._pairs:
            return valid, near
        margin = self._pair_values(*self._margins(step))
        near_margin = self._pair_values(*self._margins(spacing))
        frames = self.joint_frames(states)
        body_c, body_r, obs_c, obs_r = self._bounds
        at = frames[:, [b.joint for b in self.bodies]]  # (S, B, 4, 4)
        centres = np.einsum("sbij,bj->sbi", at[..., :3, :3], body_c) + at[..., :3, 3]
        i, j, is_body = (np.array(column) for column in zip(*self._pairs))
        other_c, other_r = np.empty((len(states), len(self._pairs), 3)), np.empty(len(self._pairs))
        other_c[:, ~is_body], other_r[~is_body] = obs_c[j[~is_body]], obs_r[j[~is_body]]
        other_c[:, is_body], other_r[is_body] = centres[:, j[is_body]], body_r[j[is_body]]
        gap = np.linalg.norm(centres[:, i] - other_c, axis=2) - body_r[i] - other_r  # (S, P), at most the distance
        for s in range(len(states)):
            reach = np.nonzero(gap[s] <= np.maximum(margin, near_margin))[0].tolist()
            if reach:
                self._place_bodies(frames[s])
            for p in reach:
                pair = self._pairs[p]
                if gap[s, p] <= margin[p]:
                    # in contact, or with a margin within it (as _exact_pair, stand-ins first)
                    if self._within(pair, float(margin[p])) if margin[p] > 0 else self._exact_pair(pair, None):
                        valid[s] = False
                        break
                if not near[s] and gap[s, p] <= near_margin[p] and near_margin[p] > 0:
                    near[s] = self._within(pair, float(near_margin[p]))
            if stop_at_first and not valid[s]:
                valid[s + 1 :] = False  # not examined: the caller only needs the first failure
                break
        return valid, near

    def _within(self, pair: tuple[int, int, bool], distance: float) -> bool:
        """Is the pair (bodies placed) at most `distance` apart (FCL distance)? Shape pairs whose convex
        stand-ins (hulls of meshes, primitives themselves) are farther are not; only the others are
        asked of the shapes."""
        i, j, other_is_body = pair
        mine = zip(self._fcl_bodies[i], self._fcl_hulls[i])
        if other_is_body:
            others = list(zip(self._fcl_bodies[j], self._fcl_hulls[j]))
        else:
            others = list(zip(self.obstacles[j].objects, self.obstacles[j].hulls))
        for a, ha in mine:
            for b, hb in others:
                if fcl.distance(ha or a, hb or b, _DISTANCE, fcl.DistanceResult()) > distance:
                    continue
                if (ha is None and hb is None) or fcl.distance(a, b, _DISTANCE, fcl.DistanceResult()) <= distance:
                    return True
        return False

    def _margins(self, step: np.ndarray | None) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Half the largest relative displacement a joint step causes, per body (vs obstacles) and pair."""
        if step is None:
            return None, None
        step = np.abs(np.asarray(step, dtype=float))
        return 0.5 * self._levers @ step, 0.5 * self._pair_levers @ step

    def is_valid(self, q: np.ndarray) -> bool:
        """True when configuration q is collision-free."""
        return bool(self.valid_states(q)[0])

    def contacts(self, q: np.ndarray) -> list[Contact]:
        """Every contact at configuration q, from FCL on all checked pairs (no sphere shortcut)."""
        frames = self.joint_frames(np.asarray(q, dtype=float).reshape(1, -1))[0]
        return [self._name(p) for p in self._pairs if self._exact_pair(p, frames)]

    def _edge_in_rounds(self, a: np.ndarray, b: np.ndarray, resolution: float, refine: int) -> bool | None:
        """motion_valid's samples and refinement in kernel rounds, FCL on each round's suspects
        (one compiled edge check per resolution and refinement, kept); None without the kernel."""
        if self._kernel is None:
            return None
        check = self._edge_checks.get((resolution, refine))
        if check is None:
            check = self._edge_checks[(resolution, refine)] = self.edge_check(resolution, refine)
        return check(a, b)

    def edge_check(self, resolution: float, refine: int = REFINE_NEAR_CONTACT, parallel: bool = True) -> EdgeCheck:
        """motion_valid (sampled, without max_displacement) as a C function for compiled planners;
        `parallel`: each edge's rounds of states are checked on all cores. NativeBuildError when the
        kernel library is unavailable on this machine (the checker then answers with FCL alone)."""
        if self._kernel is None:
            raise NativeBuildError(f"no compiled edge check: {sphere_kernel.status().message}")
        return self._kernel.edge_check(resolution, refine, SPLIT_EDGES_FROM, self._any_contact, parallel)

    def _any_contact(self, frames: np.ndarray, suspects: np.ndarray) -> bool:
        """Is some suspect row (state, body, other, is_body) a contact by FCL?"""
        current, placed = -1, None
        for s, i, j, is_body in suspects.tolist():
            if s != current:
                current, placed = s, _homogeneous(frames[s])
            if self._exact_pair((i, j, bool(is_body)), placed):
                return True
        return False

    def motion_valid(
        self,
        a: np.ndarray,
        b: np.ndarray,
        resolution: float,
        max_displacement: float | None = None,
        refine: int = REFINE_NEAR_CONTACT,
    ) -> bool:
        """True when the straight joint-space segment a -> b is free.

        Samples are at most `resolution` apart in every joint. Around samples that pass close to
        something (leaves touched, or a pair table's clearance is under half of what the move to
        the next sample can close), the segment is sampled again at half, then a quarter of that spacing
        (`refine` halvings): thin contacts hide next to near samples.
        With `max_displacement` (m) the whole motion is checked, not only its samples: samples
        then also move no point of the robot by more than that, and each is checked with the
        margin of `valid_states(step=...)` (at most half of it), which covers the motion between
        them. The end and every eighth sample go first: most blocked edges fail there, at a
        fraction of the cost of the batch.
        """
        if max_displacement is None:
            done = self._edge_in_rounds(a, b, resolution, refine)
            if done is not None:
                return done
        delta = np.abs(b - a)
        steps = sample_steps(float(np.max(delta)), resolution)
        if max_displacement is not None and len(self.bodies):
            steps = max(steps, math.ceil(float(np.max(self._levers @ delta)) / max_displacement))
        t = np.arange(steps + 1) / steps
        step = (b - a) / steps if max_displacement is not None else None
        if steps < SPLIT_EDGES_FROM:
            parts = [t[::-1]]  # one batch costs less than two calls
        else:
            first = np.zeros(steps + 1, dtype=bool)
            first[::-8] = True
            parts = [t[first], t[~first]]
        near_t = []
        spacing = (b - a) / steps
        for part in parts:
            valid, near = self._classify(a + part[:, None] * (b - a), True, step, spacing)
            if not np.all(valid):
                return False
            near_t.append(part[near])
        if max_displacement is not None:
            return True  # the margins already cover the motion between samples
        near_t = np.concatenate(near_t)
        for level in range(1, refine + 1):
            if not len(near_t):
                break
            half = 1.0 / (steps * 2**level)
            probe = np.unique(np.concatenate([near_t - half, near_t + half]))
            probe = probe[(probe > 0.0) & (probe < 1.0)]
            valid, near = self._classify(a + probe[:, None] * (b - a), True, None, spacing / 2**level)
            if not np.all(valid):
                return False
            near_t = probe[near]
        return True
