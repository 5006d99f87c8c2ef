"""Closed-form IK for arms with the UR geometry: all (up to 8) solutions, single or batched.

The geometry comes from the chain's URDF axes (ur_geometry.derive_dh); the formulas are
written once over a math namespace so the same code serves one pose with `math` (fast for
scalars) and many poses with numpy (vectorised over poses and the 8 branches).
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any, NamedTuple

import numpy as np

from ...model.errors import ChainError
from ..chain import TWO_PI, KinematicChain, wrap_into_limits
from .base import IK_SOLVERS, IkSolver
from .ur_geometry import derive_dh

_DOMAIN_TOL = 1e-9


def _clamp_math(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


_MATH = SimpleNamespace(
    sin=math.sin,
    cos=math.cos,
    atan2=math.atan2,
    sqrt=math.sqrt,
    clamp=_clamp_math,
    abs=abs,
    where=lambda cond, a, b: a if cond else b,
)
_NUMPY = SimpleNamespace(
    sin=np.sin,
    cos=np.cos,
    atan2=np.arctan2,
    sqrt=np.sqrt,
    clamp=lambda x: np.clip(x, -1.0, 1.0),
    abs=np.abs,
    where=np.where,
)

SIGNS = (1.0, -1.0)


class _Params:
    """DH constants the formulas read, kept as plain floats for the scalar path."""

    def __init__(self, chain: KinematicChain) -> None:
        dh = derive_dh(chain)
        if dh is None or not dh.is_ur_like():
            raise ChainError(f"chain {chain.base!r} -> {chain.tip!r} does not have the UR geometry")
        self.dh = dh
        self.d1, _, _, self.d4, self.d5, self.d6 = dh.d
        _, self.a2, self.a3, _, _, _ = dh.a
        self.s1, self.s4, self.s5 = (1.0 if dh.alpha[i] > 0 else -1.0 for i in (0, 3, 4))
        self.base_inv = np.linalg.inv(dh.base)
        self.tool_inv = np.linalg.inv(dh.tool)
        self.offset = dh.offset
        self.sign = dh.sign


class _Shoulder(NamedTuple):
    theta1: Any
    s1: Any
    c1: Any
    p5: tuple
    valid: Any
    gap: Any  # cos(asin(ratio)): 0 where both shoulder branches coincide


class _Wrist(NamedTuple):
    theta5: Any
    theta6: Any
    o4: tuple
    x4: tuple
    valid: Any
    gap: Any  # |sin(theta5)|: 0 where both wrist branches coincide


def _shoulder(p: _Params, t, shoulder, xp) -> _Shoulder:
    """Joint 1 of one shoulder branch for frame0->frame6 entries t = (r00..r22, px, py, pz)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = t
    # wrist centre (frame 5 origin) lies d6 back along the tool axis
    p5 = (px - p.d6 * r02, py - p.d6 * r12, pz - p.d6 * r22)
    radius = xp.sqrt(p5[0] * p5[0] + p5[1] * p5[1])
    ratio = p.s1 * p.d4 / xp.where(radius > 1e-12, radius, 1e-12)
    valid = xp.abs(ratio) <= 1.0 + _DOMAIN_TOL
    ratio = xp.clamp(ratio)
    gap = xp.sqrt(1.0 - ratio * ratio)
    asin_r = xp.atan2(ratio, gap)
    theta1 = xp.atan2(p5[1], p5[0]) + 0.5 * math.pi * (1.0 - shoulder) + shoulder * asin_r  # phi+asin, phi+pi-asin
    return _Shoulder(theta1, xp.sin(theta1), xp.cos(theta1), p5, valid, gap)


def _wrist(p: _Params, t, sh: _Shoulder, wrist, xp) -> _Wrist:
    """Joints 5 and 6 of one wrist branch, with frame 4's origin and x-axis."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = t[:9]
    p5 = sh.p5
    z3x, z3y = p.s1 * sh.s1, -p.s1 * sh.c1  # direction of the parallel axes 2-4 (z3z = 0)
    c5 = -p.s4 * p.s5 * (r02 * z3x + r12 * z3y)
    valid = sh.valid & (xp.abs(c5) <= 1.0 + _DOMAIN_TOL)
    c5 = xp.clamp(c5)
    gap = xp.sqrt(1.0 - c5 * c5)
    s5 = wrist * gap
    # at the wrist singularity (s5 = 0) theta6 is free and this picks one
    theta6 = xp.atan2(-p.s4 * (r01 * z3x + r11 * z3y) * wrist, p.s4 * (r00 * z3x + r10 * z3y) * wrist)
    s6, c6 = xp.sin(theta6), xp.cos(theta6)
    o4 = (
        p5[0] - p.d5 * p.s5 * (s6 * r00 + c6 * r01),
        p5[1] - p.d5 * p.s5 * (s6 * r10 + c6 * r11),
        p5[2] - p.d5 * p.s5 * (s6 * r20 + c6 * r21),
    )
    x4 = (
        c5 * c6 * r00 - c5 * s6 * r01 + p.s5 * s5 * r02,
        c5 * c6 * r10 - c5 * s6 * r11 + p.s5 * s5 * r12,
        c5 * c6 * r20 - c5 * s6 * r21 + p.s5 * s5 * r22,
    )
    return _Wrist(xp.atan2(s5, c5), theta6, o4, x4, valid, gap)


def _elbow(p: _Params, sh: _Shoulder, wr: _Wrist, elbow, xp):
    """Joints 2, 3 and 4 of one elbow branch (the planar 2R arm in frame 1), validity and |sin(theta3)|."""
    s1, c1, o4, x4 = sh.s1, sh.c1, wr.o4, wr.x4
    u = o4[0] * c1 + o4[1] * s1
    v = p.s1 * (o4[2] - p.d1)
    c3 = (u * u + v * v - p.a2 * p.a2 - p.a3 * p.a3) / (2.0 * p.a2 * p.a3)
    valid = wr.valid & (xp.abs(c3) <= 1.0 + _DOMAIN_TOL)
    c3 = xp.clamp(c3)
    gap = xp.sqrt(1.0 - c3 * c3)
    s3 = elbow * gap
    theta3 = xp.atan2(s3, c3)
    theta2 = xp.atan2(v, u) - xp.atan2(p.a3 * s3, p.a2 + p.a3 * c3)
    theta4 = xp.atan2(p.s1 * x4[2], x4[0] * c1 + x4[1] * s1) - theta2 - theta3
    return theta2, theta3, theta4, valid, gap


@IK_SOLVERS.register
class UrAnalyticSolver(IkSolver):
    """All closed-form solutions of a UR-geometry arm, each moved by whole turns into the limits.

    Parameters: distinct_tolerance (rad); two branches closer than it are one solution.
    """

    name = "ur_analytic"
    priority = 0

    def __init__(self, chain: KinematicChain, distinct_tolerance: float = 1e-6) -> None:
        super().__init__(chain)
        self.params = _Params(chain)
        self._distinct = distinct_tolerance
        self._rows = tuple(
            (sign, offset, *limits)
            for sign, offset, limits in zip(self.params.sign, self.params.offset, chain.limit_rows())
        )

    @classmethod
    def supports(cls, chain: KinematicChain) -> bool:
        """True when the chain's URDF geometry is that of a UR arm."""
        dh = derive_dh(chain)
        return dh is not None and dh.is_ur_like()

    def solve(self, target: np.ndarray, seed: np.ndarray, max_solutions: int, timeout: float) -> np.ndarray:
        """Every branch within limits (the turn nearest `seed`), at most `max_solutions`."""
        p = self.params
        t06 = p.base_inv @ target @ p.tool_inv
        t = t06[:3, :3].ravel().tolist() + t06[:3, 3].tolist()
        reference = np.asarray(seed, dtype=float).tolist()
        rows = self._rows

        def joint(i: int, theta: float) -> float | None:
            sign, offset, lower, upper, revolute = rows[i]
            return wrap_into_limits(sign * (theta - offset), reference[i], lower, upper, revolute)

        tol = self._distinct
        found: list[list[float]] = []
        # Each joint is mapped to the URDF and wrapped into its limits at the stage that computes
        # it; the second branch of a pair is skipped where it coincides with the first (gap ~ 0).
        for shoulder in SIGNS:
            sh = _shoulder(p, t, shoulder, _MATH)
            if not sh.valid or (shoulder < 0 and sh.gap < tol) or (q1 := joint(0, sh.theta1)) is None:
                continue
            for wrist in SIGNS:
                wr = _wrist(p, t, sh, wrist, _MATH)
                if not wr.valid or (wrist < 0 and wr.gap < tol):
                    continue
                q5, q6 = joint(4, wr.theta5), joint(5, wr.theta6)
                if q5 is None or q6 is None:
                    continue
                for elbow in SIGNS:
                    theta2, theta3, theta4, valid, gap = _elbow(p, sh, wr, elbow, _MATH)
                    if not valid or (elbow < 0 and gap < tol):
                        continue
                    q2, q3, q4 = joint(1, theta2), joint(2, theta3), joint(3, theta4)
                    if q2 is None or q3 is None or q4 is None:
                        continue
                    found.append([q1, q2, q3, q4, q5, q6])
                    if len(found) >= max_solutions:
                        return np.array(found)
        return np.array(found).reshape(-1, 6)

    def solve_all(self, targets: np.ndarray, seed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """All 8 branches of N targets (N, 4, 4): configurations (N, 8, 6) and a validity mask (N, 8)."""
        p = self.params
        t06 = p.base_inv @ np.asarray(targets, dtype=float) @ p.tool_inv
        # entries of shape (N, 1, 1, 1) broadcast against the branch signs over axes (shoulder, wrist, elbow)
        t = [t06[:, r, c, None, None, None] for r in range(3) for c in range(3)]
        t += [t06[:, r, 3, None, None, None] for r in range(3)]
        sign = np.array(SIGNS)
        sh = _shoulder(p, t, sign[:, None, None], _NUMPY)
        wr = _wrist(p, t, sh, sign[None, :, None], _NUMPY)
        theta2, theta3, theta4, valid, _ = _elbow(p, sh, wr, sign[None, None, :], _NUMPY)
        thetas = np.broadcast_arrays(sh.theta1, theta2, theta3, theta4, wr.theta5, wr.theta6, valid)
        theta = np.stack(thetas[:6], axis=-1).reshape(len(t06), 8, 6)
        valid = thetas[6].reshape(len(t06), 8)
        q = np.asarray(p.sign) * (theta - np.asarray(p.offset))
        q = q + TWO_PI * np.round((np.asarray(seed, dtype=float) - q) / TWO_PI)
        lower, upper = self.chain.lower, self.chain.upper
        q = np.where(q > upper, q - TWO_PI, q)
        q = np.where(q < lower, q + TWO_PI, q)
        valid = valid & np.all((q >= lower - 1e-9) & (q <= upper + 1e-9), axis=-1)
        # a branch equal to an earlier valid one (at singularities) is not a new solution
        for j in range(1, 8):
            same = np.all(np.abs(q[:, j : j + 1] - q[:, :j]) <= self._distinct, axis=-1) & valid[:, :j]
            valid[:, j] &= ~np.any(same, axis=-1)
        return q, valid

    def solve_batch(
        self, targets: np.ndarray, seed: np.ndarray, max_solutions: int, timeout: float
    ) -> list[np.ndarray]:
        """Solutions (M_i, 6) for each of N targets, vectorised over poses and branches."""
        q, valid = self.solve_all(targets, seed)
        return [q[i][valid[i]][:max_solutions] for i in range(len(q))]
