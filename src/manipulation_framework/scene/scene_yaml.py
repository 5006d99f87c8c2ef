"""Scenes from YAML: moveit_msgs/PlanningScene documents (MotionBenchMaker) and our own format."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.errors import ConfigError
from ..model.geometry import pose_to_matrix
from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere
from ..model.yaml_file import read_yaml
from ..robot.resources import resolve_uri
from .objects import CollisionObject, make_object


def _pose(data: Mapping, where: str) -> np.ndarray:
    try:
        return pose_to_matrix(data.get("position", [0, 0, 0]), data.get("orientation", [0, 0, 0, 1]))
    except (AttributeError, ValueError) as exc:
        raise ConfigError(f"{where}: invalid pose {data!r}: {exc}") from None


def _primitive(data: Mapping, where: str) -> Geometry:
    kind, dims = str(data.get("type", "")).lower(), list(data.get("dimensions", []))
    # shape_msgs/SolidPrimitive: box [x, y, z], sphere [r], cylinder [height, radius]
    expected = {"box": 3, "sphere": 1, "cylinder": 2}
    if kind not in expected:
        raise ConfigError(f"{where}: unknown primitive type {kind!r} (known: {sorted(expected)})")
    if len(dims) != expected[kind]:
        raise ConfigError(f"{where}: a {kind} needs {expected[kind]} dimensions, got {dims}")
    if kind == "box":
        return Box(tuple(float(d) for d in dims))
    if kind == "sphere":
        return Sphere(float(dims[0]))
    return Cylinder(radius=float(dims[1]), length=float(dims[0]))


def collision_object_from_msg(data: Mapping, where: str, base_dir: Path | None = None) -> CollisionObject:
    """A CollisionObject from a moveit_msgs/CollisionObject mapping (primitives and mesh files)."""
    oid = data.get("id")
    parts: list[tuple[Geometry, np.ndarray]] = []
    for i, (prim, pose) in enumerate(zip(data.get("primitives") or [], data.get("primitive_poses") or [])):
        parts.append((_primitive(prim, f"{where}.primitives[{i}]"), _pose(pose, f"{where}.primitive_poses[{i}]")))
    for i, (mesh, pose) in enumerate(zip(data.get("mesh_files") or [], data.get("mesh_poses") or [])):
        path = resolve_uri(mesh["filename"], base_dir)
        scale = tuple(float(s) for s in mesh.get("scale", [1, 1, 1]))
        parts.append((Mesh(str(path), scale), _pose(pose, f"{where}.mesh_poses[{i}]")))
    if not parts:
        raise ConfigError(f"{where}: object {oid!r} has no primitives or meshes")
    # the object frame: its `pose` if given (newer MoveIt), else the first part's pose
    if "pose" in data:  # part poses are relative to it
        return make_object(str(oid), parts, _pose(data["pose"], f"{where}.pose"))
    origin = parts[0][1]
    inverse = np.linalg.inv(origin)
    return make_object(str(oid), [(g, inverse @ p) for g, p in parts], origin)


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
