"""The simulated cell's own world: objects the gripper can close on and the compliant controller
can touch. It is the ground truth of the simulation, loaded from YAML; the planning server's scene
is the framework's belief and is never read here (a real robot does not read it either)."""

from __future__ import annotations

import threading
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..model.errors import ConfigError, ManipulationError
from ..model.geometry import Pose, invert, unit_vector
from ..model.names import check_name
from ..model.shapes import Box, Cylinder, Geometry, Sphere, width_along
from ..model.yaml_file import read_yaml

if TYPE_CHECKING:
    from ..actions.world_state import WorldState


@dataclass(frozen=True)
class SimObject:
    """A rigid object of the simulated world: a primitive at a pose in the world frame."""

    name: str
    shape: Geometry
    pose: np.ndarray  # world -> object
    held: bool = False  # carried by a gripper (its pose then follows the TCP)
    holder: str = ""  # held: the gripper (its controller) carrying it

    def extent_along(self, axis: np.ndarray) -> float:
        """The object's width along a unit direction given in the world frame (m)."""
        return width_along(self.shape, self.pose[:3, :3].T @ axis)

    def half_extents(self) -> np.ndarray:
        """Half sizes along the object's own axes (a bounding box)."""
        if isinstance(self.shape, Box):
            return 0.5 * np.asarray(self.shape.size, dtype=float)
        if isinstance(self.shape, Sphere):
            return np.full(3, self.shape.radius)
        return np.array([self.shape.radius, self.shape.radius, 0.5 * self.shape.length])


@dataclass(frozen=True)
class GraspRegion:
    """Where an object must be, in the TCP frame, to lie between the fingers: the fingers close along
    `closing_axis`, are `depth` wide across it and reach from `reach[0]` to `reach[1]` along
    `approach_axis` (the direction the gripper points). The `gripper:` section of a simulated cell."""

    closing_axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    approach_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    depth: float = 0.03
    reach: tuple[float, float] = (-0.07, 0.01)

    @classmethod
    def from_dict(cls, data: Mapping | None, where: str = "sim.gripper") -> GraspRegion:
        """The region of `{closing_axis, approach_axis, depth, reach}`; closing_axis is required."""
        data = dict(data or {})
        unknown = set(data) - {"closing_axis", "approach_axis", "depth", "reach"}
        if unknown:
            raise ConfigError(
                f"{where}: unknown key(s) {sorted(unknown)} (known: approach_axis, closing_axis, depth, reach)"
            )
        if "closing_axis" not in data:
            raise ConfigError(
                f"{where}.closing_axis: required (the direction the fingers close along, in the TCP frame)"
            )
        axes = {}
        for key, default in (("closing_axis", None), ("approach_axis", (0.0, 0.0, 1.0))):
            try:
                axes[key] = unit_vector(data.get(key, default), key)
            except ManipulationError as exc:
                raise ConfigError(f"{where}.{key}: {exc}") from None
        if abs(float(np.dot(axes["closing_axis"], axes["approach_axis"]))) > 1e-6:
            raise ConfigError(
                f"{where}: closing_axis {list(axes['closing_axis'])} is not perpendicular to "
                f"approach_axis {list(axes['approach_axis'])}"
            )
        try:
            depth = float(data.get("depth", 0.03))
            reach = tuple(float(v) for v in data.get("reach", (-0.07, 0.01)))
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: {exc}") from None
        if not depth > 0 or len(reach) != 2 or not reach[0] < reach[1]:
            raise ConfigError(
                f"{where}: depth > 0 and reach [low, high] with low < high (m), got {depth}, {list(reach)}"
            )
        return cls(axes["closing_axis"], axes["approach_axis"], depth, reach)

    def frame(self) -> np.ndarray:
        """TCP -> the region's frame (x closing, z approach, y across)."""
        x, z = np.asarray(self.closing_axis), np.asarray(self.approach_axis)
        out = np.eye(4)
        out[:3, 0], out[:3, 1], out[:3, 2] = x, np.cross(z, x), z
        return out


class SimWorld:
    """The objects of the simulated world; thread-safe (the stepping thread and the node's services)."""

    def __init__(self, objects: list[SimObject] | None = None, frame: str = "world") -> None:
        self.frame = frame
        self._lock = threading.Lock()
        self._objects: dict[str, SimObject] = {}
        self._held_offset: dict[str, np.ndarray] = {}  # gripper -> (TCP -> its held object)
        for obj in objects or []:
            if obj.name in self._objects:
                raise ConfigError(f"simulated world: object {obj.name!r} is declared twice")
            self._objects[obj.name] = obj
        self._initial = dict(self._objects)

    def reset(self) -> None:
        """Every object back where the world started (an operator refilling the cell); nothing held."""
        with self._lock:
            self._objects = dict(self._initial)
            self._held_offset = {}

    @classmethod
    def from_dict(cls, data: Mapping | None, where: str = "sim world", also: Iterable[SimObject] = ()) -> SimWorld:
        """A world from `{frame, objects: [{name, box: [x, y, z] | cylinder: [r, l] | sphere: r, pose: [7]}]}`
        and the objects `also` (those of the world model); an object named twice is a ConfigError."""
        data = dict(data or {})
        unknown = set(data) - {"frame", "objects"}
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}")
        objects = [_object(entry, f"{where}.objects[{i}]") for i, entry in enumerate(data.get("objects") or [])]
        own = {o.name for o in objects}
        for obj in also:
            if obj.name in own:
                raise ConfigError(
                    f"{where}: object {obj.name!r} is in the world model already: the simulated world takes it "
                    "from there (remove it here)"
                )
            objects.append(obj)
        return cls(objects, str(data.get("frame", "world")))

    @classmethod
    def from_yaml(cls, path: str | Path) -> SimWorld:
        """A world from a YAML file (see from_dict)."""
        return cls.from_dict(read_yaml(path, "simulated world"), str(path))

    # ---- reading -------------------------------------------------------------------------
    def objects(self) -> list[SimObject]:
        """Every object, held ones at their current pose."""
        with self._lock:
            return list(self._objects.values())

    def get(self, name: str) -> SimObject:
        """The object called `name`; KeyError naming the known ones."""
        with self._lock:
            try:
                return self._objects[name]
            except KeyError:
                raise KeyError(f"no object {name!r} in the simulated world ({sorted(self._objects)})") from None

    def held(self, gripper: str | None = None) -> SimObject | None:
        """The object a gripper holds (None: any gripper), if any."""
        with self._lock:
            return next((o for o in self._objects.values() if o.held and gripper in (None, o.holder)), None)

    def between_fingers(self, tcp: np.ndarray, opening: float, region: GraspRegion = GraspRegion()) -> SimObject | None:
        """The object lying between the fingers of a gripper at `tcp` (world -> TCP) opened to
        `opening` (m between the finger faces): its centre within the closing region, nearest first."""
        fingers = tcp @ region.frame()  # world -> x closing, y across, z approach
        inverse = invert(fingers)
        best, best_distance = None, np.inf
        with self._lock:
            candidates = list(self._objects.values())
        for obj in candidates:
            centre = inverse[:3, :3] @ obj.pose[:3, 3] + inverse[:3, 3]
            if abs(centre[0]) > 0.5 * opening:  # its centre lies between the finger faces
                continue
            if abs(centre[1]) > 0.5 * region.depth + obj.extent_along(fingers[:3, 1]) * 0.5:
                continue
            reach = 0.5 * obj.extent_along(fingers[:3, 2])
            if centre[2] + reach < region.reach[0] or centre[2] - reach > region.reach[1]:
                continue
            distance = float(np.linalg.norm(centre))
            if distance < best_distance:
                best, best_distance = obj, distance
        return best

    # ---- the gripper carries objects -----------------------------------------------------
    def grasp(self, name: str, tcp: np.ndarray, gripper: str = "") -> None:
        """The gripper at `tcp` holds `name` from now on (it moves with the TCP)."""
        with self._lock:
            obj = self._objects[name]
            self._held_offset[gripper] = invert(tcp) @ obj.pose
            self._objects[name] = replace(obj, held=True, holder=gripper)

    def follow(self, tcp: np.ndarray, gripper: str = "") -> None:
        """Moves the object a gripper holds with its TCP (called every step)."""
        with self._lock:
            offset = self._held_offset.get(gripper)
            for name, obj in self._objects.items():
                if obj.held and obj.holder == gripper and offset is not None:
                    self._objects[name] = replace(obj, pose=tcp @ offset)

    def release(self, gripper: str = "") -> SimObject | None:
        """A gripper lets go: the object it held stays where it is now."""
        with self._lock:
            for name, obj in self._objects.items():
                if obj.held and obj.holder == gripper:
                    self._objects[name] = replace(obj, held=False, holder="")
                    self._held_offset.pop(gripper, None)
                    return self._objects[name]
        return None


def objects_of(state: WorldState, where: str = "world model") -> list[SimObject]:
    """The simulated objects of a world model's boxed and slotted objects (one primitive each, at its pose)."""
    out = []
    for name, o in sorted(state.objects.items()):
        if o.held:
            continue
        shapes = [(shape, pose) for shape, pose in o.object.shapes]
        if len(shapes) != 1 or not isinstance(shapes[0][0], Box | Cylinder | Sphere):
            raise ConfigError(
                f"{where}: object {name!r} (type {o.object.type!r}): the simulated world takes one box, cylinder "
                f"or sphere per object, its type has {len(shapes)} shape(s)"
            )
        shape, offset = shapes[0]
        out.append(SimObject(name, shape, np.asarray(o.pose) @ np.asarray(offset)))
    return out


def _object(data: Any, where: str) -> SimObject:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: an object is a mapping")
    unknown = set(data) - {"name", "box", "cylinder", "sphere", "pose"}
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}")
    try:
        name = check_name(data.get("name"), "object name")
    except ManipulationError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    shapes = [k for k in ("box", "cylinder", "sphere") if k in data]
    if len(shapes) != 1:
        raise ConfigError(f"{where}: give exactly one of box, cylinder, sphere")
    try:
        if shapes[0] == "box":
            shape: Geometry = Box(tuple(float(v) for v in data["box"]))
            ok = len(shape.size) == 3 and min(shape.size) > 0
        elif shapes[0] == "cylinder":
            radius, length = (float(v) for v in data["cylinder"])
            shape, ok = Cylinder(radius, length), radius > 0 and length > 0
        else:
            shape = Sphere(float(data["sphere"]))
            ok = shape.radius > 0
        pose = Pose.from_list([float(v) for v in data.get("pose", [0, 0, 0, 0, 0, 0, 1])]).matrix()
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: {exc}") from None
    if not ok:
        raise ConfigError(f"{where}: {shapes[0]} sizes must be positive")
    return SimObject(name, shape, pose)
