"""Primitive and mesh collision shapes, shared by robot links and scene objects."""

from __future__ import annotations

from dataclasses import dataclass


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
