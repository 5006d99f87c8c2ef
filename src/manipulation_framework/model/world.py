"""The first paper's world model (section II-A): locations, grasps, objects, boxes, slots."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from .errors import InvalidNameError, InvalidPoseError
from .geometry import Pose


class Phase(StrEnum):
    """Which pose of a location a motion goes to."""

    APPROACH = "approach"
    POSE = "pose"
    LEAVE = "leave"


@dataclass(frozen=True)
class Location:
    """A named pose in `frame`, with approach and leave poses relative to it."""

    name: str
    frame: str
    pose: Pose
    approach: Pose = field(default_factory=Pose)
    leave: Pose = field(default_factory=Pose)

    def matrices(self) -> dict[Phase, np.ndarray]:
        """frame -> pose, approach and leave (validated: NaN and zero quaternions are rejected)."""
        if not self.name or not self.name.strip():
            raise InvalidNameError("a location needs a non-empty name")
        try:
            pose = self.pose.matrix()
            return {
                Phase.APPROACH: pose @ self.approach.matrix(),
                Phase.POSE: pose,
                Phase.LEAVE: pose @ self.leave.matrix(),
            }
        except InvalidPoseError as exc:
            raise InvalidPoseError(f"location {self.name!r}: {exc}") from None


@dataclass(frozen=True)
class Grasp:
    """A grasping location and the tool that grasps there."""

    tool_name: str
    location: Location


@dataclass(frozen=True)
class WorldObject:
    """An object to manipulate (the paper's Object), grasped at any of its grasps."""

    name: str
    type: str
    grasps: tuple[Grasp, ...] = ()


@dataclass(frozen=True)
class Box:
    """A container objects are picked from."""

    name: str
    location: Location
    objects: tuple[WorldObject, ...] = ()


@dataclass(frozen=True)
class Slot:
    """A place objects are released at; size < 0 infinite, 1 single, > 1 that many."""

    name: str
    size: int
    location: Location


@dataclass(frozen=True)
class SlotsGroup:
    """Slots that are used interchangeably."""

    name: str
    slots: tuple[Slot, ...] = ()
