"""The world model's state (first paper, II-A): boxes with their objects, slots groups with their slots
and what they hold, the object the gripper holds, a retreat an action left, and where departed objects
went; immutable, with its invariants (`check`): every object in exactly one place."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..model.codes import Code
from ..model.errors import CodedError
from ..model.names import shown
from ..model.world_model import Location, Slot, WorldObject

_EMPTY: Mapping = MappingProxyType({})


@dataclass(frozen=True)
class ObjectState:
    """An object and where it is: in `box`, in `slot`, or `held` (exactly one)."""

    object: WorldObject
    pose: np.ndarray  # world -> object (held: where the gripper took it)
    box: str = ""
    slot: str = ""
    held: bool = False
    grip: np.ndarray | None = None  # held: gripper link -> object, as attached (kept for a restart)
    opening: float | None = None  # held: the gripper's opening (m) when it closed on it
    gripper: str = ""  # held: the gripper's link holding it ('' : the one gripper of a one-arm world)

    @property
    def place(self) -> str:
        """Where it is, for people."""
        return f"box {self.box!r}" if self.box else f"slot {self.slot!r}" if self.slot else "the gripper"


@dataclass(frozen=True)
class BoxState:
    """A container objects are picked from, at a location, with optional shapes (its walls)."""

    name: str
    location: Location
    shapes: tuple = ()
    support: str = ""  # the link or scene object its objects rest on (contact allowed while picking)


@dataclass(frozen=True)
class SlotState:
    """A slot, its group, the objects in it now, and how many were placed in all."""

    slot: Slot
    group: str
    objects: tuple[str, ...] = ()
    placed: int = 0

    @property
    def free(self) -> bool:
        """True while it can take one more object (size < 0: infinite)."""
        return self.slot.size < 0 or len(self.objects) < self.slot.size


@dataclass(frozen=True)
class Retreat:
    """The arm was left in contact at a location (a grasp, or a slot: an action stopped inside its
    straight lines): the next action first leaves along the location's leave line, its IK `solution`,
    with the contacts of `allowed` allowed until it is out."""

    location: str
    solution: int
    allowed: tuple[tuple[str, str], ...] = ()
    gripper: str = ""  # the arm's gripper link ('' : the one arm of a one-arm world)


#: objects that left the world model whose last place is remembered (for "where is it?")
DEPARTED = 256


@dataclass(frozen=True)
class WorldState:
    """One consistent view of the world model."""

    boxes: Mapping[str, BoxState] = field(default_factory=lambda: _EMPTY)
    objects: Mapping[str, ObjectState] = field(default_factory=lambda: _EMPTY)
    slots: Mapping[str, SlotState] = field(default_factory=lambda: _EMPTY)
    groups: Mapping[str, tuple[str, ...]] = field(default_factory=lambda: _EMPTY)
    version: int = 0
    retreats: Mapping[str, Retreat] = field(default_factory=lambda: _EMPTY)  # by gripper ('' : the one arm's)
    departed: Mapping[str, str] = field(default_factory=lambda: _EMPTY)  # object -> where it was last

    @property
    def retreat(self) -> Retreat | None:
        """The one retreat left (of any arm), if any: what a one-arm world has."""
        return next(iter(self.retreats.values()), None)

    def held(self, gripper: str | None = None) -> ObjectState | None:
        """The object a gripper holds (None: any gripper), if any; an object held by '' (a one-arm world's
        gripper) is held by every gripper's name."""
        return next(
            (o for o in self.objects.values() if o.held and (gripper is None or o.gripper in ("", gripper))), None
        )

    def retreat_of(self, gripper: str) -> Retreat | None:
        """The retreat an arm was left with, if any ('' : a one-arm world's, which is every gripper's)."""
        return self.retreats.get(gripper) or self.retreats.get("")

    def in_box(self, box: str) -> list[ObjectState]:
        """The objects in a box, by name."""
        return [o for _, o in sorted(self.objects.items()) if o.box == box]

    def pickable(self, o: ObjectState) -> bool:
        """Is the object where a pick can take it: in a box, or alone in a single slot (its pose known)?"""
        return bool(o.box) or (bool(o.slot) and self.slots[o.slot].slot.size == 1)

    def where(self, name: str) -> str:
        """Where an object is, or, when it left the world model, where it was last (for messages)."""
        if name in self.objects:
            return self.objects[name].place
        last = self.departed.get(name)
        return f"not in the world model: {last}" if last else "not in the world model and never was"


def check(s: WorldState) -> None:
    """The invariants: every object in exactly one place that exists; a slot's objects are in it."""
    by_gripper: dict[str, list[str]] = {}
    for o in s.objects.values():
        if o.held:
            by_gripper.setdefault(o.gripper, []).append(o.object.name)
    for gripper, held in by_gripper.items():
        if len(held) > 1 or ("" in by_gripper and len(by_gripper) > 1):
            which = f"gripper {gripper!r}" if gripper else "the gripper"
            raise CodedError(Code.ALREADY_HOLDING, f"{which} would hold {sorted(held + by_gripper.get('', []))}")
    for name, o in s.objects.items():
        places = int(bool(o.box)) + int(bool(o.slot)) + int(o.held)
        if places != 1:
            raise CodedError(Code.FAILURE, f"object {shown(name)} would be in {places} places")
        if o.box and o.box not in s.boxes:
            raise CodedError(Code.UNKNOWN_BOX, f"object {shown(name)} is in box {shown(o.box)}, which does not exist")
        if o.slot and (o.slot not in s.slots or name not in s.slots[o.slot].objects):
            raise CodedError(
                Code.UNKNOWN_SLOT, f"object {shown(name)} is in slot {shown(o.slot)}, which does not list it"
            )
    for slot in s.slots.values():
        if slot.slot.size > 0 and len(slot.objects) > slot.slot.size:
            raise CodedError(Code.FULL, f"slot {shown(slot.slot.name)} would hold more than {slot.slot.size}")
