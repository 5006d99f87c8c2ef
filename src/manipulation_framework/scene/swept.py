"""The solid a body sweeps when its joint turns a full circle, as a closed mesh holding it.

A link pair whose relative pose depends on three joints cannot have a pair table over all
three (decision 40), but when the outer link turns about its own joint (the UR wrist 3 and the
tool flange behind it), the solid it sweeps about that axis depends on the other two joints
only; its distance to the inner link is a lower bound of the pair's distance at any angle of
the third joint, and that can be tabulated over two joints like any other pair.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .sphere_trees import SphereTree

#: height (m) of the axial slabs whose largest radius makes the profile
SLAB = 0.002
#: sides of the polygons that stand in for the circles (their radius is grown to hold them)
SIDES = 32
#: a sweep is worth a table when the body's centroid is this close to the axis, in sweep radii
#: (a finger beside the axis sweeps a ring many times its size)
CENTRED = 0.25


@dataclass(frozen=True)
class SweptSolid:
    """A staircase solid of revolution about an axis through the origin of its frame."""

    axis: np.ndarray  # (3,) unit, in the body's joint frame
    edges: np.ndarray  # (K + 1,) slab boundaries along the axis (m)
    radius: np.ndarray  # (K,) largest distance from the axis of anything in each slab, 0 empty
    vertices: np.ndarray  # (V, 3) closed surface (polygons circumscribing the circles)
    triangles: np.ndarray  # (T, 3) int
    centre_offset: float  # distance of the body's leaf centroid from the axis (m)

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
    """The solid the tree's geometry (its mesh triangles and its solid leaves) sweeps turning about `axis`."""
    return _swept(tree, tuple(float(x) for x in axis))


@functools.lru_cache(maxsize=256)  # every checker of a robot asks again (trees are shared)
def _swept(tree: SphereTree, axis: tuple[float, ...]) -> SweptSolid:
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    # intervals along the axis and the largest distance from it: a triangle's distance from the
    # axis is convex over it, so its corners bound it; a solid leaf is bounded by its sphere
    spans, reach = [], []
    if tree.triangles is not None and len(tree.triangles):
        along = tree.triangles @ axis  # (T, 3)
        off = np.linalg.norm(tree.triangles - along[..., None] * axis, axis=2)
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
    vertices, triangles = _revolve(axis, edges, radius)
    centroid = tree.centers[tree.leaves].mean(axis=0)
    centre_offset = float(np.linalg.norm(centroid - (centroid @ axis) * axis))
    for shared in (axis, edges, radius, vertices, triangles):
        shared.setflags(write=False)
    return SweptSolid(axis, edges, radius, vertices, triangles, centre_offset)


def _revolve(axis: np.ndarray, edges: np.ndarray, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The closed surface of the staircase profile turned about the axis, polygons outside the circles."""
    u = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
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
