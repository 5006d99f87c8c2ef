"""MoveIt's collision objects as the planning scene takes them (issue 36): primitives, planes and inline
meshes posed relative to the object's pose, a cone held by its cylinder; a bad one refused whole."""

import numpy as np
import pytest
from geometry_msgs.msg import Point, Pose
from moveit_msgs.msg import CollisionObject as MoveItObject
from shape_msgs.msg import Mesh, MeshTriangle, Plane, SolidPrimitive

from manipulation_framework.model.errors import InvalidObjectError
from manipulation_framework.model.geometry import transform
from manipulation_framework.model.shapes import Box, Cylinder
from manipulation_framework.model.shapes import Mesh as MeshShape
from manipulation_framework.ros.moveit_scene import PLANE_SIZE, scene_object
from manipulation_framework.runtime.meshes import load_mesh


def pose(x=0.0, y=0.0, z=0.0, w=1.0, qz=0.0) -> Pose:
    p = Pose()
    p.position.x, p.position.y, p.position.z = x, y, z
    p.orientation.z, p.orientation.w = qz, w
    return p


def tetrahedron(index: int = 3) -> Mesh:
    points = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0, 0.1)]
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, index)]
    return Mesh(triangles=[MeshTriangle(vertex_indices=f) for f in faces], vertices=[Point(*p) for p in points])


def test_an_object_of_a_box_a_mesh_a_cone_and_a_plane_lands_where_moveit_puts_it(tmp_path):
    msg = MoveItObject(id="fixture", operation=MoveItObject.ADD)
    msg.header.frame_id = "world"
    msg.pose = pose(0.5, 0.0, 0.2, w=np.cos(np.pi / 4), qz=np.sin(np.pi / 4))  # turned 90 degrees about z
    msg.primitives = [
        SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.2, 0.1, 0.05]),
        SolidPrimitive(type=SolidPrimitive.CONE, dimensions=[0.3, 0.05]),
    ]
    msg.primitive_poses = [pose(0.1), pose(z=0.5, w=0.0)]  # an all-zero quaternion: the identity, as MoveIt
    msg.primitive_poses[1].orientation.w = 0.0
    msg.meshes, msg.mesh_poses = [tetrahedron()], [pose()]
    msg.planes, msg.plane_poses = [Plane(coef=[0.0, 0.0, 1.0, 0.2])], [pose()]  # z = -0.2 in the object's frame
    world_to_planning = transform(None, (0.0, 0.0, -0.1))
    obj = scene_object(msg, world_to_planning, tmp_path)
    (box, box_pose), (cone, cone_pose), (mesh, _), (plane, plane_pose) = obj.shapes
    assert box == Box((0.2, 0.1, 0.05)) and cone == Cylinder(radius=0.05, length=0.3)
    assert np.allclose((obj.pose @ box_pose)[:3, 3], [0.5, 0.1, 0.1])  # the shape offset turned with the object
    assert np.allclose((obj.pose @ cone_pose)[:3, 3], [0.5, 0.0, 0.6])
    assert isinstance(mesh, MeshShape) and load_mesh(mesh.filename).triangles.shape == (4, 3)
    assert plane.size == (PLANE_SIZE, PLANE_SIZE, 0.001) and np.allclose((obj.pose @ plane_pose)[:3, 3], [0.5, 0, -0.1])


@pytest.mark.parametrize(
    "change, message",
    [
        (
            lambda m: m.meshes.__setitem__(0, tetrahedron(index=9)),
            r"mesh 0: triangle 3 has vertex index 9 out of range",
        ),
        (lambda m: m.primitive_poses.append(pose()), r"1 primitives but 2 primitive_poses"),
        (
            lambda m: m.primitives.__setitem__(0, SolidPrimitive(type=1, dimensions=[0.1])),
            r"primitive 0: a BOX takes 3 dimensions, got \[0.1\]",
        ),
        (
            lambda m: m.primitives.__setitem__(0, SolidPrimitive(type=7, dimensions=[0.1])),
            r"primitive 0: primitive type 7 is not BOX",
        ),
        (lambda m: setattr(m.primitive_poses[0].position, "x", float("nan")), r"primitive 0: position has NaN or inf"),
        (lambda m: setattr(m.pose.orientation, "x", float("inf")), r"pose: .*(NaN|inf|quaternion)"),
        (
            lambda m: m.planes.append(Plane(coef=[0.0, 0.0, 0.0, 1.0])) or m.plane_poses.append(pose()),
            r"plane 0: plane coefficients \[0.0, 0.0, 0.0, 1.0\] have no normal",
        ),
    ],
)
def test_a_bad_collision_object_is_refused_naming_what_is_wrong(tmp_path, change, message):
    msg = MoveItObject(id="bad", operation=MoveItObject.ADD, pose=pose())
    msg.primitives, msg.primitive_poses = (
        [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.1, 0.1, 0.1])],
        [pose()],
    )
    msg.meshes, msg.mesh_poses = [tetrahedron()], [pose()]
    change(msg)
    with pytest.raises(InvalidObjectError, match=r"collision object 'bad': " + message):
        scene_object(msg, np.eye(4), tmp_path)
