"""Conservative sphere covers of shapes: every point of the (padded) shape lies in some sphere.

Two levels: the coarse cover is what every state is tested with; the fine cover (more,
smaller spheres, meshes also split around their long axis) re-tests only the body pairs
whose coarse spheres touched.
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere
from .meshes import load_mesh

#: (spheres per box, cells per shortest box side, mesh slices per aspect unit, max slices, sectors)
_LEVELS = {False: (27, 1, 2, 16, 1), True: (125, 2, 4, 32, 4)}


def _box_cover(half: np.ndarray, fine: bool) -> tuple[np.ndarray, np.ndarray]:
    # near-cubic cells, each covered by its circumscribed sphere
    cap, per_side = _LEVELS[fine][:2]
    size = 2.0 * half
    counts = np.ceil(per_side * size / size.min() - 1e-9).astype(int)
    while counts.prod() > cap:
        counts[np.argmax(counts)] -= 1
    cell = size / counts
    axes = [-half[i] + cell[i] * (np.arange(counts[i]) + 0.5) for i in range(3)]
    centers = np.array(list(itertools.product(*axes)))
    return centers, np.full(len(centers), 0.5 * float(np.linalg.norm(cell)))


def _cylinder_cover(radius: float, length: float, fine: bool) -> tuple[np.ndarray, np.ndarray]:
    per = 2.0 if not fine else 1.0
    n = max(1, min(64, math.ceil(length / (per * radius) - 1e-9)))
    step = length / n
    z = -0.5 * length + step * (np.arange(n) + 0.5)
    centers = np.stack([np.zeros(n), np.zeros(n), z], axis=1)
    return centers, np.full(n, math.hypot(radius, 0.5 * step))


@functools.lru_cache(maxsize=512)
def _mesh_cover(mesh: Mesh, fine: bool) -> tuple[np.ndarray, np.ndarray]:
    """Slices along the long axis (and sectors around it), each sphere holding whole triangles."""
    import trimesh

    _, _, per_aspect, max_slices, sectors = _LEVELS[fine]
    data = load_mesh(mesh.filename, tuple(mesh.scale))
    mean = data.vertices.mean(axis=0)
    _, _, vt = np.linalg.svd(data.vertices - mean, full_matrices=False)
    extent = np.ptp((data.vertices - mean) @ vt.T, axis=0)
    slices = int(np.clip(math.ceil(extent[0] / max(extent[1], 1e-6)) * per_aspect, 2, max_slices))
    step = extent[0] / slices
    # Long triangles would stretch their slice's sphere over the whole link: split them first
    # (the pieces cover exactly the same surface).
    vertices, faces = trimesh.remesh.subdivide_to_size(data.vertices, data.triangles, max_edge=max(step, 1e-4))
    tri = vertices[faces]
    local = (tri.mean(axis=1) - mean) @ vt.T
    edges = np.linspace(local[:, 0].min(), local[:, 0].max() + 1e-12, slices + 1)
    which = np.clip(np.searchsorted(edges, local[:, 0], side="right") - 1, 0, slices - 1)
    angle = np.arctan2(local[:, 2], local[:, 1])
    sector = np.clip(((angle + math.pi) / (2 * math.pi) * sectors).astype(int), 0, sectors - 1)
    cell = which * sectors + sector
    centers, radii = [], []
    for k in np.unique(cell):
        points = tri[cell == k].reshape(-1, 3)
        center = 0.5 * (points.min(axis=0) + points.max(axis=0))
        centers.append(center)
        radii.append(float(np.max(np.linalg.norm(points - center, axis=1))))
    out = np.array(centers), np.array(radii)
    for arr in out:
        arr.setflags(write=False)
    return out


def shape_spheres(
    shape: Geometry, pose: np.ndarray, padding: float = 0.0, fine: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Centres (k, 3) in the frame `pose` is given in, and radii (k,), covering the padded shape."""
    if isinstance(shape, Sphere):
        centers, radii = np.zeros((1, 3)), np.array([shape.radius])
    elif isinstance(shape, Box):
        centers, radii = _box_cover(0.5 * np.asarray(shape.size, dtype=float), fine)
    elif isinstance(shape, Cylinder):
        centers, radii = _cylinder_cover(shape.radius, shape.length, fine)
    else:
        centers, radii = _mesh_cover(shape, fine)
    return centers @ pose[:3, :3].T + pose[:3, 3], radii + padding
