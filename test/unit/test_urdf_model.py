"""URDF parsing: structure, limits, collision geometry, URI resolution, and every malformed input."""

import math
from pathlib import Path

import pytest

from manipulation_framework.model.errors import ChainError, RobotModelError, UnknownLinkError
from manipulation_framework.robot.resources import resolve_uri
from manipulation_framework.robot.urdf_model import Box, Cylinder, Mesh, Sphere, load_urdf, parse_urdf


def test_ur10_structure(ur10_model):
    actuated = [j.name for j in ur10_model.joints.values() if j.actuated]
    assert actuated == [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ]
    elbow = ur10_model.joints["elbow_joint"].limits
    assert elbow.lower == pytest.approx(-math.pi) and elbow.upper == pytest.approx(math.pi)
    assert elbow.velocity == pytest.approx(3.15)
    assert ur10_model.root == "world"


def test_collision_meshes_resolve_to_existing_files(ur10_model):
    meshes = [c.geometry for link in ur10_model.links.values() for c in link.collisions if isinstance(c.geometry, Mesh)]
    assert len(meshes) >= 6
    assert all(Path(m.filename).is_file() for m in meshes)


def test_gripper_primitives_and_mimic(ur10_cell):
    model = ur10_cell.model
    shapes = [type(c.geometry) for c in model.link("gripper_base_link").collisions]
    assert shapes == [Cylinder, Box]
    right = model.joints["gripper_right_finger_joint"]
    assert right.mimic is not None and right.mimic.joint == "gripper_finger_joint"
    assert not right.actuated


def _robot(body: str) -> str:
    return f'<robot name="r">{body}</robot>'


def _mesh_link(name: str, filename: str, extra: str = "") -> str:
    return (
        f'<link name="{name}"><collision><geometry><mesh filename="{filename}"{extra}/></geometry></collision></link>'
    )


def _joint(jtype: str, inner: str = "") -> str:
    """Links a and b joined by one joint."""
    joint = f'<joint name="j" type="{jtype}">{inner}<parent link="a"/><child link="b"/></joint>'
    return _robot(f'<link name="a"/><link name="b"/>{joint}')


def test_sphere_and_file_uri(tmp_path):
    mesh = tmp_path / "part.stl"
    mesh.write_text("solid x\nendsolid x\n")
    model = parse_urdf(
        _robot(
            '<link name="a"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>'
            + _mesh_link("b", f"file://{mesh}", ' scale="2 2 2"')
            + '<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 2"/></joint>'
        )
    )
    assert isinstance(model.link("a").collisions[0].geometry, Sphere)
    geom = model.link("b").collisions[0].geometry
    assert geom.filename == str(mesh) and geom.scale == (2.0, 2.0, 2.0)
    assert model.joints["j"].axis.tolist() == [0.0, 0.0, 1.0]  # normalised
    assert math.isinf(model.joints["j"].limits.upper)


def test_package_uri_of_this_package():
    path = resolve_uri("package://manipulation_framework/config/tools/parallel_gripper_2f140.urdf")
    assert path.is_file()


@pytest.mark.parametrize(
    "xml, fragment",
    [
        ("", "empty"),
        ("<robot name='r'><link name='a'>", "malformed"),
        ("<robt/>", "expected <robot>"),
        (_robot('<link name="a"/><link name="a"/>'), "defined twice"),
        (
            _robot('<link name="a"/><joint name="j" type="fixed"><parent link="a"/><child link="zz"/></joint>'),
            "unknown link 'zz'",
        ),
        (_robot('<link name="a"/><link name="b"/>'), "exactly one root"),
        (_joint("revolute"), "needs <limit"),
        (_joint("hinge"), "unknown type"),
        (_robot('<link name="a"><collision><geometry><cone/></geometry></collision></link>'), "unknown geometry"),
        (_robot(_mesh_link("a", "package://no_such_pkg/m.stl")), "no_such_pkg"),
        (_robot(_mesh_link("a", "/nonexistent/m.stl")), "does not exist"),
        (_joint("fixed", '<origin xyz="0 nan 0"/>'), "finite"),
        (_joint("revolute", '<limit lower="1" upper="0" velocity="1" effort="1"/>'), "lower limit"),
        (_joint("revolute", '<axis xyz="0 0 0"/><limit lower="0" upper="1" velocity="1" effort="1"/>'), "axis is zero"),
    ],
)
def test_malformed_urdf_is_a_clear_error(xml, fragment):
    with pytest.raises(RobotModelError, match=fragment):
        parse_urdf(xml)


def test_missing_urdf_file():
    with pytest.raises(RobotModelError, match="cannot read URDF"):
        load_urdf("/nonexistent/robot.urdf")


def test_unknown_link_and_non_chain(ur10_model):
    with pytest.raises(UnknownLinkError, match="no_link"):
        ur10_model.chain("base_link", "no_link")
    with pytest.raises(ChainError, match="not a chain"):
        ur10_model.chain("tool0", "base_link")
    with pytest.raises(ChainError, match="not rigid"):
        ur10_model.fixed_transform("base_link", "tool0")
