"""A simulated depth camera: rays cast from a pinhole at the simulated world's objects, with noise
along each ray and a share of outliers, as a point cloud in the camera's optical frame (z forward,
x right, y down, as REP 103 has it for optical frames)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model.errors import ConfigError
from ..model.geometry import Pose
from ..model.point_cloud import PointCloud
from ..model.shapes import Box, Cylinder, Sphere
from .ground_truth import SimObject, SimWorld

#: nearest depth (m) an outlier can have
NEAREST = 0.1


@dataclass(frozen=True)
class CameraConfig:
    """Where the camera is and what it sees; `pose` is parent_frame -> optical frame."""

    frame: str = "sim_camera_optical"
    parent_frame: str = "world"
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    width: int = 640
    height: int = 480
    horizontal_fov: float = 1.2  # rad
    max_range: float = 4.0  # m
    noise: float = 0.002  # m, standard deviation along the ray
    outliers: float = 0.01  # share of the points replaced by points anywhere in the view's volume
    rate: float = 2.0  # Hz the node publishes at
    topic: str = "/sim_camera/points"
    seed: int = 0

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "sim.camera") -> CameraConfig:
        """The camera of `sim.camera` in the simulated cell's YAML (pose: [x, y, z, qx, qy, qz, qw])."""
        known = {f for f in cls.__dataclass_fields__}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {unknown} (known: {', '.join(sorted(known))})")
        values = dict(data)
        try:
            if "pose" in values:
                values["pose"] = Pose.from_list([float(v) for v in values["pose"]]).matrix()
            for key in ("width", "height", "seed"):
                if key in values:
                    values[key] = int(values[key])
            for key in ("horizontal_fov", "max_range", "noise", "outliers", "rate"):
                if key in values:
                    values[key] = float(values[key])
            config = cls(**values)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: {exc}") from None
        checks = [
            (config.width > 0 and config.height > 0, "width and height must be > 0"),
            (0 < config.horizontal_fov < math.pi, "horizontal_fov must be in (0, pi) rad"),
            (config.max_range > 0, "max_range must be > 0"),
            (config.noise >= 0, "noise must be >= 0"),
            (0 <= config.outliers < 1, "outliers must be in [0, 1)"),
            (config.rate > 0, "rate must be > 0"),
        ]
        for ok, reason in checks:
            if not ok:
                raise ConfigError(f"{where}: {reason}")
        return config


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """parent <- optical frame of a camera at `eye` looking at `target` (z forward, y down, x level)."""
    z = np.asarray(target, dtype=float) - np.asarray(eye, dtype=float)
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    out = np.eye(4)
    out[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    out[:3, 3] = eye
    return out


class DepthCamera:
    """Renders the simulated world's objects (all of them, including those the planning scene does
    not know) into point clouds."""

    def __init__(self, config: CameraConfig, world: SimWorld) -> None:
        self.config = config
        self.world = world
        self._rng = np.random.default_rng(config.seed)
        c = config
        focal = 0.5 * c.width / math.tan(0.5 * c.horizontal_fov)
        u, v = np.meshgrid(np.arange(c.width) + 0.5 - 0.5 * c.width, np.arange(c.height) + 0.5 - 0.5 * c.height)
        rays = np.stack([u.ravel() / focal, v.ravel() / focal, np.ones(u.size)], axis=1)
        self._rays = rays / np.linalg.norm(rays, axis=1, keepdims=True)  # optical frame, unit

    def capture(self, stamp: float = 0.0) -> PointCloud:
        """One cloud in the optical frame: the nearest hit of every ray within range, noisy."""
        return self.capture_labelled(stamp)[0]

    def capture_labelled(self, stamp: float = 0.0) -> tuple[PointCloud, np.ndarray]:
        """`capture`, with its ground truth: True for each point that is an outlier (a stray that no
        surface explains), False for the surface hits."""
        c = self.config
        pose = c.pose  # parent (the world's frame) -> optical
        origin, dirs = pose[:3, 3], self._rays @ pose[:3, :3].T
        depth = np.full(len(dirs), np.inf)
        for obj in self.world.objects():
            np.minimum(depth, ray_distances(obj, origin, dirs), out=depth)
        hit = depth <= c.max_range
        rays, depth = self._rays[hit], depth[hit]
        if c.noise > 0:
            depth = depth + self._rng.normal(0.0, c.noise, len(depth))
        points = rays * depth[:, None]
        n_out = int(round(c.outliers * len(points)))
        strays = np.zeros(len(points), dtype=bool)
        if n_out:
            which = self._rng.choice(len(points), n_out, replace=False)
            picked = self._rays[self._rng.integers(0, len(self._rays), n_out)]
            # uniform in the view's volume (not along the ray, which crowds them at the apex)
            reach = c.max_range * np.cbrt(self._rng.uniform((NEAREST / c.max_range) ** 3, 1.0, n_out))
            points[which] = picked * reach[:, None]
            strays[which] = True
        return PointCloud(points, c.frame, stamp), strays


def ray_distances(obj: SimObject, origin: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Distance along each unit ray (N, 3, world frame) from `origin` to `obj`, inf for a miss."""
    inv = np.linalg.inv(obj.pose)
    o = inv[:3, :3] @ origin + inv[:3, 3]
    d = dirs @ inv[:3, :3].T
    shape = obj.shape
    if isinstance(shape, Box):
        return _box(o, d, 0.5 * np.asarray(shape.size, dtype=float))
    if isinstance(shape, Sphere):
        return _sphere(o, d, shape.radius)
    if isinstance(shape, Cylinder):
        return _cylinder(o, d, shape.radius, 0.5 * shape.length)
    raise TypeError(f"the camera cannot see a {type(shape).__name__}")


def _box(o: np.ndarray, d: np.ndarray, half: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1, t2 = (-half - o) * inv, (half - o) * inv
    near = np.nanmax(np.minimum(t1, t2), axis=1)
    far = np.nanmin(np.maximum(t1, t2), axis=1)
    out = np.where(near >= 0, near, far)  # from inside, the far side
    return np.where((near <= far) & (far >= 0), out, np.inf)


def _sphere(o: np.ndarray, d: np.ndarray, radius: float) -> np.ndarray:
    b = d @ o
    disc = b * b - (o @ o - radius * radius)
    root = np.sqrt(np.maximum(disc, 0.0))
    t = np.where(-b - root >= 0, -b - root, -b + root)
    return np.where((disc >= 0) & (t >= 0), t, np.inf)


def _cylinder(o: np.ndarray, d: np.ndarray, radius: float, half_length: float) -> np.ndarray:
    """About the z axis, from -half_length to +half_length: the side, then the caps."""
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = d[:, 0] * o[0] + d[:, 1] * o[1]
    c = o[0] ** 2 + o[1] ** 2 - radius * radius
    disc = b * b - a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.maximum(disc, 0.0))
        side = np.where(-b - root >= 0, (-b - root) / a, (-b + root) / a)
        side = np.where((disc >= 0) & (a > 1e-12) & (side >= 0), side, np.inf)
        z = o[2] + side * d[:, 2]
        side = np.where(np.abs(z) <= half_length, side, np.inf)
        best = side
        for cap in (-half_length, half_length):
            t = (cap - o[2]) / d[:, 2]
            x, y = o[0] + t * d[:, 0], o[1] + t * d[:, 1]
            ok = (t >= 0) & (x * x + y * y <= radius * radius)
            best = np.minimum(best, np.where(ok, t, np.inf))
    return best
