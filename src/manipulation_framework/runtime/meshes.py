"""Mesh files (STL, OBJ, DAE) loaded once into vertices and triangles, cached by path and scale; meshes
sent inline (vertices and triangles, as shape_msgs/Mesh) written once as files of the node's host."""

from __future__ import annotations

import functools
import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.errors import InvalidObjectError
from .cache import cached_arrays, content_key, file_digest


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


#: the most vertices and triangles an inline mesh may have (a scanned part is ~100k triangles)
MAX_INLINE_VERTICES = 1_000_000
MAX_INLINE_TRIANGLES = 2_000_000


def write_inline_mesh(vertices, triangles, folder: Path, what: str = "mesh") -> str:
    """The path of a binary STL file in `folder` holding the mesh (named by its content: the same mesh
    sent twice is one file); MeshLoadError naming `what` and the first problem when it is not a mesh."""
    try:
        v = np.asarray(vertices, dtype=float).reshape(-1, 3)
        t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    except (TypeError, ValueError):
        raise MeshLoadError(
            f"{what}: vertices must be points (x, y, z) and triangles three vertex indices each"
        ) from None
    if not len(t):
        raise MeshLoadError(f"{what}: no triangles")
    if len(v) > MAX_INLINE_VERTICES or len(t) > MAX_INLINE_TRIANGLES:
        raise MeshLoadError(
            f"{what}: {len(v)} vertices and {len(t)} triangles "
            f"(at most {MAX_INLINE_VERTICES} and {MAX_INLINE_TRIANGLES})"
        )
    if not np.all(np.isfinite(v)):
        raise MeshLoadError(f"{what}: vertex {int(np.argmax(~np.all(np.isfinite(v), axis=1)))} has NaN or inf")
    bad = np.nonzero((t < 0) | (t >= len(v)))
    if len(bad[0]):
        k = int(bad[0][0])
        raise MeshLoadError(
            f"{what}: triangle {k} has vertex index {int(t[k, bad[1][0]])} out of range (vertices: {len(v)})"
        )
    corners = v[t].astype(np.float32)  # (T, 3, 3)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(length > 0, normals / np.where(length > 0, length, 1.0), 0.0).astype(np.float32)
    record = np.zeros(len(t), dtype=[("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
    record["normal"], record["corners"] = normals, corners
    body = np.uint32(len(t)).tobytes() + record.tobytes()
    name = hashlib.sha256(body).hexdigest()[:24] + ".stl"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    if not path.exists():  # written whole, then renamed: a reader never sees half a file
        partial = folder / f".{name}.{os.getpid()}"
        partial.write_bytes(b"inline mesh".ljust(80, b" ") + body)
        partial.replace(path)
    return str(path)
