"""A serial kinematic chain between two links: FK, Jacobian and joint limits, batched with numpy."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..model.errors import ChainError, InvalidJointStateError
from ..model.names import number
from .urdf_model import Joint, RobotModel

TWO_PI = 2.0 * math.pi
#: rad (m): a larger joint value is not a joint position, even of a continuous joint
MAX_JOINT_VALUE = 1e6
_INV_TWO_PI = 1.0 / TWO_PI


def wrap_into_limits(value: float, reference: float, lower: float, upper: float, revolute: bool) -> float | None:
    """The whole-turn variant of one joint value nearest `reference` within [lower, upper], or None."""
    if revolute:
        value += TWO_PI * round((reference - value) * _INV_TWO_PI)
        if value > upper:
            value -= TWO_PI
        elif value < lower:
            value += TWO_PI
    return value if lower - 1e-9 <= value <= upper + 1e-9 else None


def rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) about a unit axis by N angles (Rodrigues)."""
    x, y, z = axis
    c, s = np.cos(angles), np.sin(angles)
    v = 1.0 - c
    out = np.empty(angles.shape + (3, 3))
    out[..., 0, 0] = c + x * x * v
    out[..., 0, 1] = x * y * v - z * s
    out[..., 0, 2] = x * z * v + y * s
    out[..., 1, 0] = y * x * v + z * s
    out[..., 1, 1] = c + y * y * v
    out[..., 1, 2] = y * z * v - x * s
    out[..., 2, 0] = z * x * v - y * s
    out[..., 2, 1] = z * y * v + x * s
    out[..., 2, 2] = c + z * z * v
    return out


@dataclass(frozen=True)
class ChainJoint:
    """An actuated joint of a chain, with the fixed transform that precedes it."""

    name: str
    type: str
    axis: np.ndarray
    pre: np.ndarray
    lower: float
    upper: float
    velocity: float


#: m: the reach below which a chain's prismatic joints are weighted as if it were this long
MIN_REACH = 0.1


class KinematicChain:
    """The actuated joints from a base link to a tip link, with fixed segments folded in."""

    def __init__(self, model: RobotModel, base: str, tip: str) -> None:
        path = model.chain(base, tip)
        self.model = model
        self.base = base
        self.tip = tip
        self.urdf_joints: list[Joint] = path
        joints: list[ChainJoint] = []
        pending = np.eye(4)
        for joint in path:
            if joint.type == "fixed":
                pending = pending @ joint.origin
                continue
            if joint.type not in ("revolute", "continuous", "prismatic"):
                raise ChainError(
                    f"joint {joint.name!r} in {base!r} -> {tip!r} is {joint.type}: not supported in a chain"
                )
            if joint.mimic is not None:
                raise ChainError(f"joint {joint.name!r} in {base!r} -> {tip!r} mimics {joint.mimic.joint!r}")
            lim = joint.limits
            joints.append(
                ChainJoint(
                    joint.name, joint.type, joint.axis, pending @ joint.origin, lim.lower, lim.upper, lim.velocity
                )
            )
            pending = np.eye(4)
        if not joints:
            raise ChainError(f"{base!r} -> {tip!r} has no actuated joint")
        self.joints = tuple(joints)
        self.post = pending
        self.joint_names = [j.name for j in joints]
        self.lower = np.array([j.lower for j in joints])
        self.upper = np.array([j.upper for j in joints])
        self.velocity_limits = np.array([j.velocity for j in joints])
        self.revolute = np.array([j.type != "prismatic" for j in joints])
        self._limit_rows = tuple(zip(self.lower.tolist(), self.upper.tolist(), self.revolute.tolist()))

    @property
    def dof(self) -> int:
        """Number of actuated joints."""
        return len(self.joints)

    @functools.cached_property
    def distance_weights(self) -> np.ndarray:
        """Per joint, the weight of its change in the planners' joint-space distance (decision 100):
        1 for a revolute joint (rad); for a prismatic one 1 / reach (rad per m), the reach being the
        chain's length after its first revolute joint: a metre of travel counts as the turn that
        moves the arm's far end a metre."""
        first = int(np.argmax(self.revolute)) if self.revolute.any() else self.dof
        lengths = [float(np.linalg.norm(j.pre[:3, 3])) for j in self.joints[first + 1 :]]
        reach = max(sum(lengths) + float(np.linalg.norm(self.post[:3, 3])), MIN_REACH)
        return np.where(self.revolute, 1.0, 1.0 / reach)

    def check_configuration(self, q: np.ndarray) -> np.ndarray:
        """`q` as a float array of shape (..., dof); raises InvalidJointStateError on size or NaN/inf."""
        arr = np.asarray(q, dtype=float)
        if arr.shape[-1:] != (self.dof,):
            raise InvalidJointStateError(
                f"expected {self.dof} joint values for {self.joint_names}, got shape {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            bad = ~np.all(np.isfinite(arr.reshape(-1, self.dof)), axis=0)
            raise InvalidJointStateError(
                f"joint values have NaN or inf: joint(s) {[n for n, b in zip(self.joint_names, bad) if b]}"
            )
        return arr

    def check_seed(self, q: np.ndarray) -> np.ndarray:
        """`q` as an IK seed: finite, each joint within its limits or one whole turn from them (then
        turned into them); raises InvalidJointStateError naming the first joint that is not."""
        arr = self.check_configuration(q)
        if arr.shape != (self.dof,):
            raise InvalidJointStateError(f"a seed is one configuration of {self.dof} joint values, got {arr.shape}")
        out = arr.copy()
        for i, (value, (lo, hi, revolute)) in enumerate(zip(arr.tolist(), self._limit_rows)):
            turned = value
            if revolute and not lo <= value <= hi:
                turned = next((v for v in (value - TWO_PI, value + TWO_PI) if lo <= v <= hi), value)
            if not lo - 1e-9 <= turned <= hi + 1e-9 or abs(turned) > MAX_JOINT_VALUE:
                turn = " even after a whole turn" if revolute and math.isfinite(hi - lo) else ""
                raise InvalidJointStateError(
                    f"seed joint {self.joint_names[i]!r} = {number(value)} is outside its limits "
                    f"[{number(lo)}, {number(hi)}]{turn}"
                )
            out[i] = turned
        return out

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Base->tip transform (4, 4) for one configuration, or (N, 4, 4) for N configurations."""
        return self.fk_frames(q)[-1]

    def fk_frames(self, q: np.ndarray) -> list[np.ndarray]:
        """Base->frame transforms after each joint, then base->tip, as (..., 4, 4) arrays."""
        arr = self.check_configuration(q)
        batch = arr.shape[:-1]
        current = np.broadcast_to(np.eye(4), batch + (4, 4))
        frames = []
        for i, joint in enumerate(self.joints):
            motion = np.broadcast_to(np.eye(4), batch + (4, 4)).copy()
            if joint.type == "prismatic":
                motion[..., :3, 3] = arr[..., i, None] * joint.axis
            else:
                motion[..., :3, :3] = rotations(joint.axis, arr[..., i])
            current = current @ joint.pre @ motion
            frames.append(current)
        frames.append(current @ self.post)
        return frames

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian (6, dof) of the tip in the base frame, rows (v, w)."""
        frames = self.fk_frames(q)
        tip = frames[-1][..., :3, 3]
        jac = np.zeros(tip.shape[:-1] + (6, self.dof))
        for i, joint in enumerate(self.joints):
            axis = frames[i][..., :3, :3] @ joint.axis
            if joint.type == "prismatic":
                jac[..., :3, i] = axis
            else:
                jac[..., :3, i] = np.cross(axis, tip - frames[i][..., :3, 3])
                jac[..., 3:, i] = axis
        return jac

    def within_limits(self, q: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """True where every joint of `q` (..., dof) lies within its position limits."""
        arr = np.asarray(q, dtype=float)
        return np.all((arr >= self.lower - tol) & (arr <= self.upper + tol), axis=-1)

    def nearest_within_limits(self, q: np.ndarray, reference: np.ndarray) -> np.ndarray | None:
        """The 2*pi-turn variant of `q` within limits closest to `reference`, or None if none is."""
        out = self.nearest_within_limits_list(q.tolist(), reference.tolist())
        return None if out is None else np.array(out)

    def nearest_within_limits_list(self, q: list[float], reference: list[float]) -> list[float] | None:
        """`nearest_within_limits` on plain lists: it runs per IK candidate, where numpy calls cost most."""
        out = []
        for value, ref, (lo, hi, rev) in zip(q, reference, self._limit_rows):
            value = wrap_into_limits(value, ref, lo, hi, rev)
            if value is None:
                return None
            out.append(value)
        return out

    def limit_rows(self) -> tuple[tuple[float, float, bool], ...]:
        """(lower, upper, revolute) of each joint, as plain Python values."""
        return self._limit_rows

    def turn_variants(self, q: np.ndarray) -> np.ndarray:
        """Every 2*pi-turn variant of `q` within limits, shape (M, dof) with M >= 0."""
        choices = []
        for i in range(self.dof):
            if not self.revolute[i] or not math.isfinite(self.upper[i] - self.lower[i]):
                choices.append(np.array([q[i]]))
                continue
            k_lo = math.ceil((self.lower[i] - q[i]) / TWO_PI - 1e-12)
            k_hi = math.floor((self.upper[i] - q[i]) / TWO_PI + 1e-12)
            choices.append(q[i] + TWO_PI * np.arange(k_lo, k_hi + 1))
        grids = np.meshgrid(*choices, indexing="ij")
        variants = np.stack([g.reshape(-1) for g in grids], axis=-1)
        return variants[self.within_limits(variants)]

    def random_configurations(self, count: int, rng: np.random.Generator) -> np.ndarray:
        """`count` uniform samples within limits (continuous joints in [-pi, pi])."""
        lo = np.where(np.isfinite(self.lower), self.lower, -math.pi)
        hi = np.where(np.isfinite(self.upper), self.upper, math.pi)
        return rng.uniform(lo, hi, size=(count, self.dof))

    def middle_configuration(self) -> np.ndarray:
        """The middle of the joint limits (0 for unbounded joints)."""
        mid = 0.5 * (self.lower + self.upper)
        return np.where(np.isfinite(mid), mid, 0.0)
