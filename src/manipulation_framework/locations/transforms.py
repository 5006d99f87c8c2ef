"""Where a location's frame is: a transform provider (robot links here, TF at the ROS edge)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol

import numpy as np

from ..model.errors import TransformError, UnknownLinkError
from ..scene.planning_scene import PlanningScene


class TransformProvider(Protocol):
    """Gives target <- source transforms; raises TransformError when it cannot."""

    def transform(self, target: str, source: str) -> np.ndarray:
        """The 4x4 transform taking `source` coordinates to `target` coordinates."""
        ...


class SceneFrames:
    """Frames of the robot's links (fixtures and tools included) at the scene's robot state, and
    fixed frames given by their parent and pose ({name: (parent, parent_T_name)}: a mounted camera)."""

    def __init__(self, scene: PlanningScene, fixed: Mapping[str, tuple[str, np.ndarray]] | None = None) -> None:
        self.scene = scene
        self.fixed = dict(fixed or {})

    def _from_root(self, frame: str) -> np.ndarray:
        chain = np.eye(4)
        seen = set()
        frame = frame.lstrip("/")
        while frame in self.fixed and frame not in seen:  # a loop of fixed frames ends at the link check
            seen.add(frame)
            parent, matrix = self.fixed[frame]
            chain = matrix @ chain
            frame = parent.lstrip("/")
        return self.scene.frame_pose(frame) @ chain

    def transform(self, target: str, source: str) -> np.ndarray:
        """target <- source through the planning frame; unknown frames raise TransformError."""
        try:
            return np.linalg.inv(self._from_root(target)) @ self._from_root(source)
        except UnknownLinkError as exc:
            raise TransformError(f"unknown frame: {exc}") from None
