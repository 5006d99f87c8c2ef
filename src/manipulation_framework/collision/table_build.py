"""Pair tables for an assembly: distance tables of near robot link pairs whose relative pose
depends on at most two joints, and for three-joint pairs the table of the inner link against the
outer one's sweep about its joint (decision 40). Distances come from FCL, contact witnesses from
the kernel."""

from __future__ import annotations

import dataclasses
import functools
from collections import OrderedDict
from dataclasses import dataclass, field

import fcl
import numpy as np

from ..model.shapes import Mesh
from ..runtime.forked import map_rows
from .assembly import Assembly, Pair
from .exact import ExactQueries
from .fcl_shapes import fcl_transform
from .kernel_build import TreeLayout
from .kernel_model import KernelModel
from .pair_tables import NEAR, PairTable, pair_table, table_key
from .sphere_trees import tree_digest
from .swept import SweptSolid, surface_pieces, swept_solid

#: a link pair over at most two joints, or a link on the first two joints and a static link, gets
#: a table when this share of SAMPLES random states brings them within TABLE_NEAR (m): the Panda's
#: hand is 5.2 cm from its link5 in the median state, but within 3 cm in a fifth of them, and its
#: sphere trees send such states to FCL (decision 126)
SAMPLES = 96
TABLE_NEAR_SHARE = 0.2
TABLE_NEAR = 0.05
#: a link pair over three joints gets the table of its outer link's sweep when this share of
#: these many random states brings them within pair_tables.NEAR
SWEPT_NEAR_SHARE = 0.1
SWEPT_SAMPLES = 96
_DISTANCE = fcl.DistanceRequest()


@dataclass
class TableSet:
    """An assembly's pair tables and, per pair, which table (or -1) the kernel reads."""

    tables: list[PairTable] = field(default_factory=list)
    table_tri: list[tuple[int, int]] = field(default_factory=list)  # per table: first triangle of its two trees
    pair_table: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))  # (body pairs,)
    bo_table: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=np.int32))  # (B, O)
    # per body pair: kernel nodes of the outer body that its table's sweep leaves out, whether that
    # body is the pair's second, and how far (m) those nodes reach beyond the sweep
    pair_residual: list[tuple[np.ndarray, bool, float]] = field(default_factory=list)

    def with_tables(self, kernel: KernelModel) -> KernelModel:
        """The kernel model reading these tables (the same model when there are none)."""
        if not self.tables:
            return kernel
        return dataclasses.replace(
            kernel,
            tables=self.tables,
            pair_table=self.pair_table,
            bo_table=self.bo_table,
            pair_residual=self.pair_residual,
            table_tri=np.array(self.table_tri, dtype=np.int64).reshape(-1, 2),
        )


class _Measures:
    """The FCL distances (and kernel witnesses) a table is built from."""

    def __init__(self, assembly: Assembly, exact: ExactQueries, kernel: KernelModel, layout: TreeLayout) -> None:
        self.assembly, self.exact, self.kernel, self.layout = assembly, exact, kernel, layout

    def pair(self, pair: Pair, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per state, the pair's distance (-1 in contact) and two intersecting triangles (relative to
        its trees) or -1: distances by FCL, the triangles of the contacts by the kernel (whose
        exhaustive search costs more than FCL where the pair is apart)."""
        distance = map_rows(functools.partial(self.exact.distances, pair), states)  # FCL only: no OpenMP
        touching = distance <= 0
        distance[touching] = -1.0
        local = np.full(len(states), -1, dtype=np.int64)
        if touching.any():
            found = self.kernel.witness(states[touching], *pair)
            first_a, first_b = self.layout.triangles(pair)
            local[touching] = np.where(
                found < 0, -1, ((found >> 32) - first_a << 32) | ((found & 0xFFFFFFFF) - first_b)
            )
        return distance, local

    def swept(self, inner: int, outer: int, solid: SweptSolid, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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
        bodies = self.assembly.bodies
        body = bodies[inner]
        # surfaces apart: each connected piece of the inner body is wholly inside or outside
        points = [surface_pieces(body.tree.triangles)] if body.tree.triangles is not None else []
        points += [offset[None, :3, 3] for g, offset in body.geometry if not isinstance(g, Mesh)]  # centres
        points = np.concatenate(points)

        def distances(states: np.ndarray) -> np.ndarray:
            out = np.empty(len(states))
            for s, frames in enumerate(self.assembly.joint_frames(states)):
                to_outer = np.linalg.inv(frames[bodies[outer].joint]) @ frames[body.joint]
                if solid.holds(points @ to_outer[:3, :3].T + to_outer[:3, 3]).any():
                    out[s] = -1.0
                    continue
                swept.setTransform(fcl_transform(frames[bodies[outer].joint]))
                mine = self.exact.body_objects(inner, frames)
                out[s] = min(fcl.distance(a, swept, _DISTANCE, fcl.DistanceResult()) for a in mine)
            return out

        distance = map_rows(distances, states)
        distance[distance <= 0] = -1.0
        return distance, np.full(len(states), -1, dtype=np.int64)


#: table sets of recent robots (the tables depend on the robot alone): a new world reuses them
_RECENT: OrderedDict[tuple, tuple[tuple, TableSet]] = OrderedDict()
RECENT_SETS = 8


def build_tables(assembly: Assembly, exact: ExactQueries, kernel: KernelModel, layout: TreeLayout) -> TableSet:
    """The assembly's pair tables: those of the same robot bodies, links and layout made for an
    earlier world when there are (tables hold robot links only, and robot links come first among
    the bodies and the obstacles), else read from the disk cache or built."""
    robot = [o for o, obs in enumerate(assembly.obstacles) if obs.robot_link]
    n_robot = len(robot)
    if robot != list(range(n_robot)):  # robot links not first: no reuse
        return _build_tables(assembly, exact, kernel, layout)
    # tables are of robot links at lasting poses: a finger's or a held object's tree is not kept
    trees = tuple(b.tree if assembly.is_link(i) else None for i, b in enumerate(assembly.bodies))
    key = (
        tuple(None if tree is None else id(tree) for tree in trees),
        id(assembly.chain),
        tuple(b.joint for b in assembly.bodies),
        # a loose link's pose (another arm's, moved by joints outside the group) has no table: not in the key
        b"".join(
            p.pose.tobytes() + p.size.tobytes()
            for o in assembly.obstacles[:n_robot]
            if not o.transient
            for p in o.parts
        ),
        assembly.check[:, :n_robot].tobytes(),
        tuple(assembly.body_pairs),
        tuple(layout.body_node),
        tuple(layout.body_triangle),
        tuple(layout.obstacle_triangle[:n_robot]),
    )
    hit = _RECENT.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[0][0], trees)) and hit[0][1] is assembly.chain:
        _RECENT.move_to_end(key)
        kept = hit[1]
        bo_table = np.full((len(assembly.bodies), len(assembly.obstacles)), -1, dtype=np.int32)
        bo_table[:, :n_robot] = kept.bo_table[:, :n_robot]
        return dataclasses.replace(kept, bo_table=bo_table)
    out = _build_tables(assembly, exact, kernel, layout)
    _RECENT[key] = ((trees, assembly.chain), out)  # the trees and chain kept: their ids stay theirs
    while len(_RECENT) > RECENT_SETS:
        _RECENT.popitem(last=False)
    return out


def _build_tables(assembly: Assembly, exact: ExactQueries, kernel: KernelModel, layout: TreeLayout) -> TableSet:
    """The assembly's pair tables (read from the disk cache, or built and stored there)."""
    bodies, obstacles, chain = assembly.bodies, assembly.obstacles, assembly.chain
    joints = chain.joints
    span, reach, levers_of = assembly.span, assembly.reach, assembly.levers
    measures = _Measures(assembly, exact, kernel, layout)
    out = TableSet(
        pair_table=np.full(len(assembly.body_pairs), -1, dtype=np.int32),
        bo_table=np.full((len(bodies), len(obstacles)), -1, dtype=np.int32),
        pair_residual=[(np.zeros(0, dtype=np.int64), False, 0.0)] * len(assembly.body_pairs),
    )
    # drawn by each joint's place on its branch, and keyed so: an arm's tables are the same whether it
    # is a group of its own or one of a group of groups
    samples = chain.branch_samples(SAMPLES, 0)
    swept_samples = chain.branch_samples(SWEPT_SAMPLES, 2)
    probes = chain.branch_samples(3, 1)
    probe_frames = assembly.joint_frames(probes)

    def tabulate(pair, deps, levers, geometry: bytes, relative: np.ndarray, measure=None) -> int:
        if any(joints[k].type == "prismatic" for k in deps):
            return -1
        places = tuple(chain.depths[k] for k in deps)
        key = table_key(geometry, np.round(relative, 9).tobytes(), f"{places}", np.round(levers, 9).tobytes())
        if measure is None:  # the pair itself
            measure, judged, share, near = functools.partial(measures.pair, pair), samples, TABLE_NEAR_SHARE, TABLE_NEAR
        else:  # a sweep: near in folded poses only
            judged, share, near = swept_samples, SWEPT_NEAR_SHARE, NEAR
        table = pair_table(measure, deps, levers, judged, key, share, near)
        if table is None:
            return -1
        out.tables.append(table)
        out.table_tri.append(layout.triangles(pair))
        return len(out.tables) - 1

    for p, (i, j) in enumerate(assembly.body_pairs):
        inner, outer = sorted((i, j), key=lambda k: bodies[k].joint)
        ji, jj = bodies[inner].joint, bodies[outer].joint
        if ji not in chain.ancestors(jj):
            continue  # on two branches (two arms of one group): their trees decide
        deps = assembly.between(ji, jj)
        if len(deps) > 3 or not assembly.is_link(i) or not assembly.is_link(j):
            continue
        # relative motion: the smaller of the two bodies' lever arms about each joint bounds it
        levers = np.array([min(reach[inner] + span(ji, k), levers_of[outer, k]) for k in deps])
        relative = np.linalg.inv(probe_frames[:, ji]) @ probe_frames[:, jj]
        geometry = tree_digest(bodies[i].tree) + tree_digest(bodies[j].tree)  # cached with the trees
        if len(deps) <= 2:
            out.pair_table[p] = tabulate((i, j, True), deps, levers, geometry, relative)
        elif joints[jj].type != "prismatic":  # the outer link's sweep about its joint: two joints left
            solid = swept_solid(bodies[outer].tree, joints[jj].axis)
            if not solid.tight:
                continue
            measure = functools.partial(measures.swept, inner, outer, solid)
            # the solid reaches a little farther from the joint than the body (slabs, polygons)
            solid_reach = max(reach[outer], float(np.max(np.linalg.norm(solid.vertices, axis=1))))
            levers = np.array([min(reach[inner] + span(ji, k), span(k, jj) + solid_reach) for k in deps[:2]])
            geometry += f"swept, near {SWEPT_NEAR_SHARE} of {SWEPT_SAMPLES}".encode() + solid.vertices.tobytes()
            out.pair_table[p] = tabulate((i, j, True), deps[:2], levers, geometry, relative, measure)
            if out.pair_table[p] >= 0 and len(solid.outliers):
                nodes = layout.body_node[outer] + solid.outliers
                out.pair_residual[p] = (nodes, outer == j, solid.outlier_reach)
    for o, obs in enumerate(obstacles):
        if not obs.robot_link or obs.transient:
            continue  # tables of lasting poses only: another arm's links move with every plan (its trees decide)
        parts = b"".join(part.pose.tobytes() + part.size.tobytes() + part.bound.tobytes() for part in obs.parts)
        for b, body in enumerate(bodies):
            deps = chain.ancestors(body.joint)
            if not assembly.check[b, o] or len(deps) > 2 or not assembly.is_link(b):
                continue
            origin = assembly.ref_frames[deps[0]][:3, 3]  # the first joint of the body's branch
            static_reach = max(float(np.linalg.norm(part.bound[:3] - origin) + part.bound[3]) for part in obs.parts)
            levers = np.array([min(static_reach + span(deps[0], k), levers_of[b, k]) for k in deps])
            geometry = parts + tree_digest(body.tree)
            out.bo_table[b, o] = tabulate((b, o, False), deps, levers, geometry, probe_frames[:, body.joint])
    return out
