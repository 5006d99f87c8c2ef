"""Denavit-Hartenberg parameters of a 6R chain, derived from its URDF axes, and the UR test."""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from ...model.geometry import invert
from ..chain import KinematicChain

_EPS = 1e-9


def dh_matrix(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard DH transform Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


@dataclass(frozen=True)
class DhModel:
    """A chain as base->frame0, six DH joints theta_i = sign_i * q_i + offset_i, then frame6->tip."""

    d: tuple[float, ...]
    a: tuple[float, ...]
    alpha: tuple[float, ...]
    offset: tuple[float, ...]
    sign: tuple[float, ...]
    base: np.ndarray
    tool: np.ndarray

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Base->tip transform of configuration q."""
        out = self.base.copy()
        for i in range(6):
            out = out @ dh_matrix(self.sign[i] * q[i] + self.offset[i], self.d[i], self.a[i], self.alpha[i])
        return out @ self.tool

    def is_ur_like(self, tol: float = 1e-6) -> bool:
        """True for the UR pattern: a1 = a4 = a5 = a6 = d2 = d3 = 0, alpha = (+-90, 0, 0, +-90, +-90, 0)."""
        half = math.pi / 2
        zeros = (
            self.a[0],
            self.a[3],
            self.a[4],
            self.a[5],
            self.d[1],
            self.d[2],
            self.alpha[1],
            self.alpha[2],
            self.alpha[5],
        )
        right = (self.alpha[0], self.alpha[3], self.alpha[4])
        return (
            all(abs(v) < tol for v in zeros)
            and all(abs(abs(v) - half) < tol for v in right)
            and abs(self.a[1]) > tol
            and abs(self.a[2]) > tol
        )


def _frame(origin: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, 0], out[:3, 1], out[:3, 2], out[:3, 3] = x, np.cross(z, x), z, origin
    return out


def _signed_angle(a: np.ndarray, b: np.ndarray, axis: np.ndarray) -> float:
    return math.atan2(float(np.cross(a, b) @ axis), float(a @ b))


def _perpendicular(z: np.ndarray, hint: np.ndarray) -> np.ndarray:
    x = hint - (hint @ z) * z
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0.0, 1.0, 0.0]) - z[1] * z
    return x / np.linalg.norm(x)


def _next_frame(origin: np.ndarray, x_prev: np.ndarray, z_prev: np.ndarray, point: np.ndarray, z: np.ndarray):
    """DH frame i from frame i-1 and the line (point, z) of axis i+1: (origin, x, d, a)."""
    cross = np.cross(z_prev, z)
    if np.linalg.norm(cross) < 1e-9:  # parallel axes: the common normal through the previous origin
        foot = point + ((origin - point) @ z) * z
        normal = foot - origin
        a = float(np.linalg.norm(normal))
        if a < _EPS:
            return None
        return foot, normal / a, 0.0, a
    # closest points of the two lines
    w = origin - point
    b = float(z_prev @ z)
    denom = 1.0 - b * b
    t_prev = (b * (z @ w) - (z_prev @ w)) / denom
    t_next = ((z @ w) - b * (z_prev @ w)) / denom
    c_prev, c_next = origin + t_prev * z_prev, point + t_next * z
    normal = c_next - c_prev
    a = float(np.linalg.norm(normal))
    x = cross / np.linalg.norm(cross) if a < _EPS else normal / a
    return c_next, x, float(t_prev), a


_DERIVED: weakref.WeakKeyDictionary[KinematicChain, DhModel | None] = weakref.WeakKeyDictionary()


def derive_dh(chain: KinematicChain) -> DhModel | None:
    """The DH model of a 6-revolute chain from its zero-configuration axes, or None if it has none.

    Derived once per chain: solver selection asks before the solver itself is built.
    """
    if chain not in _DERIVED:
        _DERIVED[chain] = _derive(chain)
    return _DERIVED[chain]


def _derive(chain: KinematicChain) -> DhModel | None:
    if chain.dof != 6 or not all(chain.revolute):
        return None
    frames = chain.fk_frames(np.zeros(6))
    points = [f[:3, 3] for f in frames[:-1]]
    axes = [f[:3, :3] @ j.axis for f, j in zip(frames[:-1], chain.joints)]
    signs = [1.0]
    for i in range(1, 6):  # parallel neighbours get the same direction so their alpha is 0, not pi
        s = -1.0 if axes[i] @ (signs[-1] * axes[i - 1]) < -1 + 1e-9 else 1.0
        signs.append(s)
    z_axes = [s * ax for s, ax in zip(signs, axes)]
    z0 = z_axes[0]
    origin = points[0] - (points[0] @ z0) * z0 + 0.0  # foot of the base origin on axis 1
    x_prev = _perpendicular(z0, np.array([1.0, 0.0, 0.0]))
    base = _frame(origin, x_prev, z0)
    d, a, alpha, offset = [], [], [], []
    for i in range(1, 6):
        nxt = _next_frame(origin, x_prev, z_axes[i - 1], points[i], z_axes[i])
        if nxt is None:
            return None
        new_origin, x, di, ai = nxt
        offset.append(_signed_angle(x_prev, x, z_axes[i - 1]))
        alpha.append(_signed_angle(z_axes[i - 1], z_axes[i], x))
        d.append(di)
        a.append(ai)
        origin, x_prev = new_origin, x
    tip = frames[-1]
    d6 = float((tip[:3, 3] - origin) @ z_axes[5])
    last = _frame(origin + d6 * z_axes[5], x_prev, z_axes[5])
    d.append(d6)
    a.append(0.0)
    alpha.append(0.0)
    offset.append(0.0)
    model = DhModel(tuple(d), tuple(a), tuple(alpha), tuple(offset), tuple(signs), base, invert(last) @ tip)
    return model if _matches(model, chain) else None


def _matches(model: DhModel, chain: KinematicChain, samples: int = 20, tol: float = 1e-9) -> bool:
    """True when the DH model reproduces the chain's FK on random configurations."""
    rng = np.random.default_rng(1)
    for q in rng.uniform(-math.pi, math.pi, size=(samples, 6)):
        if np.max(np.abs(model.fk(q) - chain.fk(q))) > tol:
            return False
    return True
