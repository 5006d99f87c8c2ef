"""Named moves (`Move_01: {BaseFrameIdTF, ToolFrameIdTF, Goal}`) and goals given in any pair of frames,
brought to the group's base and end link by composing transforms (A_T_C = A_T_B * B_T_C)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..locations.transforms import TransformProvider
from ..model.errors import InvalidPoseError, ManipulationError, RobotModelError, TransformError
from ..model.geometry import normalized_quaternion, pose_to_matrix
from ..robot.move_group import MoveGroup
from .heuristic import Target


@dataclass(frozen=True)
class MoveSpec:
    """The pose `goal` [x, y, z, qx, qy, qz, qw] of frame `tool_frame` in frame `base_frame`."""

    base_frame: str
    tool_frame: str
    goal: tuple[float, ...]

    def matrix(self) -> np.ndarray:
        """base_frame <- tool_frame at the goal; raises InvalidPoseError for a bad goal."""
        values = np.asarray(self.goal, dtype=float)
        if values.shape != (7,) or not np.all(np.isfinite(values)):
            raise InvalidPoseError(f"a goal is 7 finite numbers [x, y, z, qx, qy, qz, qw], got {list(self.goal)}")
        return pose_to_matrix(values[:3], normalized_quaternion(values[3:]))


def move_from_dict(data: object, where: str) -> MoveSpec:
    """A named move from its YAML mapping; raises ValueError naming what is wrong."""
    if not isinstance(data, Mapping):
        raise ValueError(f"{where}: a move is a mapping {{BaseFrameIdTF, ToolFrameIdTF, Goal}}, got {data!r}")
    unknown = sorted(set(data) - {"BaseFrameIdTF", "ToolFrameIdTF", "Goal"})
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown} (known: BaseFrameIdTF, ToolFrameIdTF, Goal)")
    for key in ("BaseFrameIdTF", "ToolFrameIdTF", "Goal"):
        if key not in data:
            raise ValueError(f"{where}: missing {key}")
    for key in ("BaseFrameIdTF", "ToolFrameIdTF"):
        if not isinstance(data[key], str) or not data[key].strip("/"):
            raise ValueError(f"{where}.{key}: a frame name, got {data[key]!r}")
    goal = data["Goal"]
    if not isinstance(goal, list) or len(goal) != 7 or not all(isinstance(v, (int, float)) for v in goal):
        raise ValueError(f"{where}.Goal: 7 numbers [x, y, z, qx, qy, qz, qw], got {goal!r}")
    spec = MoveSpec(data["BaseFrameIdTF"].lstrip("/"), data["ToolFrameIdTF"].lstrip("/"), tuple(float(v) for v in goal))
    try:
        spec.matrix()
    except InvalidPoseError as exc:
        raise ValueError(f"{where}.Goal: {exc}") from None
    return spec


def resolve(spec: MoveSpec, group: MoveGroup, frames: TransformProvider, name: str = "") -> Target:
    """The group's end-link pose in its base frame for `spec`: base_T_end = base_T_B * B_T_C * C_T_end,
    base_T_B from the robot model when B is rigid on the base, else from TF; C must be rigid on the
    end link (a tool frame moves with the tool)."""
    goal = spec.matrix()
    end = group.chain.tip
    base_from_b = _base_from(spec.base_frame, group, frames)
    try:
        c_from_end = group.model.rigid_transform(spec.tool_frame, end)
    except (RobotModelError, ManipulationError) as exc:
        raise TransformError(
            f"tool frame {spec.tool_frame!r} is not a frame rigidly attached to the group's end link {end!r}: {exc}"
        ) from None
    return Target(base_from_b @ goal @ c_from_end, name)


def _base_from(frame: str, group: MoveGroup, frames: TransformProvider) -> np.ndarray:
    try:
        return group.frame_transform(frame)
    except ManipulationError:  # not on the robot model, or not rigid on the base: TF knows
        try:
            return frames.transform(group.config.base_link, frame)
        except TransformError as exc:
            raise TransformError(f"goal frame {frame!r} is unknown: {exc}") from None
