"""Mesh files (STL, OBJ, DAE) loaded once into vertices and triangles, cached by path and scale."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..model.errors import ManipulationError


class MeshLoadError(ManipulationError):
    """A mesh file cannot be read or has no triangles."""


@dataclass(frozen=True)
class TriangleMesh:
    """Vertices (V, 3) and triangle indices (T, 3) of a mesh, already scaled."""

    vertices: np.ndarray
    triangles: np.ndarray


@functools.lru_cache(maxsize=256)
def load_mesh(filename: str, scale: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> TriangleMesh:
    """The triangles of a mesh file (one shared, read-only copy per file and scale)."""
    import trimesh  # imported here: loading it costs ~0.2 s and only meshes need it

    try:
        loaded = trimesh.load(filename, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise MeshLoadError(f"cannot load mesh {filename!r}: {exc}") from None
    vertices = np.asarray(loaded.vertices, dtype=float) * np.asarray(scale, dtype=float)
    triangles = np.asarray(loaded.faces, dtype=np.int64)
    if len(triangles) == 0:
        raise MeshLoadError(f"mesh {filename!r} has no triangles")
    vertices.setflags(write=False)
    triangles.setflags(write=False)
    return TriangleMesh(vertices, triangles)
