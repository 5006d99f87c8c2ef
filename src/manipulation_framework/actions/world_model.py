"""The Action Manager's world model (first paper, II-A): its changes, over the states of `world_state`
(boxes with their objects, slots groups with their slots and what they hold, the held object).

Every object is in exactly one place: a box, a slot, or the gripper. Each change builds a new
immutable WorldState under a lock, checked before it replaces the old one (a refused change
changes nothing), and is handed to `on_change` (which persists it and updates the planning
scene); a failing `on_change` leaves the old state in place.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable, Mapping
from dataclasses import replace
from types import MappingProxyType

import numpy as np

from ..model.codes import Code
from ..model.errors import CodedError
from ..model.names import check_name, check_names, listed, shown
from ..model.world_model import Slot, WorldObject
from .world_state import DEPARTED, BoxState, ObjectState, Retreat, SlotState, WorldState, check


def _departed(s: WorldState, gone: Mapping[str, str]) -> Mapping[str, str]:
    """s.departed with `gone` (object -> where it was last) added, the oldest dropped past DEPARTED."""
    merged = {k: v for k, v in s.departed.items() if k not in gone}
    merged.update(gone)
    return MappingProxyType(dict(list(merged.items())[-DEPARTED:]))


class WorldModel:
    """Boxes, objects, slots groups and the held object; thread-safe, all-or-nothing updates."""

    def __init__(
        self, state: WorldState | None = None, on_change: Callable[[WorldState, WorldState], None] | None = None
    ):
        self._state = state or WorldState()
        self._on_change = on_change
        self._lock = threading.RLock()

    def snapshot(self) -> WorldState:
        """The current state (immutable)."""
        return self._state

    def _commit(self, change: Callable[[WorldState], WorldState]) -> WorldState:
        with self._lock:
            old = self._state
            new = change(old)
            new = replace(new, version=old.version + 1)
            check(new)
            if self._on_change is not None:
                self._on_change(old, new)  # may raise: then nothing changed
            self._state = new
            return new

    # ---- boxes and objects ----------------------------------------------------------------
    def add_boxes(self, boxes: Iterable[BoxState]) -> WorldState:
        """Adds boxes (names new and unique)."""
        boxes = list(boxes)
        if not boxes:
            raise CodedError(Code.INVALID_REQUEST, "no boxes given: nothing added")
        check_names([b.name for b in boxes], "box name")

        def change(s: WorldState) -> WorldState:
            taken = [b.name for b in boxes if b.name in s.boxes]
            if taken:
                raise CodedError(Code.DUPLICATE_NAME, f"box {shown(taken[0])} already exists: nothing added")
            return replace(s, boxes=MappingProxyType({**s.boxes, **{b.name: b for b in boxes}}))

        return self._commit(change)

    def remove_boxes(self, names: Iterable[str]) -> WorldState:
        """Removes empty boxes (a box that holds objects is refused: remove or reset them first)."""
        names = check_names(list(names), "box name")

        def change(s: WorldState) -> WorldState:
            for name in names:
                self._box(s, name)
                inside = s.in_box(name)
                if inside:
                    raise CodedError(
                        Code.BOX_NOT_EMPTY,
                        f"box {shown(name)} holds {listed(o.object.name for o in inside)}: remove them first",
                    )
            return replace(s, boxes=MappingProxyType({k: v for k, v in s.boxes.items() if k not in names}))

        return self._commit(change)

    def add_objects(self, box: str, objects: Iterable[tuple[WorldObject, np.ndarray]]) -> WorldState:
        """Puts new objects (each with its world pose) into `box`."""
        objects = list(objects)
        if not objects:
            raise CodedError(Code.INVALID_REQUEST, "no objects given: nothing added")
        check_names([o.name for o, _ in objects], "object name")
        for obj, _ in objects:
            check_name(obj.type, f"object {shown(obj.name)} type")
            if not obj.shapes:
                raise CodedError(Code.INVALID_OBJECT, f"object {shown(obj.name)} has no shapes: nothing added")
            if not obj.grasps:
                raise CodedError(
                    Code.INVALID_OBJECT,
                    f"object {shown(obj.name)} has no grasps (its own or its type's): it could never be picked; "
                    "nothing added",
                )

        def change(s: WorldState) -> WorldState:
            self._box(s, box)
            taken = [o.name for o, _ in objects if o.name in s.objects]
            if taken:
                raise CodedError(Code.DUPLICATE_NAME, f"object {shown(taken[0])} already exists: nothing added")
            added = {o.name: ObjectState(o, _pose(p, o.name), box=box) for o, p in objects}
            departed = MappingProxyType({k: v for k, v in s.departed.items() if k not in added})
            return replace(s, objects=MappingProxyType({**s.objects, **added}), departed=departed)

        return self._commit(change)

    def remove_objects(self, names: Iterable[str]) -> WorldState:
        """Removes objects from the world (from their box or slot; a held one is refused)."""
        names = check_names(list(names), "object name")

        def change(s: WorldState) -> WorldState:
            slots = dict(s.slots)
            for name in names:
                state = self._object(s, name)
                if state.held:
                    raise CodedError(Code.OBJECT_ATTACHED, f"object {shown(name)} is in the gripper: place it first")
                if state.slot:
                    slot = slots[state.slot]
                    slots[state.slot] = replace(slot, objects=tuple(o for o in slot.objects if o != name))
            objects = {k: v for k, v in s.objects.items() if k not in names}
            gone = {n: f"removed by remove_objects from {s.objects[n].place}" for n in names}
            return replace(
                s, objects=MappingProxyType(objects), slots=MappingProxyType(slots), departed=_departed(s, gone)
            )

        return self._commit(change)

    def reset_boxes(self) -> WorldState:
        """Empties every box (their objects leave the world); the held object and slots stay."""

        def change(s: WorldState) -> WorldState:
            gone = {k: f"removed by reset_boxes from {v.place}" for k, v in s.objects.items() if v.box}
            objects = {k: v for k, v in s.objects.items() if not v.box}
            return replace(s, objects=MappingProxyType(objects), departed=_departed(s, gone))

        return self._commit(change)

    # ---- slots ----------------------------------------------------------------------------
    def add_slots_groups(self, groups: Mapping[str, Iterable[Slot]]) -> WorldState:
        """Adds groups of slots (group and slot names new and unique)."""
        groups = {g: list(slots) for g, slots in groups.items()}
        if not groups:
            raise CodedError(Code.INVALID_REQUEST, "no slots groups given: nothing added")
        check_names(list(groups), "slots group name")
        check_names([slot.name for slots in groups.values() for slot in slots], "slot name")

        def change(s: WorldState) -> WorldState:
            taken = [g for g in groups if g in s.groups]
            if taken:
                raise CodedError(Code.DUPLICATE_NAME, f"slots group {shown(taken[0])} already exists: nothing added")
            return self._with_slots(s, groups)

        return self._commit(change)

    def add_slots(self, group: str, slots: Iterable[Slot]) -> WorldState:
        """Adds slots to an existing group."""
        slots = list(slots)
        if not slots:
            raise CodedError(Code.INVALID_REQUEST, "no slots given: nothing added")
        check_names([slot.name for slot in slots], "slot name")

        def change(s: WorldState) -> WorldState:
            self._group(s, group)
            return self._with_slots(s, {group: slots})

        return self._commit(change)

    def _with_slots(self, s: WorldState, groups: Mapping[str, list[Slot]]) -> WorldState:
        taken = [slot.name for slots in groups.values() for slot in slots if slot.name in s.slots]
        if taken:
            raise CodedError(Code.DUPLICATE_NAME, f"slot {shown(taken[0])} already exists: nothing added")
        new_slots = dict(s.slots)
        new_groups = dict(s.groups)
        for group, slots in groups.items():
            for slot in slots:
                if not isinstance(slot.size, int) or slot.size == 0:
                    raise CodedError(
                        Code.INVALID_REQUEST, f"slot {shown(slot.name)}: size must be < 0 (infinite), 1 or more"
                    )
                new_slots[slot.name] = SlotState(slot, group)
            new_groups[group] = (*new_groups.get(group, ()), *(slot.name for slot in slots))
        return replace(s, slots=MappingProxyType(new_slots), groups=MappingProxyType(new_groups))

    def remove_slots_groups(self, names: Iterable[str]) -> WorldState:
        """Removes groups and their slots (objects in them leave the world)."""
        names = check_names(list(names), "slots group name")

        def change(s: WorldState) -> WorldState:
            for name in names:
                self._group(s, name)
            gone = {slot for g in names for slot in s.groups[g]}
            objects = {k: v for k, v in s.objects.items() if v.slot not in gone}
            return replace(
                s,
                groups=MappingProxyType({k: v for k, v in s.groups.items() if k not in names}),
                slots=MappingProxyType({k: v for k, v in s.slots.items() if k not in gone}),
                objects=MappingProxyType(objects),
            )

        return self._commit(change)

    def remove_slots(self, names: Iterable[str]) -> WorldState:
        """Removes slots (objects in them leave the world)."""
        names = check_names(list(names), "slot name")

        def change(s: WorldState) -> WorldState:
            for name in names:
                self._slot(s, name)
            groups = {g: tuple(x for x in slots if x not in names) for g, slots in s.groups.items()}
            objects = {k: v for k, v in s.objects.items() if v.slot not in names}
            slots = {k: v for k, v in s.slots.items() if k not in names}
            return replace(
                s, groups=MappingProxyType(groups), slots=MappingProxyType(slots), objects=MappingProxyType(objects)
            )

        return self._commit(change)

    def reset_slots(self) -> WorldState:
        """Empties every slot (their objects leave the world) and zeroes their counts."""

        def change(s: WorldState) -> WorldState:
            slots = {k: replace(v, objects=(), placed=0) for k, v in s.slots.items()}
            objects = {k: v for k, v in s.objects.items() if not v.slot}
            gone = {k: f"removed by reset_slots from {v.place}" for k, v in s.objects.items() if v.slot}
            return replace(
                s, slots=MappingProxyType(slots), objects=MappingProxyType(objects), departed=_departed(s, gone)
            )

        return self._commit(change)

    def remove_object_from_slot(self, name: str) -> WorldState:
        """An object taken out of its slot (by an operator): it leaves the world, the slot has room."""
        return self.remove_objects_from_slots([name])

    def remove_objects_from_slots(self, names: Iterable[str]) -> WorldState:
        """Objects taken out of their slots (by an operator): all or none; the slots have room again."""
        names = check_names(list(names), "object name")
        if not names:
            raise CodedError(Code.INVALID_REQUEST, "no object names given: nothing removed")

        def change(s: WorldState) -> WorldState:
            slots = dict(s.slots)
            for name in names:
                state = self._object(s, name)
                if not state.slot:
                    raise CodedError(
                        Code.UNKNOWN_SLOT, f"object {shown(name)} is not in a slot (it is in {state.place})"
                    )
                slot = slots[state.slot]
                slots[state.slot] = replace(slot, objects=tuple(o for o in slot.objects if o != name))
            objects = {k: v for k, v in s.objects.items() if k not in names}
            gone = {n: f"taken out of {s.objects[n].place} by remove_object_from_slot" for n in names}
            return replace(
                s, slots=MappingProxyType(slots), objects=MappingProxyType(objects), departed=_departed(s, gone)
            )

        return self._commit(change)

    def reset(self, state: WorldState) -> WorldState:
        """The whole world model replaced by `state` (the configured initial world, for example)."""
        return self._commit(lambda s: state)

    # ---- what actions do ------------------------------------------------------------------
    def take(self, name: str, opening: float | None = None, gripper: str = "") -> WorldState:
        """A gripper (its link; '' : a one-arm world's) took `name` out of its box or single slot (closed at
        `opening` m on it)."""

        def change(s: WorldState) -> WorldState:
            state = self._object(s, name)
            held = s.held(gripper)
            if held is not None:
                raise CodedError(Code.ALREADY_HOLDING, f"the gripper already holds {shown(held.object.name)}")
            if not s.pickable(state):
                raise CodedError(Code.NO_OBJECTS_FOUND, f"object {shown(name)} cannot be taken from {state.place}")
            slots = dict(s.slots)
            if state.slot:
                slot = slots[state.slot]
                slots[state.slot] = replace(slot, objects=tuple(o for o in slot.objects if o != name))
            taken = replace(state, box="", slot="", held=True, grip=None, opening=opening, gripper=gripper)
            return replace(s, objects=MappingProxyType({**s.objects, name: taken}), slots=MappingProxyType(slots))

        return self._commit(change)

    def reconcile(
        self, held: str, grip: np.ndarray | None = None, opening: float | None = None, gripper: str = ""
    ) -> WorldState:
        """What a gripper really holds, as an operator says (after a disagreement with the cell): `held`
        ('' : nothing) held at `grip` (gripper link -> object) closed at `opening`; an object the world
        model had in that gripper and that is not `held` leaves it. The arm's retreat goes too."""

        def change(s: WorldState) -> WorldState:
            was = s.held(gripper)
            objects, gone = dict(s.objects), {}
            if was is not None and was.object.name != held:
                del objects[was.object.name]
                gone[was.object.name] = "in the gripper, until reconcile_world_model said it no longer was"
            slots = dict(s.slots)
            if held and (was is None or was.object.name != held):
                state = self._object(s, held)
                if state.slot:
                    slot = slots[state.slot]
                    slots[state.slot] = replace(slot, objects=tuple(o for o in slot.objects if o != held))
                at = None if grip is None else _pose(grip, held)
                objects[held] = replace(state, box="", slot="", held=True, grip=at, opening=opening, gripper=gripper)
            elif held:
                objects[held] = replace(objects[held], opening=opening)
            return replace(
                s,
                objects=MappingProxyType(objects),
                slots=MappingProxyType(slots),
                departed=_departed(s, gone),
                retreats=MappingProxyType({k: v for k, v in s.retreats.items() if k not in ("", gripper)}),
            )

        return self._commit(change)

    def set_retreat(self, retreat: Retreat | None, gripper: str = "") -> WorldState:
        """The arm of `gripper` is in contact at a location from now on (None: it is free again)."""
        if retreat is not None:
            gripper = retreat.gripper
        if self._state.retreats.get(gripper) == retreat:
            return self._state
        others = {k: v for k, v in self._state.retreats.items() if k != gripper}
        retreats = others if retreat is None else {**others, gripper: retreat}
        return self._commit(lambda s: replace(s, retreats=MappingProxyType(retreats)))

    def put(self, name: str, slot: str, pose: np.ndarray) -> WorldState:
        """The held object `name` was released into `slot` at `pose` (an infinite slot lets it go)."""

        def change(s: WorldState) -> WorldState:
            state = self._object(s, name)
            if not state.held:
                raise CodedError(Code.NOTHING_HELD, f"object {shown(name)} is not in the gripper")
            target = self._slot(s, slot)
            if not target.free:
                raise CodedError(Code.FULL, f"slot {shown(slot)} is full ({target.slot.size})")
            departed = s.departed
            if target.slot.size < 0:  # a conveyor: the object leaves the world, the count goes on
                objects = {k: v for k, v in s.objects.items() if k != name}
                slots = {**s.slots, slot: replace(target, placed=target.placed + 1)}
                departed = _departed(s, {name: f"placed on slot {slot!r} (infinite: carried away)"})
            else:
                released = replace(
                    state, held=False, slot=slot, pose=_pose(pose, name), grip=None, opening=None, gripper=""
                )
                objects = {**s.objects, name: released}
                slots = {**s.slots, slot: replace(target, objects=(*target.objects, name), placed=target.placed + 1)}
            return replace(s, objects=MappingProxyType(objects), slots=MappingProxyType(slots), departed=departed)

        return self._commit(change)

    def give_back(self, name: str, box: str, pose: np.ndarray) -> WorldState:
        """The held object went back into a box (a pick undone)."""

        def change(s: WorldState) -> WorldState:
            state = self._object(s, name)
            self._box(s, box)
            if not state.held:
                raise CodedError(Code.NOTHING_HELD, f"object {shown(name)} is not in the gripper")
            return replace(
                s,
                objects=MappingProxyType(
                    {
                        **s.objects,
                        name: replace(state, held=False, box=box, pose=_pose(pose, name), grip=None, gripper=""),
                    }
                ),
            )

        return self._commit(change)

    # ---- lookups ------------------------------------------------------------------------------
    @staticmethod
    def _box(s: WorldState, name: str) -> BoxState:
        if name not in s.boxes:
            check_name(name, "box name")
            raise CodedError(Code.UNKNOWN_BOX, f"unknown box {shown(name)} (boxes: {listed(sorted(s.boxes))})")
        return s.boxes[name]

    @staticmethod
    def _object(s: WorldState, name: str) -> ObjectState:
        if name not in s.objects:
            check_name(name, "object name")
            raise CodedError(
                Code.INVALID_OBJECT_NAME,
                f"unknown object {shown(name)}: {s.where(name)} (objects: {listed(sorted(s.objects))})",
            )
        return s.objects[name]

    @staticmethod
    def _group(s: WorldState, name: str) -> tuple[str, ...]:
        if name not in s.groups:
            check_name(name, "slots group name")
            raise CodedError(
                Code.UNKNOWN_SLOT, f"unknown slots group {shown(name)} (groups: {listed(sorted(s.groups))})"
            )
        return s.groups[name]

    @staticmethod
    def _slot(s: WorldState, name: str) -> SlotState:
        if name not in s.slots:
            check_name(name, "slot name")
            raise CodedError(Code.UNKNOWN_SLOT, f"unknown slot {shown(name)} (slots: {listed(sorted(s.slots))})")
        return s.slots[name]


def _pose(pose: np.ndarray, name: str) -> np.ndarray:
    m = np.asarray(pose, dtype=float)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise CodedError(Code.INVALID_GOAL_CONSTRAINTS, f"object {shown(name)}: pose must be a finite 4x4 transform")
    m = m.copy()
    m.setflags(write=False)
    return m
