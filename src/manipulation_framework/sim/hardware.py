"""The simulated robot hardware: joint positions integrated at a fixed rate from position commands.

Each joint tracks its commanded position and velocity as a stiff position-controlled drive
does: dq/dt = v_cmd + (q_cmd - q) / time_constant, within the joint's velocity limit, and q
stays within its position limits. Controllers write commands; `step` integrates them.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..model.errors import ConfigError
from ..robot.urdf_model import RobotModel


@dataclass(frozen=True)
class JointSpec:
    """A simulated joint: its limits (rad or m) and velocity limit (per s)."""

    name: str
    lower: float
    upper: float
    max_velocity: float


def joint_specs(model: RobotModel) -> list[JointSpec]:
    """Every actuated, non-mimic joint of a robot model, with its URDF limits."""
    out = []
    for joint in model.joints.values():
        if joint.type in ("revolute", "continuous", "prismatic") and joint.mimic is None:
            lim = joint.limits
            velocity = lim.velocity if np.isfinite(lim.velocity) and lim.velocity > 0 else 1.0
            out.append(JointSpec(joint.name, lim.lower, lim.upper, velocity))
    return out


class SimHardware:
    """Joint states and position commands; thread-safe (the stepping thread and readers)."""

    def __init__(
        self, joints: Sequence[JointSpec], initial: Mapping[str, float] | None = None, time_constant: float = 0.004
    ) -> None:
        self.joints = tuple(joints)
        self.names = tuple(j.name for j in joints)
        self._index = {name: i for i, name in enumerate(self.names)}
        self.lower = np.array([j.lower for j in joints])
        self.upper = np.array([j.upper for j in joints])
        self.max_velocity = np.array([j.max_velocity for j in joints])
        self.time_constant = time_constant
        self._lock = threading.Lock()
        q = np.clip(np.zeros(len(joints)), self.lower, self.upper)
        for name, value in (initial or {}).items():
            q[self.index(name)] = value
        if np.any(q < self.lower - 1e-9) or np.any(q > self.upper + 1e-9):
            raise ConfigError(f"simulated hardware: initial positions outside the limits: {dict(zip(self.names, q))}")
        self._q, self._v = q, np.zeros(len(joints))
        self._q_cmd, self._v_cmd = q.copy(), np.zeros(len(joints))

    def index(self, name: str) -> int:
        """The index of joint `name`; ConfigError naming the known ones."""
        try:
            return self._index[name]
        except KeyError:
            raise ConfigError(f"no joint {name!r} in the simulated robot (joints: {list(self.names)})") from None

    def indices(self, names: Sequence[str]) -> list[int]:
        """Indices of several joints."""
        return [self.index(n) for n in names]

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of all positions and velocities."""
        with self._lock:
            return self._q.copy(), self._v.copy()

    def command(self, indices: Sequence[int], positions: np.ndarray, velocities: np.ndarray | None = None) -> None:
        """Sets the position (and feed-forward velocity) commands of some joints."""
        with self._lock:
            self._q_cmd[indices] = positions
            self._v_cmd[indices] = 0.0 if velocities is None else velocities

    def hold(self, indices: Sequence[int]) -> None:
        """Commands some joints to stay where they are."""
        with self._lock:
            self._q_cmd[indices] = self._q[indices]
            self._v_cmd[indices] = 0.0

    def step(self, dt: float) -> None:
        """Integrates the commands over dt seconds: the drive's first-order lag solved exactly, so that
        a late cycle (dt beyond twice the time constant) cannot make the joints ring as an explicit
        step would."""
        if dt <= 0.0:
            return
        with self._lock:
            settles = self._q_cmd + self._v_cmd * self.time_constant  # where the lag converges
            q = settles + (self._q - settles) * math.exp(-dt / self.time_constant)
            v = np.clip((q - self._q) / dt, -self.max_velocity, self.max_velocity)
            q = self._q + v * dt
            clipped = np.clip(q, self.lower, self.upper)
            v = np.where(clipped != q, 0.0, v)
            self._q, self._v = clipped, v
