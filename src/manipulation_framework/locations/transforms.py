"""Where a location's frame is: a transform provider (robot links here, TF at the ROS edge)."""

from __future__ import annotations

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
    """Frames of the robot's links (fixtures and tools included) at the scene's robot state."""

    def __init__(self, scene: PlanningScene) -> None:
        self.scene = scene

    def transform(self, target: str, source: str) -> np.ndarray:
        """target <- source through the planning frame; unknown frames raise TransformError."""
        try:
            return np.linalg.inv(self.scene.frame_pose(target)) @ self.scene.frame_pose(source)
        except UnknownLinkError as exc:
            raise TransformError(f"unknown frame: {exc}") from None
