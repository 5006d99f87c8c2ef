"""The world model in the planning scene and the Locations Manager, and on disk.

Objects in boxes and in single slots are scene objects (id: the object's name) with their shapes
(objects in a bin, a slot of size > 1, are counted but not obstacles: where they lie is unknown);
the held object is attached to the gripper's link; boxes' shapes are scene objects `box/<name>`.
Grasps of the objects in boxes are locations `<object>/grasp<k>` (world frame; unreachable ones
left out), slots are locations `slot/<name>`. `WorldSync` applies what changed between two world
states in one scene edit and one add and one remove of locations, then writes the new state to
disk atomically; if anything fails, what was applied is undone and the error raised (the world
model then keeps its old state).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType

import numpy as np
import yaml

from ..locations.manager import LocationsManager
from ..model.errors import ConfigError
from ..model.geometry import Pose
from ..model.world_model import Location
from ..model.yaml_file import load_yaml
from ..runtime.cache import atomic_write
from ..scene.objects import make_object
from ..scene.planning_scene import Change, PlanningScene
from .world_file import world_state_from_dict, world_state_to_dict
from .world_model import WorldModel
from .world_state import ObjectState, WorldState

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class GripperLinks:
    """Where a held object hangs (a robot link) and which links may touch it."""

    link: str
    touch: tuple[str, ...] = ()


def grasp_name(obj: str, k: int) -> str:
    """The location name of grasp k of an object."""
    return f"{obj}/grasp{k}"


def slot_name(slot: str) -> str:
    """The location name of a slot."""
    return f"slot/{slot}"


def box_object(box: str) -> str:
    """The scene object id of a box's shapes."""
    return f"box/{box}"


def _locations(state: WorldState) -> dict[str, Location]:
    """The locations a world state implies: grasps of the objects in boxes and of the held one (where it
    was taken: the pick leaves along them), and slots."""
    out = {}
    for name, o in state.objects.items():
        if not o.held and not state.pickable(o):
            continue
        for k, grasp in enumerate(o.object.grasps):
            loc = grasp.location
            out[grasp_name(name, k)] = Location(
                grasp_name(name, k), "", Pose.from_matrix(o.pose @ loc.pose.matrix()), loc.approach, loc.leave
            )
    for name, s in state.slots.items():
        loc = s.slot.location
        out[slot_name(name)] = Location(slot_name(name), loc.frame, loc.pose, loc.approach, loc.leave)
    return out


def _key(location: Location) -> tuple:
    return (
        location.frame,
        tuple(np.round(location.pose.matrix(), 9).ravel()),
        location.approach.position,
        location.approach.orientation,
        location.leave.position,
        location.leave.orientation,
    )


def _in_scene(o: ObjectState, state: WorldState) -> bool:
    """Is the object a world object of the scene: in a box, or in a single slot (it stays where it was
    released)? In a bin (size > 1) it lies somewhere among the others: counted, not an obstacle."""
    return bool(o.box) or (bool(o.slot) and state.slots[o.slot].slot.size == 1)


class WorldSync:
    """Keeps the scene, the locations and the file in step with the world model (its on_change).

    The file also keeps `user`: what users added to the scene and the Locations Manager outside the
    world model (the world-YAML form, `locations` and `scene_objects`), written by `save`, and
    `fingerprint`: of the configuration the world model started from."""

    def __init__(
        self,
        scene: PlanningScene,
        locations: LocationsManager,
        links: GripperLinks | dict[str, GripperLinks],
        path: Path | None = None,
    ) -> None:
        """`links`: the one gripper's, or every gripper's by its link (several arms)."""
        self.scene, self.locations, self.path = scene, locations, path
        self.grippers = dict(links) if isinstance(links, dict) else {"": links}
        self.fingerprint = ""
        self.user: dict = {}
        self._state = WorldState()

    def __call__(self, old: WorldState, new: WorldState) -> None:
        self.apply(old, new)
        try:
            self._write(new)
        except OSError as exc:
            self.apply(new, old)  # undo: the world model keeps its old state
            raise OSError(f"cannot save the world model to {self.path}: {exc}") from exc
        self._state = new

    def save(self) -> None:
        """Writes the file again (after `user` changed); raises OSError."""
        self._write(self._state)

    def links_of(self, gripper: str) -> GripperLinks:
        """The links of a gripper ('' : the one of a one-arm world)."""
        return self.grippers.get(gripper) or next(iter(self.grippers.values()))

    def _write(self, state: WorldState) -> None:
        if self.path is None:
            return
        attached = self.scene.snapshot().attached
        objects = dict(state.objects)
        for name, held in state.objects.items():  # where each gripper holds its object, for a restart
            if held.held and held.grip is None and name in attached:
                objects[name] = replace(held, grip=attached[name].object.pose)
        state = replace(state, objects=MappingProxyType(objects))
        save_world(self.path, state, self.fingerprint, self.user)

    def apply(self, old: WorldState, new: WorldState) -> None:
        """The scene and locations of `old` turned into those of `new` (all or nothing)."""
        before, after = _locations(old), _locations(new)
        moved = [n for n in before if n in after and _key(after[n]) != _key(before[n])]
        gone = [n for n in before if n not in after]
        added = [after[n] for n in after if n not in before or n in moved]
        present = set(self.locations.names())
        moved_out = [n for n in moved if n in present]  # a moved location is stored again at its new pose
        if moved_out:
            self.locations.remove_locations(moved_out)
        stored = []
        try:
            stored = self.locations.add_locations(added, skip_unreachable=True) if added else []
            self.scene.edit(self._changes(old, new))
        except Exception:
            if stored:
                self.locations.remove_locations(stored)
            if moved_out:
                self.locations.add_locations([before[n] for n in moved_out], skip_unreachable=True)
            raise
        leaving = [n for n in gone if n in self.locations.names()]
        if leaving:
            self.locations.remove_locations(leaving)
        skipped = len(added) - len(stored)
        if skipped:
            log.info("world model: %d of %d new locations are out of reach and left out", skipped, len(added))

    def _changes(self, old: WorldState, new: WorldState) -> list[Change]:
        scene, changes = self.scene, []
        for name in sorted(set(old.boxes) | set(new.boxes)):
            had = name in old.boxes and old.boxes[name].shapes
            has = name in new.boxes and new.boxes[name].shapes
            if had and (not has or old.boxes[name] != new.boxes[name]):
                changes.append(scene.removing([box_object(name)]))
            if has and (not had or old.boxes[name] != new.boxes[name]):
                box = new.boxes[name]
                frame = scene.frame_pose(box.location.frame) @ box.location.pose.matrix()
                changes.append(scene.adding([make_object(box_object(name), list(box.shapes), frame)]))
        for name in sorted(set(old.objects) | set(new.objects)):
            a, b = old.objects.get(name), new.objects.get(name)
            was_world = a is not None and _in_scene(a, old)
            was_held = a is not None and a.held
            is_world = b is not None and _in_scene(b, new)
            is_held = b is not None and b.held
            links = self.links_of(b.gripper if b is not None else "")
            if was_held and not is_held:
                changes.append(scene.detaching(name))
                if is_world:
                    changes.append(scene.moving(name, b.pose))
                else:
                    changes.append(scene.removing([name]))
            elif was_world and is_held:
                if b.grip is not None:  # held where an operator says the gripper holds it, not where it lay
                    shapes = list(b.object.shapes)
                    changes.append(scene.removing([name]))
                    changes.append(scene.adding([make_object(name, shapes, scene.frame_pose(links.link) @ b.grip)]))
                changes.append(scene.attaching(name, links.link, links.touch))
            elif was_world and not is_world:
                changes.append(scene.removing([name]))
            elif not was_world and not was_held and (is_world or is_held):
                # restored in the gripper: where the gripper holds it now, whatever the robot's state
                pose = b.pose if not is_held or b.grip is None else scene.frame_pose(links.link) @ b.grip
                changes.append(scene.adding([make_object(name, list(b.object.shapes), pose)]))
                if is_held:
                    changes.append(scene.attaching(name, links.link, links.touch))
            elif was_world and is_world and not np.allclose(a.pose, b.pose):
                changes.append(scene.moving(name, b.pose))
        return changes


def save_world(path: Path, state: WorldState, fingerprint: str = "", user: Mapping | None = None) -> None:
    """Writes the world model (and what users added) to `path` atomically: a crash leaves the old file or
    the new one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    document = {"fingerprint": fingerprint, **world_state_to_dict(state), "user": dict(user or {})}
    atomic_write(path, yaml.safe_dump(document, sort_keys=False).encode())


@dataclass(frozen=True)
class SavedWorld:
    """What a world model file holds."""

    state: WorldState
    fingerprint: str
    user: Mapping


def load_world(path: Path) -> SavedWorld | None:
    """The world model saved at `path`, or None when there is none; ConfigError (naming the file, line and
    column) when it is damaged."""
    if not path.exists():
        return None
    document = load_yaml(path, "world model file")
    data = document.data
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path}: a mapping is expected")
    data = dict(data)
    fingerprint, user = str(data.pop("fingerprint", "")), data.pop("user", None) or {}
    if not isinstance(user, Mapping):
        raise ConfigError(f"{document.where(['user'])}: user: a mapping is expected")
    return SavedWorld(document.parse(lambda: world_state_from_dict(data, "")), fingerprint, user)


def _set_aside(path: Path, why: str) -> Path:
    aside = path.with_name(f"{path.name}.{time.strftime('%Y%m%d-%H%M%S')}.{why}")
    path.replace(aside)
    return aside


def open_world_model(
    sync: WorldSync, initial: WorldState, resume: bool = True, fingerprint: str = "", discard_damaged: bool = False
) -> tuple[WorldModel, str]:
    """The world model over `sync`: the one saved at sync.path when there is one, `resume` is set and it
    started from the same configuration (`fingerprint`), else `initial`; its scene objects and locations
    applied, written back; `sync.user` holds the user's additions saved with it. Returns it and where it
    came from.

    A file of another configuration is set aside (renamed beside it) and `initial` used. A damaged file
    raises DamagedWorldModelError and stays where it is, unless `discard_damaged`: then it is set aside
    too (never deleted) and `initial` used."""
    saved, source, aside = None, "initial world", ""
    if resume and sync.path is not None:
        try:
            saved = load_world(sync.path)
        except ConfigError as exc:
            if not discard_damaged:
                raise DamagedWorldModelError(
                    f"the world model file is damaged and was left as it is: {exc}. Repair it, or start from the "
                    "configured world with discard_damaged_world_model: true (the file is then kept beside it)"
                ) from None
            aside = f"{sync.path} is damaged, set aside as {_set_aside(sync.path, 'damaged')}: {exc}"
        if saved is not None and fingerprint and saved.fingerprint != fingerprint:
            aside = f"the configuration changed since {sync.path} was written: set aside as "
            aside += str(_set_aside(sync.path, "old-config"))
            saved = None
    state = initial
    if saved is not None:
        state, source = saved.state, f"resumed from {sync.path}"
        sync.user = dict(saved.user)
    elif aside:
        source = f"initial world ({aside})"
        log.warning("world model: %s", source)
    sync.fingerprint = fingerprint
    sync(WorldState(), state)
    return WorldModel(state, on_change=sync), source


class DamagedWorldModelError(ConfigError):
    """The persisted world model cannot be read; nothing was started from it and the file is unchanged."""
