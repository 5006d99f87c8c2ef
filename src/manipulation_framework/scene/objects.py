"""World collision objects and objects attached to robot links."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..model.errors import (
    DuplicateNameError,
    InvalidObjectError,
    ManipulationError,
    ObjectAttachedError,
    UnknownNameError,
)
from ..model.names import check_name, number, shown
from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere
from ..runtime.meshes import MeshLoadError, load_mesh

#: sizes (box sides, radii, lengths, mesh extents) an object's shape may have, in metres
MIN_SIZE, MAX_SIZE = 1e-5, 100.0
#: how far from the planning frame's origin (m, per axis) an object's shapes may be: a shape
#: beyond it is a typo or an overflow, not a part of the robot's workspace
WORKSPACE_EXTENT = 100.0
#: mesh scale factors, per axis
MIN_SCALE, MAX_SCALE = 1e-6, 1e3


class SceneError(ManipulationError):
    """A scene request names an unknown, duplicate or invalid object, link or frame."""


class DuplicateObjectError(SceneError, DuplicateNameError):
    """An object id is already taken."""


class InvalidShapeError(SceneError, InvalidObjectError):
    """An object's shapes, sizes, meshes or poses are invalid (nothing was changed)."""


class AttachedObjectError(SceneError, ObjectAttachedError):
    """The object is attached to a robot link: it must be detached first."""


class UnknownObjectError(SceneError, UnknownNameError):
    """No object with this id is in the scene."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


@dataclass(frozen=True)
class CollisionObject:
    """An object with an id, made of shapes posed in its own frame, placed in the planning frame."""

    id: str
    shapes: tuple[tuple[Geometry, np.ndarray], ...]
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    subframes: Mapping[str, np.ndarray] = field(default_factory=dict)  # named poses in its frame (MoveIt's)

    def shape_poses(self, frame: np.ndarray | None = None) -> list[np.ndarray]:
        """Pose of each shape, in the planning frame (or under `frame` instead of the object's pose)."""
        base = self.pose if frame is None else frame
        return [base @ local for _, local in self.shapes]

    def moved(self, pose: np.ndarray) -> CollisionObject:
        """The same object at another pose."""
        moved = CollisionObject(self.id, self.shapes, validated_pose(pose, f"object {shown(self.id)}"), self.subframes)
        for i, shape_pose in enumerate(moved.shape_poses()):
            validated_pose(shape_pose, f"object {shown(self.id)} shape {i} (in the planning frame)")
        return moved


@dataclass(frozen=True)
class AttachedObject:
    """A world object carried by a robot link; touch links may touch it without it counting."""

    object: CollisionObject  # pose is link -> object
    link: str
    touch_links: frozenset[str] = frozenset()


def validated_pose(pose: np.ndarray, what: str, extent: float = WORKSPACE_EXTENT) -> np.ndarray:
    """`pose` as a finite rigid 4x4 transform within `extent` of the origin; raises InvalidShapeError naming `what`."""
    m = np.asarray(pose, dtype=float)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise InvalidShapeError(f"{what}: pose must be a finite 4x4 transform")
    if np.max(np.abs(m[:3, :3] @ m[:3, :3].T - np.eye(3))) > 1e-6 or np.max(np.abs(m[3] - [0, 0, 0, 1])) > 0:
        raise InvalidShapeError(f"{what}: pose rotation is not orthonormal")
    far = np.abs(m[:3, 3]) > extent
    if far.any():
        axis = int(np.argmax(far))
        raise InvalidShapeError(
            f"{what}: position {'xyz'[axis]} = {number(float(m[axis, 3]))} m is beyond the workspace "
            f"(at most {number(extent)} m from the origin per axis)"
        )
    m = m.copy()
    m.setflags(write=False)
    return m


def _sizes(shape: Geometry, what: str) -> dict[str, float]:
    """The sizes of a shape by name (m), meshes loaded to measure them."""
    if isinstance(shape, Box):
        return dict(zip(("x", "y", "z"), shape.size))
    if isinstance(shape, Cylinder):
        return {"radius": shape.radius, "length": shape.length}
    if isinstance(shape, Sphere):
        return {"radius": shape.radius}
    if isinstance(shape, Mesh):
        bad = [s for s in shape.scale if not (np.isfinite(s) and MIN_SCALE <= s <= MAX_SCALE)]
        if bad:
            raise InvalidShapeError(
                f"{what}: mesh scale {[number(float(s)) for s in shape.scale]} must be within "
                f"[{number(MIN_SCALE)}, {number(MAX_SCALE)}] per axis"
            )
        try:
            vertices = load_mesh(shape.filename, tuple(float(s) for s in shape.scale)).vertices
        except MeshLoadError as exc:
            raise InvalidShapeError(f"{what}: {exc}") from None
        extent = vertices.max(axis=0) - vertices.min(axis=0)
        return {"mesh extent": float(extent.max())}
    raise InvalidShapeError(f"{what}: unknown shape type {type(shape).__name__}")


def validated_shape(shape: Geometry, what: str) -> Geometry:
    """`shape` with finite sizes within [MIN_SIZE, MAX_SIZE] (meshes loaded); raises InvalidShapeError naming `what`."""
    for name, size in _sizes(shape, what).items():
        if not (isinstance(size, int | float) and np.isfinite(size) and size > 0):
            raise InvalidShapeError(f"{what}: {name} must be positive and finite, got {number(size)}")
        if not MIN_SIZE <= size <= MAX_SIZE:
            raise InvalidShapeError(
                f"{what}: {name} = {number(float(size))} m is outside [{number(MIN_SIZE)}, {number(MAX_SIZE)}] m"
            )
    return shape


def make_object(
    object_id: str,
    shapes: list[tuple[Geometry, np.ndarray]],
    pose: np.ndarray,
    subframes: Mapping[str, np.ndarray] | None = None,
) -> CollisionObject:
    """A validated CollisionObject (a valid id, at least one valid shape, rigid poses, all within the workspace;
    named subframes: poses in the object's frame)."""
    check_name(object_id, "object id")
    where = f"object {shown(object_id)}"
    if not shapes:
        raise InvalidShapeError(f"{where} has no shapes")
    origin = validated_pose(pose, where)
    checked = []
    for i, (shape, local) in enumerate(shapes):
        checked.append((validated_shape(shape, f"{where} shape {i}"), validated_pose(local, f"{where} shape {i}")))
        validated_pose(origin @ local, f"{where} shape {i} (in the planning frame)")
    frames = {}
    for name, local in (subframes or {}).items():
        check_name(name, f"{where} subframe name")
        frames[name] = validated_pose(local, f"{where} subframe {shown(name)}")
    return CollisionObject(object_id, tuple(checked), origin, MappingProxyType(frames))
