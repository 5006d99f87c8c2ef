"""Poses and rigid transforms as 4x4 numpy matrices, validated at the boundary."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import InvalidPoseError
from .names import number

_QUAT_EPS = 1e-12


@dataclass(frozen=True)
class Pose:
    """A position (x, y, z) and a unit quaternion (x, y, z, w), in a named frame."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    frame: str = ""

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous transform frame->pose (validated, quaternion normalised)."""
        return pose_to_matrix(self.position, self.orientation)

    @classmethod
    def from_matrix(cls, matrix: np.ndarray, frame: str = "") -> Pose:
        """The pose of a 4x4 homogeneous transform."""
        position, quat = matrix_to_pose(matrix)
        return cls(tuple(position), tuple(quat), frame)

    @classmethod
    def from_list(cls, values: Sequence[float], frame: str = "") -> Pose:
        """A pose from [x, y, z, qx, qy, qz, qw] (the seed-2 YAML goal form)."""
        if len(values) != 7:
            raise InvalidPoseError(f"pose list needs 7 values [x, y, z, qx, qy, qz, qw], got {len(values)}")
        return cls(tuple(values[:3]), tuple(values[3:]), frame)

    def to_list(self) -> list[float]:
        """[x, y, z, qx, qy, qz, qw] (from_list reads it back)."""
        return [float(v) for v in (*self.position, *self.orientation)]


@dataclass(frozen=True)
class Transform:
    """A named rigid transform parent->child (both frames in the name, as in tf)."""

    parent: str
    child: str
    matrix: np.ndarray = field(default_factory=lambda: np.eye(4))


def _finite_vector(values: Sequence[float], size: int, what: str) -> np.ndarray:
    try:
        vec = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidPoseError(f"{what} is not numeric: {values!r}") from exc
    if vec.shape != (size,):
        raise InvalidPoseError(f"{what} needs {size} values, got {vec.size}")
    if not np.all(np.isfinite(vec)):
        raise InvalidPoseError(f"{what} has NaN or inf: [{', '.join(number(v) for v in vec.tolist())}]")
    return vec


def unit_vector(values: Sequence[float], what: str = "axis") -> tuple[float, float, float]:
    """The unit 3-vector along `values`; InvalidPoseError for a zero, short or non-finite one."""
    vec = _finite_vector(values, 3, what)
    norm = float(np.linalg.norm(vec))
    if norm < 1e-9:
        raise InvalidPoseError(f"{what} is zero: it gives no direction")
    return tuple(float(v) for v in vec / norm)


def normalized_quaternion(quat: Sequence[float]) -> np.ndarray:
    """The unit quaternion (x, y, z, w) of `quat`; zero or non-finite quaternions are rejected."""
    q = _finite_vector(quat, 4, "quaternion")
    largest = float(np.max(np.abs(q)))
    if largest < _QUAT_EPS:
        raise InvalidPoseError(
            f"quaternion is zero (every component below {_QUAT_EPS:g} in size): it gives no orientation"
        )
    q = q / largest  # scaled first: the squares of components near 1e300 (or 1e-300) stay finite
    return q / math.sqrt(float(q @ q))


def quaternion_to_matrix(quat: Sequence[float]) -> np.ndarray:
    """The 3x3 rotation of a quaternion (x, y, z, w)."""
    x, y, z, w = normalized_quaternion(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(rot: np.ndarray) -> np.ndarray:
    """The unit quaternion (x, y, z, w) with w >= 0 of a 3x3 rotation."""
    m = np.asarray(rot, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    quat = np.array(q)
    quat /= np.linalg.norm(quat)
    return -quat if quat[3] < 0 else quat


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The 3x3 rotation of URDF fixed-axis roll, pitch, yaw (Rz(yaw) Ry(pitch) Rx(roll))."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def transform(rotation: np.ndarray | None = None, translation: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """A 4x4 homogeneous transform from a 3x3 rotation and a translation."""
    out = np.eye(4)
    if rotation is not None:
        out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


def pose_to_matrix(position: Sequence[float], quaternion: Sequence[float]) -> np.ndarray:
    """The 4x4 transform of a position and quaternion (x, y, z, w); raises InvalidPoseError."""
    pos = _finite_vector(position, 3, "position")
    return transform(quaternion_to_matrix(quaternion), pos)


def matrix_to_pose(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The position and quaternion (x, y, z, w) of a 4x4 transform."""
    m = np.asarray(matrix, dtype=float)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise InvalidPoseError(f"expected a finite 4x4 transform, got shape {m.shape}")
    return m[:3, 3].copy(), matrix_to_quaternion(m[:3, :3])


def invert(matrix: np.ndarray) -> np.ndarray:
    """The inverse of a rigid 4x4 transform."""
    out = np.eye(4)
    rot_t = matrix[:3, :3].T
    out[:3, :3] = rot_t
    out[:3, 3] = -rot_t @ matrix[:3, 3]
    return out


def pose_error(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Translation (m) and rotation (rad) distance between two 4x4 transforms."""
    dp = float(np.linalg.norm(a[:3, 3] - b[:3, 3]))
    rel = a[:3, :3].T @ b[:3, :3]
    # atan2 of the skew and symmetric parts stays accurate near zero, unlike acos(trace).
    skew = np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
    return dp, math.atan2(0.5 * float(np.linalg.norm(skew)), 0.5 * (float(np.trace(rel)) - 1.0))


def matrix_to_rpy(rot: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of a 3x3 rotation (inverse of rpy_to_matrix)."""
    pitch = math.atan2(-rot[2, 0], math.hypot(rot[0, 0], rot[1, 0]))
    if abs(math.cos(pitch)) < 1e-12:  # gimbal lock: put all of the z rotation into yaw
        return 0.0, pitch, math.atan2(-rot[0, 1], rot[1, 1])
    return math.atan2(rot[2, 1], rot[2, 2]), pitch, math.atan2(rot[1, 0], rot[0, 0])
