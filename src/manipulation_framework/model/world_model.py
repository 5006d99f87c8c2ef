"""The first paper's world model (section II-A): locations, grasps, objects, boxes, slots."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from .errors import InvalidPoseError, InvalidRequestError
from .geometry import Pose
from .names import check_name, shown
from .shapes import span_along


class Phase(StrEnum):
    """Which pose of a location a motion goes to."""

    APPROACH = "approach"
    POSE = "pose"
    LEAVE = "leave"

    @classmethod
    def parse(cls, text: Phase | str, default: Phase | None = None) -> Phase:
        """The phase named by `text`, in any case ('' is `default` when given); raises InvalidRequestError."""
        if isinstance(text, Phase):
            return text
        if isinstance(text, str) and not text.strip() and default is not None:
            return default
        try:
            return cls(str(text).strip().lower())
        except ValueError:
            valid = ", ".join(p.value for p in cls)
            raise InvalidRequestError(f"unknown phase {shown(text)} (valid: {valid})") from None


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
        check_name(self.name, "location name")
        try:
            pose = self.pose.matrix()
            return {
                Phase.APPROACH: pose @ self.approach.matrix(),
                Phase.POSE: pose,
                Phase.LEAVE: pose @ self.leave.matrix(),
            }
        except InvalidPoseError as exc:
            raise InvalidPoseError(f"location {shown(self.name)}: {exc}") from None


@dataclass(frozen=True)
class Grasp:
    """A grasping location and the tool that grasps there."""

    tool_name: str
    location: Location


@dataclass(frozen=True)
class WorldObject:
    """An object to manipulate (the paper's Object), grasped at any of its grasps (their locations
    are relative to the object) and shaped by `shapes` (geometry and pose in the object's frame)."""

    name: str
    type: str
    grasps: tuple[Grasp, ...] = ()
    shapes: tuple = ()  # ((Geometry, 4x4), ...)

    def width(self, grasp: Grasp, closing_axis=(1.0, 0.0, 0.0)) -> float:
        """Its width between the fingers at `grasp`, for fingers closing along `closing_axis` of the tool frame (m)."""
        return span_along(self.shapes, grasp.location.pose.matrix()[:3, :3] @ np.asarray(closing_axis, dtype=float))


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
    support: str = ""  # the link or scene object objects are released onto (contact allowed while placing)


@dataclass(frozen=True)
class SlotsGroup:
    """Slots that are used interchangeably."""

    name: str
    slots: tuple[Slot, ...] = ()
