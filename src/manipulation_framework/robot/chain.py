"""A serial kinematic chain between two links: FK, Jacobian and joint limits, batched with numpy."""

from __future__ import annotations

import dataclasses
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
    acceleration: float = float("inf")  # rad/s^2 (m/s^2) from MoveIt's joint_limits.yaml, else unknown


#: m: the reach below which a chain's prismatic joints are weighted as if it were this long
MIN_REACH = 0.1


class KinematicChain:
    """The actuated joints from a base link to a tip link, with fixed segments folded in; or, made by
    `joined`, several such chains below one base as one group (each joint's parent by index)."""

    def __init__(self, model: RobotModel, base: str, tip: str) -> None:
        path = model.chain(base, tip)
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
                    joint.name,
                    joint.type,
                    joint.axis,
                    pending @ joint.origin,
                    lim.lower,
                    lim.upper,
                    lim.velocity,
                    lim.acceleration,
                )
            )
            pending = np.eye(4)
        if not joints:
            raise ChainError(f"{base!r} -> {tip!r} has no actuated joint")
        self._set(model, base, path, joints, tuple(range(-1, len(joints) - 1)), ((tip, len(joints) - 1, pending),))
        self.members: tuple[KinematicChain, ...] = ()

    @classmethod
    def joined(cls, model: RobotModel, base: str, chains: list[KinematicChain]) -> KinematicChain:
        """The chains as one group below `base`, their joints one after the other (each chain's base
        must be rigidly connected to `base`; no joint may be in two chains)."""
        if len(chains) < 2:
            raise ChainError(f"joining chains below {base!r} needs at least two, got {len(chains)}")
        joints: list[ChainJoint] = []
        parents: list[int] = []
        ends = []
        for chain in chains:
            offset = model.rigid_transform(base, chain.base)
            shift = len(joints)
            repeated = sorted(set(chain.joint_names) & {j.name for j in joints})
            if repeated:
                raise ChainError(f"joint(s) {repeated} are in more than one of the chains joined below {base!r}")
            joints += [dataclasses.replace(chain.joints[0], pre=offset @ chain.joints[0].pre), *chain.joints[1:]]
            parents += [p + shift if p >= 0 else -1 for p in chain.parents]
            ends += [(tip, j + shift, post) for tip, j, post in chain.ends]
        out = cls.__new__(cls)
        out._set(model, base, [j for c in chains for j in c.urdf_joints], joints, tuple(parents), tuple(ends))
        out.members = tuple(chains)
        return out

    def _set(self, model: RobotModel, base: str, path: list[Joint], joints: list[ChainJoint], parents, ends) -> None:
        self.model = model
        self.base = base
        self.urdf_joints: list[Joint] = path
        self.joints = tuple(joints)
        self.parents: tuple[int, ...] = parents  # each joint's parent joint, -1 for the base
        self.ends: tuple[tuple[str, int, np.ndarray], ...] = ends  # per tip: link, last joint, its frame -> tip
        self.tips = tuple(tip for tip, _, _ in ends)
        self.tip = self.tips[0]
        self.post = ends[0][2]
        self.joint_names = [j.name for j in joints]
        self.lower = np.array([j.lower for j in joints])
        self.upper = np.array([j.upper for j in joints])
        self.velocity_limits = np.array([j.velocity for j in joints])
        self.acceleration_limits = np.array([j.acceleration for j in joints])  # inf: not given
        self.revolute = np.array([j.type != "prismatic" for j in joints])
        self._limit_rows = tuple(zip(self.lower.tolist(), self.upper.tolist(), self.revolute.tolist()))
        above = []
        for parent in parents:
            above.append((above[parent] if parent >= 0 else ()) + (len(above),))
        self._ancestors = tuple(above)
        self.depths = tuple(len(path) - 1 for path in above)  # each joint's place on its branch

    def ancestors(self, joint: int) -> tuple[int, ...]:
        """The joints that move joint `joint`'s frame, from the base down, `joint` last."""
        return self._ancestors[joint]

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
        if self.members:
            return np.concatenate([c.distance_weights for c in self.members])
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
        self._one_tip("FK")
        return self.fk_frames(q)[-1]

    def fk_frames(self, q: np.ndarray) -> list[np.ndarray]:
        """Base->frame transforms after each joint, then base->tip (one per tip), as (..., 4, 4) arrays."""
        arr = self.check_configuration(q)
        batch = arr.shape[:-1]
        base = np.broadcast_to(np.eye(4), batch + (4, 4))
        frames = []
        for i, joint in enumerate(self.joints):
            motion = np.broadcast_to(np.eye(4), batch + (4, 4)).copy()
            if joint.type == "prismatic":
                motion[..., :3, 3] = arr[..., i, None] * joint.axis
            else:
                motion[..., :3, :3] = rotations(joint.axis, arr[..., i])
            parent = self.parents[i]
            frames.append((base if parent < 0 else frames[parent]) @ joint.pre @ motion)
        frames.extend(frames[last] @ post for _, last, post in self.ends)
        return frames

    def _one_tip(self, what: str) -> None:
        if len(self.ends) > 1:
            raise ChainError(f"{what} needs one tip: {self.base!r} -> {list(self.tips)} has {len(self.ends)}")

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian (6, dof) of the tip in the base frame, rows (v, w)."""
        self._one_tip("a Jacobian")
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
        lo, hi = self._sampled_limits()
        return rng.uniform(lo, hi, size=(count, self.dof))

    def branch_samples(self, count: int, seed: int) -> np.ndarray:
        """`count` uniform samples within limits drawn from `seed`, a joint's value by its place on
        its branch: a chain's joints get the same values as a group of their own and as one branch
        of a joined group (what is measured on them, and cached, is the same); for a lone chain,
        `random_configurations(count, default_rng(seed))`."""
        lo, hi = self._sampled_limits()
        u = np.random.default_rng(seed).random((count, max(self.depths) + 1))
        return lo + (hi - lo) * u[:, list(self.depths)]

    def _sampled_limits(self) -> tuple[np.ndarray, np.ndarray]:
        return (
            np.where(np.isfinite(self.lower), self.lower, -math.pi),
            np.where(np.isfinite(self.upper), self.upper, math.pi),
        )

    def middle_configuration(self) -> np.ndarray:
        """The middle of the joint limits (0 for unbounded joints)."""
        mid = 0.5 * (self.lower + self.upper)
        return np.where(np.isfinite(mid), mid, 0.0)
