"""World collision objects and objects attached to robot links."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.errors import DuplicateNameError, ManipulationError, UnknownNameError
from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere


class SceneError(ManipulationError):
    """A scene request names an unknown, duplicate or invalid object, link or frame."""


class DuplicateObjectError(SceneError, DuplicateNameError):
    """An object id is already taken."""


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

    def shape_poses(self, frame: np.ndarray | None = None) -> list[np.ndarray]:
        """Pose of each shape, in the planning frame (or under `frame` instead of the object's pose)."""
        base = self.pose if frame is None else frame
        return [base @ local for _, local in self.shapes]

    def moved(self, pose: np.ndarray) -> CollisionObject:
        """The same object at another pose."""
        return CollisionObject(self.id, self.shapes, validated_pose(pose, f"object {self.id!r}"))


@dataclass(frozen=True)
class AttachedObject:
    """A world object carried by a robot link; touch links may touch it without it counting."""

    object: CollisionObject  # pose is link -> object
    link: str
    touch_links: frozenset[str] = frozenset()


def validated_pose(pose: np.ndarray, what: str) -> np.ndarray:
    """`pose` as a finite rigid 4x4 transform; raises SceneError naming `what`."""
    m = np.asarray(pose, dtype=float)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise SceneError(f"{what}: pose must be a finite 4x4 transform")
    if np.max(np.abs(m[:3, :3] @ m[:3, :3].T - np.eye(3))) > 1e-6 or np.max(np.abs(m[3] - [0, 0, 0, 1])) > 0:
        raise SceneError(f"{what}: pose rotation is not orthonormal")
    m = m.copy()
    m.setflags(write=False)
    return m


def validated_shape(shape: Geometry, what: str) -> Geometry:
    """`shape` with positive, finite dimensions; raises SceneError naming `what`."""
    if isinstance(shape, Box):
        dims = shape.size
    elif isinstance(shape, Cylinder):
        dims = (shape.radius, shape.length)
    elif isinstance(shape, Sphere):
        dims = (shape.radius,)
    elif isinstance(shape, Mesh):
        dims = shape.scale
    else:
        raise SceneError(f"{what}: unknown shape type {type(shape).__name__}")
    if not all(np.isfinite(d) and d > 0 for d in dims):
        raise SceneError(f"{what}: shape dimensions must be positive and finite, got {dims}")
    return shape


def make_object(object_id: str, shapes: list[tuple[Geometry, np.ndarray]], pose: np.ndarray) -> CollisionObject:
    """A validated CollisionObject (non-empty id, at least one valid shape, rigid poses)."""
    if not isinstance(object_id, str) or not object_id.strip():
        raise SceneError("object id must be a non-empty string")
    if not shapes:
        raise SceneError(f"object {object_id!r} has no shapes")
    checked = tuple(
        (validated_shape(s, f"object {object_id!r} shape {i}"), validated_pose(p, f"object {object_id!r} shape {i}"))
        for i, (s, p) in enumerate(shapes)
    )
    return CollisionObject(object_id, checked, validated_pose(pose, f"object {object_id!r}"))
