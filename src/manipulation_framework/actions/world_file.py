"""The world model as YAML: the mission's initial world and the server's persisted state (same form).

boxes:        [{name, location: {frame, pose, approach, leave}, shapes: [...], support: <link or object>}]
types:        {<type>: {shapes: [...], grasps: [...]}}     # defaults for the objects of a type
objects:      [{name, type, box | slot | held: true, pose: [x, y, z, qx, qy, qz, qw] (world),
                grip: [7] (held: gripper link -> object, written by the server),
                opening: m (held: the gripper's opening when it closed on it, written by the server),
                gripper: <link> (held: the gripper holding it, when the cell has several),
                shapes: [{box: [x, y, z] | cylinder: [r, l] | sphere: r, pose: [7]}],   # object frame
                grasps: [{tool, pose: [7], approach: [7], leave: [7]}]}]               # object frame
slots_groups: [{name, slots: [{name, size, location: {frame, pose, approach, leave}, support}]}]
placed:       {<slot>: <count>}                            # written by the server
retreats:     [{location, solution, allowed: [[a, b], ...], gripper}]  # written by the server: an arm left in contact
departed:     {<object>: <where it was last>}              # written by the server
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import yaml

from ..model.codes import Code
from ..model.errors import ConfigError, ManipulationError
from ..model.geometry import Pose, matrix_to_pose
from ..model.shapes import Box, Cylinder, Geometry, Sphere
from ..model.world_model import Grasp, Location, Slot, WorldObject
from ..model.yaml_file import read_yaml
from .world_state import BoxState, ObjectState, Retreat, SlotState, WorldState, check

IDENTITY = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]


def _list(values: Any, where: str) -> list:
    if values is None:
        return []
    if not isinstance(values, list):
        raise ConfigError(f"{where}: a list is expected, got {type(values).__name__}")
    return values


def _pose(values: Any, where: str, code: Code = Code.INVALID_GOAL_CONSTRAINTS) -> Pose:
    try:
        pose = Pose.from_list([float(v) for v in values])
        pose.matrix()
        return pose
    except (TypeError, ValueError, ManipulationError) as exc:
        raise ConfigError(f"{where}: {exc}", code=code) from None


def _location(data: Any, name: str, where: str) -> Location:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: a location is a mapping {{frame, pose, approach, leave}}")
    unknown = set(data) - {"frame", "pose", "approach", "leave"}
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}")
    return Location(
        name,
        str(data.get("frame", "world")),
        _pose(data.get("pose", IDENTITY), f"{where}.pose"),
        _pose(data.get("approach", IDENTITY), f"{where}.approach"),
        _pose(data.get("leave", IDENTITY), f"{where}.leave"),
    )


def _shapes(data: Any, where: str) -> tuple[tuple[Geometry, np.ndarray], ...]:
    out = []
    for i, entry in enumerate(_list(data, where)):
        at = f"{where}[{i}]"
        if not isinstance(entry, Mapping):
            raise ConfigError(f"{at}: a shape is a mapping", code=Code.INVALID_OBJECT)
        kinds = [k for k in ("box", "cylinder", "sphere") if k in entry]
        if len(kinds) != 1 or set(entry) - {"box", "cylinder", "sphere", "pose"}:
            raise ConfigError(f"{at}: one of box, cylinder, sphere, and an optional pose", code=Code.INVALID_OBJECT)
        try:
            if kinds[0] == "box":
                shape: Geometry = Box(tuple(float(v) for v in entry["box"]))
                ok = len(shape.size) == 3 and min(shape.size) > 0
            elif kinds[0] == "cylinder":
                radius, length = (float(v) for v in entry["cylinder"])
                shape, ok = Cylinder(radius, length), radius > 0 and length > 0
            else:
                shape = Sphere(float(entry["sphere"]))
                ok = shape.radius > 0
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{at}: {exc}", code=Code.INVALID_OBJECT) from None
        if not ok:
            raise ConfigError(f"{at}: sizes must be positive", code=Code.INVALID_OBJECT)
        out.append((shape, _pose(entry.get("pose", IDENTITY), f"{at}.pose", Code.INVALID_OBJECT).matrix()))
    return tuple(out)


def _grasps(data: Any, obj: str, where: str) -> tuple[Grasp, ...]:
    out = []
    for i, entry in enumerate(_list(data, where)):
        at = f"{where}[{i}]"
        if not isinstance(entry, Mapping) or "tool" not in entry:
            raise ConfigError(f"{at}: a grasp is a mapping with a tool", code=Code.INVALID_OBJECT)
        unknown = set(entry) - {"tool", "pose", "approach", "leave"}
        if unknown:
            raise ConfigError(f"{at}: unknown key(s) {sorted(unknown)}", code=Code.INVALID_OBJECT)
        location = _location({k: v for k, v in entry.items() if k != "tool"} | {"frame": obj}, f"{obj}/g{i}", at)
        out.append(Grasp(str(entry["tool"]), location))
    return tuple(out)


def boxes_from_list(entries: Any, where: str) -> dict[str, BoxState]:
    """Boxes of their YAML form (names unique); ConfigError names the entry and key."""
    boxes = {}
    for i, entry in enumerate(_list(entries, where)):
        at = f"{where}[{i}]"
        if not isinstance(entry, Mapping) or not entry.get("name"):
            raise ConfigError(f"{at}: a box needs a name")
        name = str(entry["name"])
        if name in boxes:
            raise ConfigError(f"{at}: box {name!r} is declared twice")
        unknown = set(entry) - {"name", "location", "shapes", "support"}
        if unknown:
            raise ConfigError(f"{at}: unknown key(s) {sorted(unknown)}")
        boxes[name] = BoxState(
            name,
            _location(entry.get("location", {}), name, f"{at}.location"),
            _shapes(entry.get("shapes"), f"{at}.shapes"),
            str(entry.get("support") or ""),
        )
    return boxes


def slots_groups_from_list(entries: Any, where: str) -> tuple[dict[str, tuple[str, ...]], dict[str, SlotState]]:
    """Slots groups of their YAML form: the groups' slot names, and the slots (empty)."""
    groups, slots = {}, {}
    for i, entry in enumerate(_list(entries, where)):
        at = f"{where}[{i}]"
        if not isinstance(entry, Mapping) or not entry.get("name"):
            raise ConfigError(f"{at}: a slots group needs a name")
        unknown = set(entry) - {"name", "slots"}
        if unknown:
            raise ConfigError(f"{at}: unknown key(s) {sorted(unknown)}")
        group = str(entry["name"])
        if group in groups:
            raise ConfigError(f"{at}: slots group {group!r} is declared twice")
        names = []
        for slot in slots_from_list(entry.get("slots"), f"{at}.slots"):
            if slot.name in slots:
                raise ConfigError(f"{at}.slots: slot {slot.name!r} is declared twice")
            slots[slot.name] = SlotState(slot, group)
            names.append(slot.name)
        groups[group] = tuple(names)
    return groups, slots


def slots_from_list(entries: Any, where: str) -> list[Slot]:
    """Slots of their YAML form."""
    out: list[Slot] = []
    for k, slot in enumerate(_list(entries, where)):
        at = f"{where}[{k}]"
        if not isinstance(slot, Mapping) or not slot.get("name") or "size" not in slot:
            raise ConfigError(f"{at}: a slot needs a name and a size")
        unknown = set(slot) - {"name", "size", "location", "support"}
        if unknown:
            raise ConfigError(f"{at}: unknown key(s) {sorted(unknown)}")
        name = str(slot["name"])
        try:
            size = int(slot["size"])
        except (TypeError, ValueError):
            raise ConfigError(f"{at}.size: an integer is expected, got {slot['size']!r}") from None
        if size == 0:
            raise ConfigError(f"{at}: size must be < 0 (infinite), 1 or more")
        location = _location(slot.get("location", {}), name, f"{at}.location")
        out.append(Slot(name, size, location, str(slot.get("support") or "")))
    return out


def object_from_dict(entry: Any, types: Mapping, where: str) -> ObjectState:
    """One object of its YAML form (shapes and grasps its own or its type's), in one place."""
    if not isinstance(entry, Mapping) or not entry.get("name") or not entry.get("type"):
        raise ConfigError(f"{where}: an object needs a name and a type")
    unknown = set(entry) - {
        "name",
        "type",
        "box",
        "slot",
        "held",
        "gripper",
        "pose",
        "grip",
        "opening",
        "shapes",
        "grasps",
    }
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}")
    name, kind = str(entry["name"]), str(entry["type"])
    defaults = types.get(kind) or {}
    shapes = _shapes(entry.get("shapes", defaults.get("shapes")), f"{where}.shapes")
    if not shapes:
        raise ConfigError(f"{where}: an object needs shapes (its own, or its type's)", code=Code.INVALID_OBJECT)
    grasps = _grasps(entry.get("grasps", defaults.get("grasps")), name, f"{where}.grasps")
    if not grasps:
        at = f"{where}.grasps" if "grasps" in entry else where
        raise ConfigError(
            f"{at}: object {name!r} has no grasps (its own, or its type {kind!r}'s): it could never be picked",
            code=Code.INVALID_OBJECT,
        )
    box, slot, held = str(entry.get("box", "")), str(entry.get("slot", "")), bool(entry.get("held", False))
    if int(bool(box)) + int(bool(slot)) + int(held) != 1:
        raise ConfigError(f"{where}: an object is in one place: box, slot or held: true")
    pose = _pose(entry.get("pose", IDENTITY), f"{where}.pose", Code.INVALID_OBJECT).matrix()
    pose.setflags(write=False)
    grip, opening = None, None
    for key in ("grip", "opening", "gripper"):
        if key in entry and not held:
            raise ConfigError(f"{where}.{key}: only a held object has a {key}")
    if "grip" in entry:
        grip = _pose(entry["grip"], f"{where}.grip").matrix()
        grip.setflags(write=False)
    if entry.get("opening") is not None:
        try:
            opening = float(entry["opening"])
        except (TypeError, ValueError):
            raise ConfigError(f"{where}.opening: a number (m) is expected, got {entry['opening']!r}") from None
    gripper = str(entry.get("gripper") or "")
    return ObjectState(WorldObject(name, kind, grasps, shapes), pose, box, slot, held, grip, opening, gripper)


def world_state_from_dict(data: Mapping | None, where: str = "world model") -> WorldState:
    """A WorldState from its YAML form; ConfigError names the entry and key."""
    data = dict(data or {})
    unknown = set(data) - {"boxes", "types", "objects", "slots_groups", "placed", "retreat", "retreats", "departed"}
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}")
    boxes = boxes_from_list(data.get("boxes"), f"{where}.boxes")
    types = data.get("types") or {}
    if not isinstance(types, Mapping):
        raise ConfigError(f"{where}.types: a mapping of type -> {{shapes, grasps}} is expected")
    groups, slots = slots_groups_from_list(data.get("slots_groups"), f"{where}.slots_groups")
    objects = {}
    for i, entry in enumerate(_list(data.get("objects"), f"{where}.objects")):
        at = f"{where}.objects[{i}]"
        o = object_from_dict(entry, types, at)
        if o.object.name in objects:
            raise ConfigError(f"{at}: object {o.object.name!r} is declared twice")
        if o.box and o.box not in boxes:
            raise ConfigError(f"{at}.box: unknown box {o.box!r} (boxes: {sorted(boxes)})")
        if o.slot and o.slot not in slots:
            raise ConfigError(f"{at}.slot: unknown slot {o.slot!r}")
        objects[o.object.name] = o
        if o.slot:
            slots[o.slot] = replace(slots[o.slot], objects=(*slots[o.slot].objects, o.object.name))
    for sname, count in (data.get("placed") or {}).items():
        if sname not in slots:
            raise ConfigError(f"{where}.placed: unknown slot {sname!r}")
        s = slots[sname]
        slots[sname] = replace(s, placed=max(int(count), len(s.objects)))
    state = WorldState(
        MappingProxyType(boxes),
        MappingProxyType(objects),
        MappingProxyType(slots),
        MappingProxyType(groups),
        retreats=MappingProxyType(_retreats(data, where)),
        departed=MappingProxyType({str(k): str(v) for k, v in _mapping(data.get("departed"), f"{where}.departed")}),
    )
    try:
        check(state)
    except ManipulationError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    return state


def _mapping(data: Any, where: str) -> list[tuple[Any, Any]]:
    if data is None:
        return []
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: a mapping is expected, got {type(data).__name__}")
    return list(data.items())


def _retreats(data: Mapping, where: str) -> dict[str, Retreat]:
    """The retreats of `retreat` (one) or `retreats` (a list, one per arm), by gripper."""
    entries = [(f"{where}.retreat", data["retreat"])] if data.get("retreat") is not None else []
    entries += [(f"{where}.retreats[{i}]", r) for i, r in enumerate(_list(data.get("retreats"), f"{where}.retreats"))]
    out = {}
    for at, entry in entries:
        keys = {"location", "solution", "allowed", "gripper"}
        if not isinstance(entry, Mapping) or set(entry) - keys or "location" not in entry:
            raise ConfigError(f"{at}: a retreat is {{location, solution, allowed: [[a, b], ...], gripper}}")
        try:
            allowed = tuple((str(a), str(b)) for a, b in entry.get("allowed") or ())
            retreat = Retreat(
                str(entry["location"]), int(entry.get("solution", -1)), allowed, str(entry.get("gripper") or "")
            )
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{at}: {exc}") from None
        if retreat.gripper in out:
            raise ConfigError(f"{at}: a second retreat of gripper {retreat.gripper!r}")
        out[retreat.gripper] = retreat
    return out


def load_world_state(path: str | Path) -> WorldState:
    """A WorldState from a YAML file."""
    return world_state_from_dict(read_yaml(path, "world model"), str(path))


def _pose_list(matrix: np.ndarray) -> list[float]:
    position, quat = matrix_to_pose(matrix)
    return [float(v) for v in (*position, *quat)]


def _location_dict(location: Location) -> dict:
    return {
        "frame": location.frame,
        "pose": _pose_list(location.pose.matrix()),
        "approach": _pose_list(location.approach.matrix()),
        "leave": _pose_list(location.leave.matrix()),
    }


def _shape_dicts(shapes) -> list[dict]:
    out = []
    for shape, pose in shapes:
        if isinstance(shape, Box):
            entry: dict = {"box": list(shape.size)}
        elif isinstance(shape, Cylinder):
            entry = {"cylinder": [shape.radius, shape.length]}
        else:
            entry = {"sphere": shape.radius}
        out.append({**entry, "pose": _pose_list(pose)})
    return out


def world_state_to_dict(state: WorldState) -> dict:
    """The YAML form of a WorldState (objects with their own shapes and grasps; no types)."""
    objects = []
    for name, o in sorted(state.objects.items()):
        entry = {"name": name, "type": o.object.type}
        entry.update({"box": o.box} if o.box else {"slot": o.slot} if o.slot else {"held": True})
        entry["pose"] = _pose_list(o.pose)
        if o.held and o.grip is not None:
            entry["grip"] = _pose_list(o.grip)
        if o.held and o.opening is not None:
            entry["opening"] = float(o.opening)
        if o.held and o.gripper:
            entry["gripper"] = o.gripper
        entry["shapes"] = _shape_dicts(o.object.shapes)
        entry["grasps"] = [
            {"tool": g.tool_name, **{k: v for k, v in _location_dict(g.location).items() if k != "frame"}}
            for g in o.object.grasps
        ]
        objects.append(entry)
    return {
        "boxes": [
            {"name": n, "location": _location_dict(b.location), "shapes": _shape_dicts(b.shapes), "support": b.support}
            for n, b in sorted(state.boxes.items())
        ],
        "objects": objects,
        "slots_groups": [
            {
                "name": g,
                "slots": [
                    {
                        "name": s,
                        "size": state.slots[s].slot.size,
                        "location": _location_dict(state.slots[s].slot.location),
                        "support": state.slots[s].slot.support,
                    }
                    for s in slots
                ],
            }
            for g, slots in sorted(state.groups.items())
        ],
        "placed": {name: s.placed for name, s in sorted(state.slots.items()) if s.placed},
        **(
            {}
            if not state.retreats
            else {
                "retreats": [
                    {
                        "location": r.location,
                        "solution": r.solution,
                        "allowed": [list(p) for p in r.allowed],
                        **({"gripper": r.gripper} if r.gripper else {}),
                    }
                    for _, r in sorted(state.retreats.items())
                ]
            }
        ),
        **({"departed": dict(state.departed)} if state.departed else {}),
    }


def fingerprint(data: Any) -> str:
    """A short digest of a configuration (the initial world): a saved world model remembers it."""
    text = yaml.safe_dump(data, sort_keys=True).encode()
    return hashlib.sha256(text).hexdigest()[:16]
