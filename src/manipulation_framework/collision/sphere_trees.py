"""Conservative sphere trees of shapes: every point of the (padded) shape lies in a leaf sphere.

Leaves are small (a few millimetres on meshes), so two bodies whose leaves stay apart are
apart, even when they pass within a centimetre of each other. Each inner node encloses
all the leaves below it. Meshes are covered as surfaces (as FCL treats them); boxes and
cylinders as solids.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere
from ..runtime.cache import cached_arrays, content_key, file_digest
from ..runtime.meshes import load_mesh
from .fcl_shapes import padded, vertex_normals

#: target leaf size on meshes (m): cell of the surface clustering
MESH_LEAF = 0.006
#: most leaves a box or cylinder is split into (its cells grow past MESH_LEAF to stay under)
SOLID_LEAVES = 512


@dataclass(frozen=True, eq=False)  # compared and hashed by identity: trees are cached and shared
class SphereTree:
    """Nodes of a binary sphere tree; leaves have left == right == -1; `root` is the top node."""

    centers: np.ndarray  # (N, 3)
    radii: np.ndarray  # (N,)
    left: np.ndarray  # (N,) int32
    right: np.ndarray  # (N,) int32
    root: int
    source: np.ndarray  # (N,) input index of each leaf (-1 at inner nodes)
    # mesh leaves hold their triangles (as FCL sees them, padding included): rows
    # tri_start[n] .. tri_start[n] + tri_count[n] of `triangles` (T, 3, 3)
    tri_start: np.ndarray | None = None
    tri_count: np.ndarray | None = None
    triangles: np.ndarray | None = None
    _derived: dict = field(default_factory=dict, init=False, repr=False)

    @property
    def leaves(self) -> np.ndarray:
        """Indices of the leaf nodes."""
        return np.nonzero(self.left < 0)[0]

    def derived(self, key: Hashable, compute: Callable[[SphereTree], Any]) -> Any:
        """`compute(self)`, computed once per key and kept with the tree (freed with it, unlike a
        module-level cache keyed by the tree, which would keep every tree it has seen alive)."""
        if key not in self._derived:
            self._derived[key] = compute(self)
        return self._derived[key]


def _enclose(points: np.ndarray, radii: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per segment of consecutive rows (starting at `starts`): a sphere holding all its spheres."""
    lo = np.minimum.reduceat(points - radii[:, None], starts, axis=0)
    hi = np.maximum.reduceat(points + radii[:, None], starts, axis=0)
    center = 0.5 * (lo + hi)
    counts = np.diff(np.append(starts, len(points)))
    reach = np.linalg.norm(points - np.repeat(center, counts, axis=0), axis=1) + radii
    return center, np.maximum.reduceat(reach, starts)


def _morton_order(points: np.ndarray) -> np.ndarray:
    """An order of the points along a Z curve (neighbours in space stay near in the order)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    cells = ((points - lo) / np.maximum(hi - lo, 1e-12) * 1023.0).astype(np.uint64)
    code = np.zeros(len(points), dtype=np.uint64)
    for bit in range(10):
        for axis in range(3):
            code |= ((cells[:, axis] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(3 * bit + axis)
    return np.argsort(code, kind="stable")


def build_tree(centers: np.ndarray, radii: np.ndarray) -> SphereTree:
    """A balanced tree over leaf spheres in Z-curve order; each node encloses its leaves."""
    if len(radii) == 0:
        raise ValueError("a sphere tree needs at least one leaf")
    order = _morton_order(centers)
    leaf_c, leaf_r = centers[order].astype(float), radii[order].astype(float)
    n = len(leaf_r)
    node_c, node_r = [leaf_c], [leaf_r]
    left, right = [np.full(n, -1)], [np.full(n, -1)]
    ids, starts = np.arange(n), np.arange(n)
    count = n
    while len(ids) > 1:
        pairs = len(ids) // 2
        merged = starts[0 : 2 * pairs : 2]
        seg_starts = np.append(merged, starts[-1]) if len(ids) % 2 else merged
        c, r = _enclose(leaf_c, leaf_r, seg_starts)
        new = count + np.arange(pairs)
        node_c.append(c[:pairs]), node_r.append(r[:pairs])
        left.append(ids[0 : 2 * pairs : 2]), right.append(ids[1 : 2 * pairs : 2])
        count += pairs
        ids, starts = (np.append(new, ids[-1]), seg_starts) if len(ids) % 2 else (new, merged)
    source = np.full(count, -1)
    source[:n] = order
    return SphereTree(
        np.concatenate(node_c),
        np.concatenate(node_r),
        np.concatenate(left).astype(np.int32),
        np.concatenate(right).astype(np.int32),
        int(ids[0]),
        source,
    )


def _mesh_leaves(mesh: Mesh, cell: float, padding: float) -> tuple[np.ndarray, ...]:
    """Triangles split to edges below `cell`, grouped by the cell of their centroid (cached on disk per
    mesh file, scale, cell and padding: a start-up reads them instead of splitting ~10^5 triangles).

    Returns leaf centres, radii, the triangles grouped by leaf (T, 3, 3) and each leaf's
    first triangle (k + 1 offsets). Vertices are pushed out along their normals by `padding`
    first, as fcl_geometry does, so the triangles are the padded surface FCL checks.
    """
    data = load_mesh(mesh.filename, tuple(mesh.scale))  # checks the file first
    key = content_key(
        "mesh_leaves",
        file_digest(Path(mesh.filename)),
        repr((tuple(map(float, mesh.scale)), float(cell), float(padding))),
        sources=[Path(__file__)],
    )
    names = ("centers", "radii", "tri", "start")
    arrays = cached_arrays("mesh_leaves", key, lambda: dict(zip(names, _split_mesh(data, cell, padding))), names)
    return tuple(arrays[n] for n in names)


def _split_mesh(data, cell: float, padding: float) -> tuple[np.ndarray, ...]:
    import trimesh

    vertices = data.vertices + padding * vertex_normals(data.vertices, data.triangles) if padding else data.vertices
    vertices, faces = trimesh.remesh.subdivide_to_size(vertices, data.triangles, max_edge=cell)
    tri = vertices[faces]  # (T, 3, 3)
    keys = np.floor(tri.mean(axis=1) / cell).astype(np.int64)
    _, group = np.unique(keys, axis=0, return_inverse=True)
    order = np.argsort(group.ravel(), kind="stable")
    tri = tri[order]
    groups = group.ravel()[order]
    first = np.nonzero(np.diff(np.concatenate([[-1], groups])))[0]
    centers, radii = _enclose(tri.reshape(-1, 3), np.zeros(3 * len(tri)), first * 3)
    return centers, radii, tri, np.append(first, len(tri))


def _grid_cells(size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres and cell size of a grid over a box of `size`, near MESH_LEAF, capped in count."""
    cell = MESH_LEAF
    while True:
        counts = np.maximum(np.ceil(size / cell - 1e-9).astype(int), 1)
        if counts.prod() <= SOLID_LEAVES:
            break
        cell *= 1.25
    step = size / counts
    axes = [-0.5 * size[i] + step[i] * (np.arange(counts[i]) + 0.5) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return grid, step


@functools.lru_cache(maxsize=1024)
def shape_cover(shape: Geometry, padding: float = 0.0) -> tuple[np.ndarray, ...]:
    """Leaf spheres covering the padded shape (shape frame): centres (k, 3), radii (k,), and for
    meshes the triangles of each leaf (T, 3, 3) with leaf offsets (k + 1); none for solids."""
    if isinstance(shape, Mesh):
        centers, radii, tri, start = _mesh_leaves(shape, MESH_LEAF, padding)
    else:
        grown = padded(shape, padding)
        if isinstance(grown, Sphere):
            centers, radii = np.zeros((1, 3)), np.array([grown.radius])
        elif isinstance(grown, Box):
            centers, step = _grid_cells(np.asarray(grown.size, dtype=float))
            radii = np.full(len(centers), 0.5 * float(np.linalg.norm(step)))
        elif isinstance(grown, Cylinder):
            size = np.array([2 * grown.radius, 2 * grown.radius, grown.length])
            centers, step = _grid_cells(size)
            # keep the cells whose rectangle reaches into the disc
            nearest = np.maximum(np.abs(centers[:, :2]) - 0.5 * step[:2], 0.0)
            centers = centers[np.hypot(nearest[:, 0], nearest[:, 1]) <= grown.radius]
            radii = np.full(len(centers), 0.5 * float(np.linalg.norm(step)))
        else:
            raise TypeError(f"no sphere cover for {type(shape).__name__}")
        tri, start = np.zeros((0, 3, 3)), np.zeros(len(radii) + 1, dtype=int)
    out = (centers, radii, tri, start)
    for arr in out:
        arr.setflags(write=False)
    return out


def shape_leaves(shape: Geometry, padding: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Leaf spheres (centres (k, 3) in the shape frame, radii (k,)) covering the padded shape."""
    return shape_cover(shape, padding)[:2]


def _build_tree(parts: tuple[tuple[Geometry, bytes], ...], padding: float) -> SphereTree:
    centers, radii, triangles, counts, firsts = [], [], [], [], []
    offset = 0
    for shape, pose_bytes in parts:
        pose = np.frombuffer(pose_bytes).reshape(4, 4)
        c, r, tri, start = shape_cover(shape, padding)
        centers.append(c @ pose[:3, :3].T + pose[:3, 3])
        radii.append(r)
        triangles.append(tri @ pose[:3, :3].T + pose[:3, 3])
        firsts.append(start[:-1] + offset)
        counts.append(np.diff(start))
        offset += len(tri)
    tree = build_tree(np.concatenate(centers), np.concatenate(radii))
    leaf = tree.source >= 0
    tri_start, tri_count = np.zeros(len(tree.radii), np.int32), np.zeros(len(tree.radii), np.int32)
    tri_start[leaf] = np.concatenate(firsts)[tree.source[leaf]]
    tri_count[leaf] = np.concatenate(counts)[tree.source[leaf]]
    return SphereTree(
        tree.centers,
        tree.radii,
        tree.left,
        tree.right,
        tree.root,
        tree.source,
        tri_start,
        tri_count,
        np.concatenate(triangles),
    )


#: vertices a body's probes hold (spread by farthest-point sampling)
PROBES = 12


def probes(tree: SphereTree) -> np.ndarray:
    """Up to PROBES vertices of the tree's mesh triangles, spread over it (none without triangles); stored
    with a tree kept on disk, else cached on disk per tree (finding the distinct vertices of a link's
    triangles takes ~0.1 s)."""
    return tree.derived("probes", _cached_probes)


def _cached_probes(tree: SphereTree) -> np.ndarray:
    if tree.triangles is None or not len(tree.triangles):
        return _probes(tree)
    key = content_key("probes", tree_digest(tree), str(PROBES), sources=[Path(__file__)])
    out = cached_arrays("probes", key, lambda: {"probes": _probes(tree)}, ["probes"])["probes"]
    out.setflags(write=False)
    return out


def _probes(tree: SphereTree) -> np.ndarray:
    if tree.triangles is None or not len(tree.triangles):
        return np.zeros((0, 3))
    vertices = np.unique(np.asarray(tree.triangles).reshape(-1, 3), axis=0)
    chosen = [int(np.argmax(np.linalg.norm(vertices - vertices.mean(axis=0), axis=1)))]
    distance = np.linalg.norm(vertices - vertices[chosen[0]], axis=1)
    while len(chosen) < min(PROBES, len(vertices)):
        chosen.append(int(np.argmax(distance)))
        distance = np.minimum(distance, np.linalg.norm(vertices - vertices[chosen[-1]], axis=1))
    out = np.ascontiguousarray(vertices[chosen])
    out.setflags(write=False)
    return out


_TREE_ARRAYS = ("centers", "radii", "left", "right", "root", "source", "tri_start", "tri_count", "triangles")


def _stored_tree(parts: tuple[tuple[Geometry, bytes], ...], padding: float) -> SphereTree:
    """_build_tree, cached on disk when a mesh is among the parts (a link's tree takes ~0.1 s to build;
    trees of primitives alone are built in far less, and there are as many as users add objects)."""
    meshes = [shape for shape, _ in parts if isinstance(shape, Mesh)]
    if not meshes:
        return _build_tree(parts, padding)
    described = [
        (
            f"mesh {file_digest(Path(shape.filename))} {tuple(map(float, shape.scale))}"
            if isinstance(shape, Mesh)
            else repr(shape)
        )
        for shape, _ in parts
    ]
    key = content_key(
        "sphere_tree", *described, *(pose for _, pose in parts), repr(float(padding)), sources=[Path(__file__)]
    )

    def build() -> dict[str, np.ndarray]:
        tree = _build_tree(parts, padding)
        return {**{name: np.asarray(getattr(tree, name)) for name in _TREE_ARRAYS}, "probes": _probes(tree)}

    a = cached_arrays("sphere_trees", key, build, (*_TREE_ARRAYS, "probes"))
    tree = SphereTree(
        a["centers"],
        a["radii"],
        a["left"],
        a["right"],
        int(a["root"]),
        a["source"],
        a["tri_start"],
        a["tri_count"],
        a["triangles"],
    )
    tree.derived("probes", lambda _: a["probes"])
    tree.derived("digest", lambda _: key.encode())  # its inputs determine it: no need to hash 30 MB again
    return tree


#: trees of shapes at poses that stay (robot links, world objects), and of shapes at poses that
#: change with every grasp (fingers, held objects): the second kind is kept only a little while,
#: or a long-running server would keep a tree for every grip it ever made (and never on disk)
_lasting_tree = functools.lru_cache(maxsize=1024)(_stored_tree)
_recent_tree = functools.lru_cache(maxsize=16)(_build_tree)


def shapes_tree(shapes: list[tuple[Geometry, np.ndarray]], padding: float = 0.0, transient: bool = False) -> SphereTree:
    """One tree over the shapes, each posed in a common frame (cached per shapes and poses;
    `transient`: poses that will not come back, such as a grip's)."""
    key = tuple((shape, np.ascontiguousarray(pose, dtype=float).tobytes()) for shape, pose in shapes)
    return (_recent_tree if transient else _lasting_tree)(key, float(padding))


def posed_tree(shapes: list[tuple[Geometry, np.ndarray]], frame: np.ndarray, padding: float = 0.0) -> SphereTree:
    """The tree of shapes posed in a link's frame (kept, as any lasting tree), moved rigidly by `frame`
    (planning frame <- link): a link whose pose changes with every plan (another arm's) is not built again."""
    tree = shapes_tree(shapes, padding)  # moved copies are not kept: every plan of the other arm makes one
    rotation, offset = np.asarray(frame[:3, :3], dtype=float), np.asarray(frame[:3, 3], dtype=float)
    triangles = None if tree.triangles is None else tree.triangles @ rotation.T + offset
    return SphereTree(
        np.ascontiguousarray(tree.centers @ rotation.T + offset),
        tree.radii,
        tree.left,
        tree.right,
        tree.root,
        tree.source,
        tree.tri_start,
        tree.tri_count,
        None if triangles is None else np.ascontiguousarray(triangles),
    )


def _digest(tree: SphereTree) -> bytes:
    digest = hashlib.sha256(tree.centers.tobytes() + tree.radii.tobytes())
    if tree.triangles is not None:
        digest.update(tree.triangles.tobytes())
    return digest.digest()


def tree_digest(tree: SphereTree) -> bytes:
    """A content hash of a tree's leaves (and triangles), for cache keys (a tree read from the disk: the
    key of what it was made from)."""
    return tree.derived("digest", _digest)
