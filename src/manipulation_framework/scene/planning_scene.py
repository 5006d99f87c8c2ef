"""The shared planning scene: thread-safe updates, immutable snapshots, cheap clones."""

from __future__ import annotations

import copy
import functools
import logging
import threading
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from ..model.errors import DuplicateNameError, InvalidJointStateError, InvalidRequestError, UnknownLinkError
from ..model.names import check_name, check_names, frame_name, listed, number, shown
from ..robot.body import RobotBody
from .acm import AllowedCollisions, default_allowed
from .objects import (
    AttachedObject,
    AttachedObjectError,
    CollisionObject,
    DuplicateObjectError,
    SceneError,
    UnknownObjectError,
    validated_pose,
)
from .octomap_layer import OctomapLayer

if TYPE_CHECKING:
    from ..robot.config import Robot

log = logging.getLogger(__name__)

_EMPTY: Mapping = MappingProxyType({})


@dataclass(frozen=True)
class SceneState:
    """One consistent, immutable view of the scene: what a plan works on from start to end."""

    world: Mapping[str, CollisionObject] = field(default_factory=lambda: _EMPTY)
    attached: Mapping[str, AttachedObject] = field(default_factory=lambda: _EMPTY)
    octomap: OctomapLayer | None = None
    allowed: AllowedCollisions = field(default_factory=AllowedCollisions)
    robot_state: Mapping[str, float] = field(default_factory=lambda: _EMPTY)
    version: int = 0


#: one change of the scene's state (PlanningScene.adding, removing, ...), applied by `edit`
Change = Callable[[SceneState], SceneState]


def _with(mapping: Mapping, key: str, value=None, remove: bool = False) -> Mapping:
    new = dict(mapping)
    if remove:
        del new[key]
    else:
        new[key] = value
    return MappingProxyType(new)


class PlanningScene:
    """World objects, an OctoMap, attached objects and allowed collisions over one robot body.

    Every update replaces the immutable SceneState under a lock, so `snapshot()` and `clone()`
    are O(1): a plan that took a snapshot never sees later updates, from any thread.
    """

    def __init__(self, body: RobotBody, allowed: AllowedCollisions, octomap_resolution: float = 0.02) -> None:
        self.body = body
        self.frame = body.model.root
        self._lock = threading.Lock()
        self._state = SceneState(allowed=allowed, robot_state=MappingProxyType(dict(body.tree.defaults)))
        self._octomap_resolution = octomap_resolution

    @classmethod
    def of_cell(cls, robot: Robot, padding: float = 0.0, acm_samples: int = 2000) -> PlanningScene:
        """An empty scene of a loaded cell: its links (grown by `padding` m) and the ACM its SRDFs
        and `acm_samples` random states give (as the planning node makes it)."""
        body = RobotBody(robot.model, padding)
        return cls(body, default_allowed(body, robot.urdf, srdf=robot.disabled_collisions, samples=acm_samples))

    # ---- reading -------------------------------------------------------------------------
    def snapshot(self) -> SceneState:
        """The current state; immutable, so it stays consistent however the scene changes."""
        return self._state

    def clone(self) -> PlanningScene:
        """An independent scene starting from the current state (copy on write, no deep copy)."""
        other = copy.copy(self)  # shares the immutable state; updates replace it, never mutate it
        other._lock = threading.Lock()
        return other

    def object_ids(self) -> list[str]:
        """Ids of the world objects, sorted."""
        return sorted(self._state.world)

    def get_object(self, object_id: str) -> CollisionObject:
        """The world object `object_id`; raises UnknownObjectError (AttachedObjectError when it is attached)."""
        return self._world_object(self._state, object_id)

    def frame_pose(self, frame: str, state: SceneState | None = None) -> np.ndarray:
        """Planning frame -> `frame` for a robot link at the scene's robot state (identity for '';
        a leading slash is ignored: '/world' is 'world')."""
        frame = frame_name(frame)
        if not frame or frame == self.frame:
            return np.eye(4)
        self.body.model.link(frame)
        state = state or self._state
        return self.body.tree.link_poses(state.robot_state)[frame]

    def planning2base(self, base: str, state: SceneState | None = None) -> np.ndarray:
        """The transform of planning-frame coordinates into link `base`'s (the inverse of its
        `frame_pose`): where a group's IK takes its targets."""
        pose = self.frame_pose(base, state)
        inverse = np.eye(4)
        inverse[:3, :3] = pose[:3, :3].T
        inverse[:3, 3] = -pose[:3, :3].T @ pose[:3, 3]
        return inverse

    # ---- updates -------------------------------------------------------------------------
    def _update(self, change: Callable[[SceneState], SceneState]) -> SceneState:
        with self._lock:
            new = change(self._state)
            self._state = replace(new, version=self._state.version + 1)
            return self._state

    def add_object(self, obj: CollisionObject, frame: str = "") -> None:
        """Add a world object whose pose is given in `frame`; a duplicate id is an error."""
        self.add_objects([obj], frame)

    def add_objects(self, objects: Iterable[CollisionObject], frame: str = "") -> None:
        """Add all objects (poses in `frame`) or none: a duplicate id is an error naming it."""
        self._update(self.adding(objects, frame))

    def adding(self, objects: Iterable[CollisionObject], frame: str = "") -> Change:
        """The change of add_objects (for `edit`)."""
        objects = list(objects)
        if not objects:
            raise InvalidRequestError("no objects given: nothing added")
        try:
            check_names([obj.id for obj in objects], "object id")
        except DuplicateNameError as exc:  # twice in this request
            raise DuplicateObjectError(f"{exc}: nothing added") from None

        def change(state: SceneState) -> SceneState:
            world = dict(state.world)
            for obj in objects:
                if obj.id in world:
                    raise DuplicateObjectError(f"object {shown(obj.id)} already exists in the scene: nothing added")
                if obj.id in state.attached:
                    raise DuplicateObjectError(
                        f"object {shown(obj.id)} already exists, attached to link "
                        f"{shown(state.attached[obj.id].link)}: nothing added"
                    )
                world[obj.id] = obj.moved(self.frame_pose(frame, state) @ obj.pose)
            return replace(state, world=MappingProxyType(world))

        return change

    def move_object(self, object_id: str, pose: np.ndarray, frame: str = "") -> None:
        """Put a world object at `pose` (in `frame`)."""
        self._update(self.moving(object_id, pose, frame))

    def moving(self, object_id: str, pose: np.ndarray, frame: str = "") -> Change:
        """The change of move_object (for `edit`)."""
        pose = validated_pose(pose, f"object {object_id!r}")

        def change(state: SceneState) -> SceneState:
            obj = self._world_object(state, object_id)
            return replace(state, world=_with(state.world, object_id, obj.moved(self.frame_pose(frame, state) @ pose)))

        return change

    def remove_object(self, object_id: str) -> None:
        """Remove a world object."""
        self.remove_objects([object_id])

    def remove_objects(self, object_ids: Iterable[str]) -> None:
        """Remove all the world objects, or none when one is unknown (or attached, or named twice)."""
        self._update(self.removing(object_ids))

    def removing(self, object_ids: Iterable[str]) -> Change:
        """The change of remove_objects (for `edit`)."""
        ids = list(object_ids)
        if not ids:
            raise InvalidRequestError("no object ids given: nothing removed")
        check_names(ids, "object id")

        def change(state: SceneState) -> SceneState:
            for oid in ids:
                self._world_object(state, oid, "nothing removed")
            return replace(state, world=MappingProxyType({k: v for k, v in state.world.items() if k not in set(ids)}))

        return change

    def attach(self, object_id: str, link: str, touch_links: Iterable[str] = ()) -> None:
        """Move a world object onto `link` (it then moves with the robot); touch links may touch it."""
        self._update(self.attaching(object_id, link, touch_links))

    def attaching(self, object_id: str, link: str, touch_links: Iterable[str] = ()) -> Change:
        """The change of attach (for `edit`)."""
        check_name(object_id, "object id")
        link = frame_name(link, "link")
        touch = frozenset(frame_name(name, "touch link") for name in touch_links)
        for name in sorted(touch | {link}):
            try:
                self.body.model.link(name)
            except UnknownLinkError as exc:
                raise UnknownLinkError(f"attach {shown(object_id)}: {exc}") from None

        def change(state: SceneState) -> SceneState:
            if object_id in state.attached:
                raise AttachedObjectError(
                    f"object {shown(object_id)} is already attached to link {shown(state.attached[object_id].link)}:"
                    " detach it first"
                )
            obj = self._world_object(state, object_id)
            in_link = np.linalg.inv(self.frame_pose(link, state)) @ obj.pose
            attached = AttachedObject(obj.moved(in_link), link, touch)
            return replace(
                state,
                world=_with(state.world, object_id, remove=True),
                attached=_with(state.attached, object_id, attached),
            )

        return change

    def detach(self, object_id: str) -> None:
        """Put an attached object back into the world at its current pose."""
        self._update(self.detaching(object_id))

    def detaching(self, object_id: str) -> Change:
        """The change of detach (for `edit`)."""
        check_name(object_id, "object id")

        def change(state: SceneState) -> SceneState:
            if object_id in state.world:
                raise UnknownObjectError(f"object {shown(object_id)} is not attached: it is a world object")
            if object_id not in state.attached:
                raise UnknownObjectError(
                    f"no attached object {shown(object_id)} (attached: {listed(sorted(state.attached))})"
                )
            att = state.attached[object_id]
            world_pose = self.frame_pose(att.link, state) @ att.object.pose
            return replace(
                state,
                attached=_with(state.attached, object_id, remove=True),
                world=_with(state.world, object_id, att.object.moved(world_pose)),
            )

        return change

    def edit(self, changes: Iterable[Change]) -> SceneState:
        """Several changes (adding, removing, moving, attaching, detaching, allowing) in one update:
        all of them, in order, or none."""
        changes = list(changes)
        return self._update(lambda state: functools.reduce(lambda s, change: change(s), changes, state))

    def insert_point_cloud(self, points: np.ndarray, origin: np.ndarray, frame: str = "", clear: bool = False) -> None:
        """Ray-cast a point cloud (N, 3) seen from `origin` (both in `frame`) into the OctoMap
        (`clear`: into an empty one, replacing what was there in the same update)."""

        def change(state: SceneState) -> SceneState:
            pose = self.frame_pose(frame, state)
            pts = np.asarray(points, dtype=float)
            if pts.ndim != 2 or pts.shape[-1] != 3:
                raise SceneError(f"point cloud must have shape (N, 3), got {pts.shape}")
            world_pts = pts @ pose[:3, :3].T + pose[:3, 3]
            world_origin = pose[:3, :3] @ np.asarray(origin, dtype=float) + pose[:3, 3]
            layer = (None if clear else state.octomap) or OctomapLayer(self._octomap_resolution)
            return replace(state, octomap=layer.inserted(world_pts, world_origin))

        self._update(change)

    def clear_octomap(self) -> None:
        """Drop every OctoMap voxel."""
        self._update(lambda state: replace(state, octomap=None))

    def set_robot_state(self, values: Mapping[str, float]) -> None:
        """Update joint values (all or some); unknown joints or non-finite values are errors."""
        unknown = set(values) - set(self.body.tree.defaults)
        if unknown:
            raise InvalidJointStateError(f"unknown joint(s) {listed(sorted(unknown))}")
        bad = [name for name, v in values.items() if not np.isfinite(float(v))]
        if bad:
            raise InvalidJointStateError(
                f"joint values must be finite: {listed(f'{n} = {number(float(values[n]))}' for n in bad)}"
            )

        def change(state: SceneState) -> SceneState:
            merged = dict(state.robot_state)
            merged.update({k: float(v) for k, v in values.items()})
            return replace(state, robot_state=MappingProxyType(merged))

        self._update(change)

    def allow(self, pairs: Iterable[tuple[str, str]]) -> None:
        """Allow contact between the named pairs (links or object ids)."""
        self._update(self.allowing(pairs))

    def allowing(self, pairs: Iterable[tuple[str, str]], allowed: bool = True) -> Change:
        """The change that allows contact between the pairs (or, `allowed` False, checks them again)."""
        pairs = list(pairs)
        if allowed:
            return lambda state: replace(state, allowed=state.allowed.with_pairs(pairs))
        return lambda state: replace(state, allowed=state.allowed.without_pairs(pairs))

    @staticmethod
    def _world_object(state: SceneState, object_id: str, consequence: str = "nothing changed") -> CollisionObject:
        """The world object `object_id`, or an error saying where it is instead."""
        if object_id in state.world:
            return state.world[object_id]
        if object_id in state.attached:
            raise AttachedObjectError(
                f"object {shown(object_id)} is attached to link {shown(state.attached[object_id].link)}, not in the "
                f"world: detach it first ({consequence})"
            )
        check_name(object_id, "object id")
        raise UnknownObjectError(
            f"no object {shown(object_id)} in the scene ({consequence}; objects: {listed(sorted(state.world))})"
        )
