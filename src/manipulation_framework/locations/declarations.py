"""Locations and scene objects declared in YAML (loaded by the planning node at start).

locations:
  - {name: bin_a, frame: world, pose: [x, y, z, qx, qy, qz, qw],
     approach: [0, 0, -0.1, 0, 0, 0, 1], leave: [0, 0, -0.15, 0, 0, 0, 1]}
scene_objects:   # moveit_msgs/CollisionObject form
  - {id: crate, header: {frame_id: world}, primitives: [{type: box, dimensions: [0.3, 0.3, 0.3]}],
     primitive_poses: [{position: [0.8, 0, 0.15], orientation: [0, 0, 0, 1]}]}
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..model.errors import ConfigError, InvalidPoseError
from ..model.geometry import Pose
from ..model.world_model import Location
from ..scene.objects import CollisionObject
from ..scene.scene_yaml import collision_object_from_msg


def _pose(values: Any, where: str) -> Pose:
    try:
        pose = Pose.from_list([float(v) for v in values])
        pose.matrix()  # finite, a rotation
        return pose
    except (TypeError, ValueError, InvalidPoseError) as exc:
        raise ConfigError(f"{where}: {exc}") from None


def location_from_dict(data: Mapping, where: str) -> Location:
    """One location entry; missing or malformed keys are a ConfigError naming them."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: a location is a mapping, got {data!r}")
    unknown = set(data) - {"name", "frame", "pose", "approach", "leave"}
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}")
    for key in ("name", "pose"):
        if key not in data:
            raise ConfigError(f"{where}: missing {key!r}")
    identity = [0, 0, 0, 0, 0, 0, 1]
    return Location(
        str(data["name"]),
        str(data.get("frame", "")),
        _pose(data["pose"], f"{where}.pose"),
        _pose(data.get("approach", identity), f"{where}.approach"),
        _pose(data.get("leave", identity), f"{where}.leave"),
    )


def location_dict(location: Location) -> dict:
    """The YAML form of a location (location_from_dict reads it back)."""
    return {
        "name": location.name,
        "frame": location.frame,
        "pose": location.pose.to_list(),
        "approach": location.approach.to_list(),
        "leave": location.leave.to_list(),
    }


def declarations_from_dict(
    data: Mapping | None, base_dir: Path | None = None
) -> tuple[list[Location], list[tuple[CollisionObject, str]]]:
    """The `locations` and `scene_objects` sections: locations, and objects with their frames."""
    data = data or {}
    locations = [location_from_dict(d, f"locations[{i}]") for i, d in enumerate(data.get("locations") or [])]
    objects = []
    for i, d in enumerate(data.get("scene_objects") or []):
        where = f"scene_objects[{i}]"
        if not isinstance(d, Mapping) or not d.get("id"):
            raise ConfigError(f"{where}: an object needs an id")
        frame = str((d.get("header") or {}).get("frame_id", ""))
        objects.append((collision_object_from_msg(d, where, base_dir), frame))
    return locations, objects
