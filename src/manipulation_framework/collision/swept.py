"""The solid a body sweeps when its joint turns a full circle, as a closed mesh holding it.

A link pair whose relative pose depends on three joints cannot have a pair table over all
three (decision 40), but when the outer link turns about its own joint (the UR wrist 3 and the
tool flange behind it), the solid it sweeps about that axis depends on the other two joints
only; its distance to the inner link is a lower bound of the pair's distance at any angle of
the third joint, and that can be tabulated over two joints like any other pair. A few mesh
leaves that stick out of an otherwise round body (the wrist 3 connector) are left out of the
solid: the collision kernel tests their spheres itself (decision 47).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..runtime.cache import cached_arrays, content_key
from .sphere_trees import SphereTree, tree_digest

#: height (m) of the axial slabs whose largest radius makes the profile
SLAB = 0.002
#: sides of the polygons that stand in for the circles (their radius is grown to hold them)
SIDES = 32
#: a sweep is worth a table when the body's centroid is this close to the axis, in sweep radii
#: (a finger beside the axis sweeps a ring many times its size)
CENTRED = 0.25


#: angular bins in which a body's radius "all around" its axis is judged, per slab
BINS = 16
#: a mesh leaf reaching this far (m) beyond its slabs' all-around radius is an outlier (a
#: connector on the UR wrist 3): it stays out of the solid and is checked by its sphere ...
OUTLIER_REACH = 0.001
#: ... unless the outliers are more than this share of the leaves (the body is not round at all)
OUTLIER_SHARE = 0.25
#: outliers are left out of the solid when they are this many leaves at most (each costs a
#: sphere test where the solid's table clears the pair) and it shrinks the solid by this much (m)
MAX_OUTLIERS = 32
MIN_GAIN = 0.002


@dataclass(frozen=True)
class SweptSolid:
    """A staircase solid of revolution about an axis through the origin of its frame, holding
    what the body's leaves other than `outliers` sweep."""

    axis: np.ndarray  # (3,) unit, in the body's joint frame
    edges: np.ndarray  # (K + 1,) slab boundaries along the axis (m)
    radius: np.ndarray  # (K,) largest distance from the axis of anything in each slab, 0 empty
    vertices: np.ndarray  # (V, 3) closed surface (polygons circumscribing the circles)
    triangles: np.ndarray  # (T, 3) int
    centre_offset: float  # distance of the body's leaf centroid from the axis (m)
    outliers: np.ndarray  # (L,) tree nodes: mesh leaves left out of the solid (reaching out of it)
    outlier_reach: float  # m: no point of the outliers' spheres is farther from the solid (inf: unknown)

    @property
    def tight(self) -> bool:
        """Is the body about as round about the axis as its sweep (its leaves centred on the axis)?"""
        return self.centre_offset <= CENTRED * float(self.radius.max())

    def holds(self, points: np.ndarray) -> np.ndarray:
        """Which points (N, 3) lie inside the circles' solid (which holds the mesh's)."""
        along = points @ self.axis
        off_axis = np.linalg.norm(points - np.outer(along, self.axis), axis=1)
        inside = (along >= self.edges[0] - 1e-9) & (along <= self.edges[-1] + 1e-9)  # the ends count
        slab = np.clip(np.searchsorted(self.edges, along, side="right") - 1, 0, len(self.radius) - 1)
        grown = self.radius / math.cos(math.pi / SIDES)
        inside[inside] &= off_axis[inside] <= grown[slab[inside]]
        return inside


def swept_solid(tree: SphereTree, axis: np.ndarray) -> SweptSolid:
    """The solid the tree's geometry (its mesh triangles and its solid leaves) sweeps turning about
    `axis`, but for outlying mesh leaves that would make it much larger than the body (see
    `outlying_leaves`); computed once per machine (cached by the tree's content and the axis: a warm
    start needs it for the pair tables' keys)."""
    axis_key = tuple(float(x) for x in axis)
    return tree.derived(("swept", axis_key), lambda t: _stored_swept(t, axis_key))


_ARRAYS = ("axis", "edges", "radius", "vertices", "triangles", "outliers", "numbers")


def _stored_swept(tree: SphereTree, axis: tuple[float, ...]) -> SweptSolid:
    key = content_key("swept", tree_digest(tree), repr(axis), sources=[Path(__file__)])

    def build() -> dict[str, np.ndarray]:
        solid = _swept(tree, axis)
        arrays = {name: getattr(solid, name) for name in _ARRAYS[:-1]}
        return {**arrays, "numbers": np.array([solid.centre_offset, solid.outlier_reach])}

    a = cached_arrays("swept_solids", key, build, _ARRAYS)
    for name in _ARRAYS:
        a[name].setflags(write=False)
    numbers = a["numbers"]
    return SweptSolid(
        a["axis"],
        a["edges"],
        a["radius"],
        a["vertices"],
        a["triangles"],
        float(numbers[0]),
        a["outliers"].astype(np.int64),
        float(numbers[1]),
    )


def _ring_basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors that span the plane normal to the axis."""
    u = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    return u, np.cross(axis, u)


def leaf_of_triangle(tree: SphereTree) -> np.ndarray:
    """The leaf node holding each row of tree.triangles."""
    owner = np.full(len(tree.triangles), -1)
    for leaf in tree.leaves:
        count = int(tree.tri_count[leaf])
        if count:
            owner[tree.tri_start[leaf] : tree.tri_start[leaf] + count] = leaf
    return owner


def outlying_leaves(tree: SphereTree, axis: np.ndarray) -> np.ndarray:
    """Mesh leaves that reach more than OUTLIER_REACH beyond the radius the body has all around the
    axis in their slabs (none when they are more than OUTLIER_SHARE of the leaves)."""
    triangles = tree.triangles
    if triangles is None or not len(triangles):
        return np.zeros(0, dtype=np.int64)
    u, v = _ring_basis(axis)
    # corners, edge midpoints and centroids: the radius in each (slab, angular bin)
    mids = 0.5 * (triangles + np.roll(triangles, -1, axis=1))
    points = np.concatenate([triangles, mids, triangles.mean(axis=1, keepdims=True)], axis=1)  # (T, 7, 3)
    along, x, y = points @ axis, points @ u, points @ v
    off = np.hypot(x, y)
    slab = np.floor((along - along.min()) / SLAB).astype(int)
    bins = ((np.arctan2(y, x) + math.pi) / (2 * math.pi) * BINS).astype(int) % BINS
    most = np.zeros((int(slab.max()) + 1, BINS))
    np.maximum.at(most, (slab, bins), off)
    around = most.min(axis=1)  # 0 where some direction has nothing
    excess = np.max(off - around[slab], axis=1)  # per triangle
    owner = leaf_of_triangle(tree)
    out = np.unique(owner[excess > OUTLIER_REACH])
    mesh_leaves = int(np.count_nonzero(tree.tri_count[tree.leaves]))
    if len(out) > OUTLIER_SHARE * mesh_leaves:
        return np.zeros(0, dtype=np.int64)
    return out.astype(np.int64)


def _swept(tree: SphereTree, axis: tuple[float, ...]) -> SweptSolid:
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    outliers, outlier_reach = np.zeros(0, dtype=np.int64), 0.0
    edges, radius = _profile(tree, axis, outliers)
    if tree.triangles is not None and len(tree.triangles):
        candidates = outlying_leaves(tree, axis)
        if 0 < len(candidates) <= MAX_OUTLIERS:
            core_edges, core_radius = _profile(tree, axis, candidates)
            if float(radius.max() - core_radius.max()) >= MIN_GAIN:
                outliers, edges, radius = candidates, core_edges, core_radius
                outlier_reach = _reach_beyond(tree, axis, outliers, edges, radius)
    vertices, triangles = _revolve(axis, edges, radius)
    centroid = tree.centers[tree.leaves].mean(axis=0)
    centre_offset = float(np.linalg.norm(centroid - (centroid @ axis) * axis))
    for shared in (axis, edges, radius, vertices, triangles, outliers):
        shared.setflags(write=False)
    return SweptSolid(axis, edges, radius, vertices, triangles, centre_offset, outliers, outlier_reach)


def _reach_beyond(
    tree: SphereTree, axis: np.ndarray, leaves: np.ndarray, edges: np.ndarray, radius: np.ndarray
) -> float:
    """How far the leaves' spheres reach beyond the solid of the profile: a point at height z and
    distance rho from the axis is within max(0, rho - radius(z)) of the solid's disc there."""
    c, r = tree.centers[leaves], tree.radii[leaves]
    along = c @ axis
    off = np.linalg.norm(c - np.outer(along, axis), axis=1)
    first = np.searchsorted(edges, along - r, side="right") - 1
    last = np.searchsorted(edges, along + r, side="right") - 1
    if np.any(first < 0) or np.any(last >= len(radius)):
        return math.inf  # beyond the solid's ends
    lowest = np.array([radius[a : b + 1].min() for a, b in zip(first, last)])
    if np.any(lowest <= 0):
        return math.inf
    return float(np.max(np.maximum(off + r - lowest, 0.0)))


def _profile(tree: SphereTree, axis: np.ndarray, left_out: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Slab boundaries along the axis and each slab's largest distance from it, of the tree's
    geometry but the leaves `left_out`."""
    # intervals along the axis and the largest distance from it: a triangle's distance from the
    # axis is convex over it, so its corners bound it; a solid leaf is bounded by its sphere
    spans, reach = [], []
    if tree.triangles is not None and len(tree.triangles):
        kept = tree.triangles[~np.isin(leaf_of_triangle(tree), left_out)]
        along = kept @ axis  # (T, 3)
        off = np.linalg.norm(kept - along[..., None] * axis, axis=2)
        spans.append(np.stack([along.min(axis=1), along.max(axis=1)], axis=1))
        reach.append(off.max(axis=1))
    solid = tree.leaves if tree.tri_count is None else tree.leaves[tree.tri_count[tree.leaves] == 0]
    if len(solid):
        c, r = tree.centers[solid], tree.radii[solid]
        along = c @ axis
        spans.append(np.stack([along - r, along + r], axis=1))
        reach.append(np.linalg.norm(c - np.outer(along, axis), axis=1) + r)
    spans, reach = np.concatenate(spans), np.concatenate(reach)
    low, high = float(spans[:, 0].min()), float(spans[:, 1].max())
    count = max(1, math.ceil((high - low) / SLAB))
    edges = low + SLAB * np.arange(count + 1)
    edges[-1] = max(edges[-1], high)
    first = np.clip(np.floor((spans[:, 0] - low) / SLAB).astype(int), 0, count - 1)
    last = np.clip(np.floor((spans[:, 1] - low) / SLAB).astype(int), 0, count - 1)
    radius = np.zeros(count)
    for k in range(int(np.max(last - first)) + 1):  # each span marks every slab it crosses
        covered = first + k <= last
        np.maximum.at(radius, first[covered] + k, reach[covered])
    return edges, radius


def _revolve(axis: np.ndarray, edges: np.ndarray, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The closed surface of the staircase profile turned about the axis, polygons outside the circles."""
    u, v = _ring_basis(axis)
    grown = radius / math.cos(math.pi / SIDES)
    # the profile: from the axis out to each slab's radius and back, slab after slab
    profile = [(edges[0], 0.0)]
    for k, r in enumerate(grown):
        profile += [(edges[k], r), (edges[k + 1], r)]
    profile.append((edges[-1], 0.0))
    profile = [p for i, p in enumerate(profile) if i == 0 or p != profile[i - 1]]
    # a run of equal radii is one band
    profile = [
        p
        for i, p in enumerate(profile)
        if i in (0, len(profile) - 1) or not (profile[i - 1][1] == p[1] == profile[i + 1][1])
    ]
    angles = 2.0 * math.pi * np.arange(SIDES) / SIDES
    ring = np.outer(np.cos(angles), u) + np.outer(np.sin(angles), v)  # (SIDES, 3)
    vertices, rings = [], []
    for z, r in profile:
        start = len(vertices)
        vertices += [z * axis] if r == 0.0 else list(z * axis + r * ring)
        rings.append(np.arange(start, len(vertices)))
    triangles = []
    for ring_a, ring_b in zip(rings[:-1], rings[1:]):
        if len(ring_a) == 1 and len(ring_b) == 1:
            continue
        for s in range(SIDES):
            t = (s + 1) % SIDES
            if len(ring_a) == 1:
                triangles.append((ring_a[0], ring_b[s], ring_b[t]))
            elif len(ring_b) == 1:
                triangles.append((ring_a[s], ring_b[0], ring_a[t]))
            else:
                triangles += [(ring_a[s], ring_b[s], ring_b[t]), (ring_a[s], ring_b[t], ring_a[t])]
    return np.array(vertices), np.array(triangles, dtype=np.int64)


def surface_pieces(triangles: np.ndarray) -> np.ndarray:
    """One corner of each connected piece of a triangle soup (T, 3, 3) whose shared corners coincide."""
    corners, index = np.unique(triangles.reshape(-1, 3), axis=0, return_inverse=True)
    faces = index.reshape(-1, 3)
    rows = np.concatenate([faces[:, 0], faces[:, 1]])
    cols = np.concatenate([faces[:, 1], faces[:, 2]])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(corners), len(corners)))
    count, label = connected_components(graph, directed=False)
    first = np.unique(label, return_index=True)[1]
    return corners[first]
