"""Scenes from YAML: moveit_msgs/PlanningScene documents (MotionBenchMaker) and our own format."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.errors import ConfigError, ManipulationError
from ..model.geometry import pose_to_matrix
from ..model.names import check_name, shown
from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere
from ..model.yaml_file import read_yaml
from ..robot.resources import resolve_uri
from .objects import CollisionObject, InvalidShapeError, make_object


def _pose(data: Mapping, where: str) -> np.ndarray:
    try:
        return pose_to_matrix(data.get("position", [0, 0, 0]), data.get("orientation", [0, 0, 0, 1]))
    except (AttributeError, TypeError, ValueError) as exc:
        raise InvalidShapeError(f"{where}: invalid pose: {exc}") from None


def _primitive(data: Mapping, where: str) -> Geometry:
    if not isinstance(data, Mapping):
        raise InvalidShapeError(f"{where}: a primitive is a mapping with type and dimensions")
    kind, dims = str(data.get("type", "")).lower(), data.get("dimensions", [])
    # shape_msgs/SolidPrimitive: box [x, y, z], sphere [r], cylinder [height, radius]
    expected = {"box": 3, "sphere": 1, "cylinder": 2}
    if kind not in expected:
        raise InvalidShapeError(f"{where}: unknown primitive type {shown(kind)} (known: {sorted(expected)})")
    try:
        dims = [float(d) for d in dims]
    except (TypeError, ValueError):
        raise InvalidShapeError(f"{where}: dimensions must be numbers, got {shown(str(dims))}") from None
    if len(dims) != expected[kind]:
        raise InvalidShapeError(f"{where}: a {kind} needs {expected[kind]} dimensions, got {len(dims)}")
    if kind == "box":
        return Box(tuple(dims))
    if kind == "sphere":
        return Sphere(dims[0])
    return Cylinder(radius=dims[1], length=dims[0])


def _paired(data: Mapping, shapes: str, poses: str, where: str) -> list[tuple[object, object]]:
    """The entries of two lists that must have one pose per shape; a short list is refused by name."""
    first, second = list(data.get(shapes) or []), list(data.get(poses) or [])
    if len(first) != len(second):
        short = poses if len(second) < len(first) else shapes
        raise InvalidShapeError(
            f"{where}: {len(first)} {shapes} but {len(second)} {poses}: one pose per shape is needed "
            f"({short} is short by {abs(len(first) - len(second))})"
        )
    return list(zip(first, second))


def _mesh(data: Mapping, where: str, base_dir: Path | None) -> Mesh:
    if not isinstance(data, Mapping) or not isinstance(data.get("filename"), str):
        raise InvalidShapeError(f"{where}: a mesh needs a filename")
    uri = data["filename"]
    try:
        path = resolve_uri(uri, base_dir)
    except ManipulationError as exc:
        raise InvalidShapeError(f"{where}: {exc}") from None
    if not path.is_absolute():
        raise InvalidShapeError(
            f"{where}: mesh {shown(uri)} is a relative path: give an absolute path, a file:// or a package:// URI"
        )
    try:
        scale = tuple(float(v) for v in data.get("scale", [1, 1, 1]))
    except (TypeError, ValueError):
        raise InvalidShapeError(f"{where}: mesh scale must be 3 numbers") from None
    if len(scale) != 3:
        raise InvalidShapeError(f"{where}: mesh scale must be 3 numbers, got {len(scale)}")
    return Mesh(str(path), scale)


def collision_object_from_msg(data: Mapping, where: str, base_dir: Path | None = None) -> CollisionObject:
    """A validated CollisionObject from a moveit_msgs/CollisionObject mapping (primitives and mesh files).

    Meshes are loaded here, so an object that is accepted can be planned with; every problem
    raises InvalidShapeError naming the entry (`where`) and what is wrong.
    """
    if not isinstance(data, Mapping):
        raise InvalidShapeError(f"{where}: an object is a mapping, got {type(data).__name__}")
    oid = data.get("id")
    check_name(oid, f"{where}: object id")
    parts: list[tuple[Geometry, np.ndarray]] = []
    for i, (prim, pose) in enumerate(_paired(data, "primitives", "primitive_poses", where)):
        parts.append((_primitive(prim, f"{where}.primitives[{i}]"), _pose(pose, f"{where}.primitive_poses[{i}]")))
    for i, (mesh, pose) in enumerate(_paired(data, "mesh_files", "mesh_poses", where)):
        parts.append((_mesh(mesh, f"{where}.mesh_files[{i}]", base_dir), _pose(pose, f"{where}.mesh_poses[{i}]")))
    if not parts:
        raise InvalidShapeError(f"{where}: object {shown(oid)} has no primitives or meshes")
    # the object frame: its `pose` if given (newer MoveIt), else the first part's pose
    try:
        if "pose" in data:  # part poses are relative to it
            return make_object(oid, parts, _pose(data["pose"], f"{where}.pose"))
        origin = parts[0][1]
        inverse = np.linalg.inv(origin)
        return make_object(oid, [(g, inverse @ p) for g, p in parts], origin)
    except InvalidShapeError as exc:
        raise InvalidShapeError(f"{where}: {exc}") from None


@dataclass
class SceneDocument:
    """What a PlanningScene YAML holds: objects, a robot state and allowed pairs."""

    objects: list[CollisionObject]
    robot_state: dict[str, float]
    allowed_pairs: list[tuple[str, str]]


def load_planning_scene(path: str | Path) -> SceneDocument:
    """A moveit_msgs/PlanningScene YAML file (as MotionBenchMaker writes them)."""
    data = read_yaml(path) or {}
    world = (data.get("world") or {}).get("collision_objects") or []
    objects = [collision_object_from_msg(o, f"{path}: world.collision_objects[{i}]") for i, o in enumerate(world)]
    joint_state = (data.get("robot_state") or {}).get("joint_state") or {}
    state = dict(zip(joint_state.get("name", []), map(float, joint_state.get("position", []))))
    acm = data.get("allowed_collision_matrix") or {}
    names, rows = acm.get("entry_names") or [], acm.get("entry_values") or []
    pairs = [(names[i], names[j]) for i, row in enumerate(rows) for j, v in enumerate(row) if v and i < j]
    return SceneDocument(objects, state, pairs)


@dataclass
class JointGoalRequest:
    """A motion plan request with a start state and a joint-space goal."""

    group: str
    start: dict[str, float]
    goal: dict[str, float]
    planner_id: str
    planning_time: float


def load_joint_goal_request(path: str | Path) -> JointGoalRequest:
    """A moveit_msgs/MotionPlanRequest YAML file with joint constraints as its goal."""
    data = read_yaml(path) or {}
    start_js = (data.get("start_state") or {}).get("joint_state") or {}
    start = dict(zip(start_js.get("name", []), map(float, start_js.get("position", []))))
    goals = data.get("goal_constraints") or []
    if not goals or not goals[0].get("joint_constraints"):
        raise ConfigError(f"{path}: goal_constraints[0].joint_constraints is required")
    goal = {c["joint_name"]: float(c["position"]) for c in goals[0]["joint_constraints"]}
    return JointGoalRequest(
        str(data.get("group_name", "")),
        start,
        goal,
        str(data.get("planner_id", "")),
        float(data.get("allowed_planning_time", 1.0)),
    )
