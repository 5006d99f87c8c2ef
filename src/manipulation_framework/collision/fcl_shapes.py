"""python-fcl geometry of our shapes, with padding; one geometry object per distinct shape."""

from __future__ import annotations

import functools
from collections.abc import Mapping
from pathlib import Path

import fcl
import numpy as np

from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere
from ..robot.body import RobotBody
from ..runtime.cache import cached_arrays, content_key, file_digest
from ..runtime.meshes import load_mesh


def padded(shape: Geometry, padding: float) -> Geometry:
    """The shape grown by `padding` metres on every side (meshes are grown in fcl_geometry)."""
    if padding == 0.0 or isinstance(shape, Mesh):
        return shape
    if isinstance(shape, Box):
        return Box(tuple(s + 2.0 * padding for s in shape.size))
    if isinstance(shape, Cylinder):
        return Cylinder(shape.radius + padding, shape.length + 2.0 * padding)
    return Sphere(shape.radius + padding)


@functools.lru_cache(maxsize=1024)
def fcl_geometry(shape: Geometry, padding: float = 0.0) -> fcl.CollisionGeometry:
    """The FCL geometry of a shape (BVH for meshes; vertices pushed out along normals by padding)."""
    shape = padded(shape, padding)
    if isinstance(shape, Box):
        return fcl.Box(*shape.size)
    if isinstance(shape, Cylinder):
        return fcl.Cylinder(shape.radius, shape.length)
    if isinstance(shape, Sphere):
        return fcl.Sphere(shape.radius)
    mesh = load_mesh(shape.filename, tuple(shape.scale))
    vertices = mesh.vertices
    if padding:
        vertices = vertices + padding * vertex_normals(mesh.vertices, mesh.triangles)
    model = fcl.BVHModel()
    model.beginModel(len(vertices), len(mesh.triangles))
    model.addSubModel(vertices, mesh.triangles)
    model.endModel()
    return model


@functools.lru_cache(maxsize=1024)
def fcl_hull(shape: Geometry, padding: float = 0.0) -> fcl.CollisionGeometry | None:
    """The FCL convex hull of a (padded) mesh, None for primitives (they are their own hull); the hull is
    computed once per machine (cached by the mesh file's content, its scale and the padding)."""
    if not isinstance(shape, Mesh):
        return None
    scale = tuple(map(float, shape.scale))
    key = content_key("hull", file_digest(Path(shape.filename)), repr(scale), repr(float(padding)), sources=[_SOURCE])
    hull = cached_arrays("hulls", key, lambda: _hull(shape.filename, scale, padding), ("vertices", "faces"))
    vertices, triangles = hull["vertices"], hull["faces"]
    faces = np.hstack([np.full((len(triangles), 1), 3), triangles]).ravel()
    return fcl.Convex(np.asarray(vertices, dtype=float), len(triangles), faces)


def _hull(filename: str, scale: tuple[float, ...], padding: float) -> dict[str, np.ndarray]:
    import trimesh  # only where a hull is computed: it takes 0.2 s to import

    mesh = load_mesh(filename, scale)
    vertices = mesh.vertices
    if padding:
        vertices = vertices + padding * vertex_normals(mesh.vertices, mesh.triangles)
    hull = trimesh.convex.convex_hull(vertices)
    return {"vertices": np.asarray(hull.vertices, dtype=float), "faces": np.asarray(hull.faces, dtype=np.int64)}


_SOURCE = Path(__file__)


def vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Unit normals per vertex (area-weighted face normals), as padding pushes vertices."""
    tri = vertices[triangles]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, triangles[:, k], face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(length > 0, length, 1.0)


def fcl_transform(matrix: np.ndarray) -> fcl.Transform:
    """An FCL transform of a 4x4 matrix."""
    return fcl.Transform(np.ascontiguousarray(matrix[:3, :3]), np.ascontiguousarray(matrix[:3, 3]))


def link_objects(body: RobotBody) -> dict[str, list[fcl.CollisionObject]]:
    """Fresh FCL objects per link of `body` (each user moves its own; the geometry is shared)."""
    return {
        name: [fcl.CollisionObject(fcl_geometry(g, link.padding), fcl_transform(o)) for g, o in link.shapes]
        for name, link in body.links.items()
    }


def place_links(
    body: RobotBody, objects: dict[str, list[fcl.CollisionObject]], poses: Mapping[str, np.ndarray]
) -> None:
    """Moves the FCL objects of the links in `objects` to `poses` (root -> link)."""
    for name, objs in objects.items():
        for obj, (_, origin) in zip(objs, body.links[name].shapes):
            obj.setTransform(fcl_transform(poses[name] @ origin))
