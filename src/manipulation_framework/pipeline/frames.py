"""Frames without TF: the robot's links at the scene's robot state, and fixed frames (a mounted
camera) given by their parent and pose. For SimStack-style runs and tests; the ROS edge uses tf2."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..model.errors import TransformError
from ..scene.planning_scene import PlanningScene


class SceneFrames:
    """A FrameSource over a planning scene's robot and some fixed frames {name: (parent, parent_T_name)}."""

    def __init__(self, scene: PlanningScene, fixed: Mapping[str, tuple[str, np.ndarray]] | None = None) -> None:
        self.scene = scene
        self.fixed = dict(fixed or {})

    def _from_root(self, frame: str, depth: int = 0) -> np.ndarray:
        frame = frame.lstrip("/")
        if frame in self.fixed and depth < 16:
            parent, matrix = self.fixed[frame]
            return self._from_root(parent, depth + 1) @ matrix
        try:
            return self.scene.frame_pose(frame)
        except Exception:
            raise TransformError(f"frame {frame!r} is neither a robot link nor a known fixed frame") from None

    def transform(self, target: str, source: str) -> np.ndarray:
        """target <- source."""
        return np.linalg.inv(self._from_root(target)) @ self._from_root(source)
