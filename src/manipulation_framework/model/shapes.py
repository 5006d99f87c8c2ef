"""Primitive and mesh collision shapes, shared by robot links and scene objects."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Box:
    """A box with full side lengths (x, y, z)."""

    size: tuple[float, float, float]


@dataclass(frozen=True)
class Cylinder:
    """A cylinder along z, centred on its origin."""

    radius: float
    length: float


@dataclass(frozen=True)
class Sphere:
    """A sphere centred on its origin."""

    radius: float


@dataclass(frozen=True)
class Mesh:
    """A mesh file (resolved path) with a per-axis scale."""

    filename: str
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


#: any collision shape
Geometry = Box | Cylinder | Sphere | Mesh


def width_along(shape: Geometry, axis) -> float:
    """The width of a primitive along a unit direction given in the shape's own frame (m)."""
    local = np.asarray(axis, dtype=float)
    if isinstance(shape, Box):
        return float(np.sum(np.abs(local) * np.asarray(shape.size)))
    if isinstance(shape, Sphere):
        return 2.0 * shape.radius
    if isinstance(shape, Cylinder):  # axis z: radius across, length along
        along = abs(float(local[2]))
        across = float(np.sqrt(max(0.0, 1.0 - along * along)))
        return 2.0 * shape.radius * across + shape.length * along
    raise TypeError(f"no width for {type(shape).__name__}")


def span_along(shapes: Iterable[tuple[Geometry, np.ndarray]], axis) -> float:
    """The width of posed primitives together (each (shape, 4x4 pose) in a common frame) along a unit
    direction of that frame (m): from the lowest to the highest point of their projections."""
    axis = np.asarray(axis, dtype=float)
    low, high = np.inf, -np.inf
    for shape, pose in shapes:
        centre = float(np.asarray(pose)[:3, 3] @ axis)
        half = 0.5 * width_along(shape, np.asarray(pose)[:3, :3].T @ axis)
        low, high = min(low, centre - half), max(high, centre + half)
    return float(high - low) if high >= low else 0.0
