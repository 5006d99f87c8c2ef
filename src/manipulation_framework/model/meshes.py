"""Mesh files (STL, OBJ, DAE) loaded once into vertices and triangles, cached by path and scale."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .cache import cached_arrays, content_key, file_digest
from .errors import InvalidObjectError


class MeshLoadError(InvalidObjectError):
    """A mesh file cannot be read or has no triangles."""


@dataclass(frozen=True)
class TriangleMesh:
    """Vertices (V, 3) and triangle indices (T, 3) of a mesh, already scaled."""

    vertices: np.ndarray
    triangles: np.ndarray


def _unreadable(filename: str) -> str | None:
    """Why `filename` cannot be a mesh file, before it is parsed (None: it may be)."""
    path = Path(filename)
    if not path.exists():
        return "does not exist"
    if path.is_dir():
        return "is a directory, not a mesh file"
    try:
        if path.stat().st_size == 0:
            return "is empty (0 bytes)"
    except OSError as exc:
        return f"cannot be read ({exc.strerror})"
    return None


@functools.lru_cache(maxsize=256)
def load_mesh(filename: str, scale: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> TriangleMesh:
    """The triangles of a mesh file (one shared, read-only copy per file and scale; parsed once per
    machine, then read from the cache); MeshLoadError says why not."""
    problem = _unreadable(filename)
    if problem is not None:
        raise MeshLoadError(f"mesh {filename!r} {problem}")
    key = content_key("mesh", file_digest(Path(filename)), repr(tuple(map(float, scale))), sources=[Path(__file__)])
    arrays = cached_arrays("meshes", key, lambda: _parsed(filename, scale), ("vertices", "triangles"))
    vertices, triangles = arrays["vertices"], arrays["triangles"]
    vertices.setflags(write=False)
    triangles.setflags(write=False)
    return TriangleMesh(vertices, triangles)


def _parsed(filename: str, scale: tuple[float, float, float]) -> dict[str, np.ndarray]:
    """The vertices and triangles of a mesh file, checked (MeshLoadError)."""
    import trimesh  # imported here: loading it costs ~0.2 s and only meshes need it

    try:
        loaded = trimesh.load(filename, force="mesh", process=False)
        vertices = np.asarray(loaded.vertices, dtype=float) * np.asarray(scale, dtype=float)
        triangles = np.asarray(loaded.faces, dtype=np.int64).reshape(-1, 3)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise MeshLoadError(f"mesh {filename!r} is not a readable STL, OBJ or DAE file: {exc}") from None
    if len(triangles) == 0:
        raise MeshLoadError(f"mesh {filename!r} has no triangles (not a mesh file, or an empty mesh)")
    if not np.all(np.isfinite(vertices)):
        raise MeshLoadError(f"mesh {filename!r} has vertices with NaN or inf")
    if triangles.min() < 0 or triangles.max() >= len(vertices):
        raise MeshLoadError(f"mesh {filename!r} has triangles with vertex indices out of range")
    return {"vertices": vertices, "triangles": triangles}
