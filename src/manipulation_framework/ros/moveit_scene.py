"""moveit_msgs collision objects as the planning scene takes them: primitives, planes and inline meshes,
each shape posed relative to the object's own pose (moveit_msgs 0.11), refused whole with the reason."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model.errors import InvalidObjectError, InvalidPoseError
from ..model.geometry import pose_to_matrix
from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere
from ..runtime.meshes import MeshLoadError, write_inline_mesh
from ..scene.objects import CollisionObject, make_object

#: shape_msgs/SolidPrimitive types and the dimensions each takes
BOX, SPHERE, CYLINDER, CONE = 1, 2, 3, 4
_DIMENSIONS = {BOX: 3, SPHERE: 1, CYLINDER: 2, CONE: 2}
_TYPE_NAMES = {BOX: "BOX", SPHERE: "SPHERE", CYLINDER: "CYLINDER", CONE: "CONE"}
#: m: a plane is a square this wide (the scene's largest size) and this thin, centred on the plane's
#: point nearest the object's origin (a robot crossing the plane crosses it)
PLANE_SIZE, PLANE_THICKNESS = 100.0, 0.001


def pose_matrix(pose, what: str) -> np.ndarray:
    """A geometry_msgs/Pose as a 4x4 transform; an all-zero quaternion is the identity, as MoveIt reads it
    in collision objects; InvalidObjectError naming `what` when it is not a pose."""
    p, q = pose.position, pose.orientation
    quaternion = (q.x, q.y, q.z, q.w)
    if quaternion == (0.0, 0.0, 0.0, 0.0):
        quaternion = (0.0, 0.0, 0.0, 1.0)
    try:
        return pose_to_matrix((p.x, p.y, p.z), quaternion)
    except InvalidPoseError as exc:
        raise InvalidObjectError(f"{what}: {exc}") from None


def primitive_shape(primitive, what: str) -> Geometry:
    """The shape of a shape_msgs/SolidPrimitive; a cone is held by the cylinder around it (never less)."""
    kind = primitive.type
    if kind not in _DIMENSIONS:
        raise InvalidObjectError(f"{what}: primitive type {kind} is not BOX (1), SPHERE (2), CYLINDER (3) or CONE (4)")
    dims = list(primitive.dimensions)
    if len(dims) != _DIMENSIONS[kind]:
        raise InvalidObjectError(f"{what}: a {_TYPE_NAMES[kind]} takes {_DIMENSIONS[kind]} dimensions, got {dims}")
    if kind == BOX:
        return Box(tuple(float(d) for d in dims))
    if kind == SPHERE:
        return Sphere(float(dims[0]))
    return Cylinder(radius=float(dims[1]), length=float(dims[0]))  # [height, radius], along z, centred


def plane_shape(plane, what: str) -> tuple[Geometry, np.ndarray]:
    """A shape_msgs/Plane (ax + by + cz + d = 0) as a thin square box and its pose in the plane's frame."""
    a, b, c, d = (float(x) for x in plane.coef)
    normal = np.array([a, b, c])
    length = float(np.linalg.norm(normal))
    if not np.isfinite([a, b, c, d]).all() or length < 1e-9:
        raise InvalidObjectError(f"{what}: plane coefficients {[a, b, c, d]} have no normal (a, b, c)")
    z = normal / length
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    pose[:3, 3] = -d / length * z
    return Box((PLANE_SIZE, PLANE_SIZE, PLANE_THICKNESS)), pose


def object_shapes(msg, mesh_folder: Path, what: str) -> list[tuple[Geometry, np.ndarray]]:
    """Every shape of a moveit_msgs/CollisionObject, posed in the object's frame (inline meshes written
    into `mesh_folder`); InvalidObjectError naming the first problem."""
    out: list[tuple[Geometry, np.ndarray]] = []
    for kind, shapes, poses in (
        ("primitive", msg.primitives, msg.primitive_poses),
        ("mesh", msg.meshes, msg.mesh_poses),
        ("plane", msg.planes, msg.plane_poses),
    ):
        if len(shapes) != len(poses):
            raise InvalidObjectError(f"{what}: {len(shapes)} {kind}s but {len(poses)} {kind}_poses")
        for i, (shape, pose) in enumerate(zip(shapes, poses)):
            where = f"{what}: {kind} {i}"
            local = pose_matrix(pose, where)
            if kind == "primitive":
                out.append((primitive_shape(shape, where), local))
            elif kind == "mesh":
                out.append((_mesh(shape, mesh_folder, where), local))
            else:
                box, offset = plane_shape(shape, where)
                out.append((box, local @ offset))
    return out


def _mesh(mesh, folder: Path, what: str) -> Mesh:
    vertices = [(v.x, v.y, v.z) for v in mesh.vertices]
    triangles = [tuple(t.vertex_indices) for t in mesh.triangles]
    try:
        return Mesh(write_inline_mesh(vertices, triangles, folder, what))
    except MeshLoadError as exc:
        raise InvalidObjectError(str(exc)) from None


def subframes_of(msg, what: str) -> dict[str, np.ndarray]:
    """A moveit_msgs/CollisionObject's subframes (poses in the object's frame), by name."""
    names, poses = list(msg.subframe_names), list(msg.subframe_poses)
    if len(names) != len(poses):
        raise InvalidObjectError(f"{what}: {len(names)} subframe_names but {len(poses)} subframe_poses")
    if len(set(names)) != len(names):
        raise InvalidObjectError(f"{what}: a subframe name is given twice in {names}")
    return {name: pose_matrix(p, f"{what}: subframe {name!r}") for name, p in zip(names, poses)}


def scene_object(msg, planning_from_frame: np.ndarray, mesh_folder: Path) -> CollisionObject:
    """The planning scene's object of a moveit_msgs/CollisionObject to ADD: its shapes and subframes, its pose
    in the planning frame (`planning_from_frame`: planning frame <- the message's header frame)."""
    what = f"collision object {msg.id!r}"
    shapes = object_shapes(msg, mesh_folder, what)
    pose = planning_from_frame @ pose_matrix(msg.pose, f"{what}: pose")
    return make_object(msg.id, shapes, pose, subframes_of(msg, what))
