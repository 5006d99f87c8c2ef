"""Cell composition and cell YAML: placement of parts, and configuration errors naming the key."""

import copy

import numpy as np
import pytest
import yaml
from conftest import ROOT

from manipulation_framework.model.errors import ConfigError, RobotModelError, UnknownGroupError
from manipulation_framework.robot.cell import compose_cell, parse_cell
from manipulation_framework.robot.chain import KinematicChain
from manipulation_framework.robot.config import build_robot, load_robot
from manipulation_framework.robot.urdf_model import Box, parse_urdf

CELL_FILE = ROOT / "config" / "cells" / "ur10_cell.yaml"


@pytest.fixture
def cell_doc():
    return yaml.safe_load(CELL_FILE.read_text())


def test_composed_cell_places_robot_table_and_gripper(ur10_cell):
    model = ur10_cell.model
    assert model.root == "world"
    assert np.allclose(model.rigid_transform("world", "base_link")[:3, 3], [0, 0, 0.8])
    table = model.link("table").collisions[0]
    assert isinstance(table.geometry, Box) and table.geometry.size == (1.6, 1.2, 0.8)
    assert np.allclose(model.rigid_transform("world", "table")[:3, 3], [0, 0, 0.4])
    tcp = model.rigid_transform("tool0", "gripper_tcp")
    assert np.allclose(tcp[:3, 3], [0, 0, 0.2])
    # the composed text is valid URDF on its own (it becomes robot_description)
    again = parse_urdf(ur10_cell.urdf)
    assert set(again.links) == set(model.links)


def test_group_ends_at_the_tcp(ur10_cell):
    group = ur10_cell.group("manipulator")
    flange = KinematicChain(ur10_cell.model, "base_link", "tool0")
    q = np.array([0.1, -1.2, 1.3, -1.4, -1.5, 0.6])
    expected = flange.fk(q) @ ur10_cell.model.fixed_transform("tool0", "gripper_tcp")
    assert np.allclose(group.fk(q), expected)
    assert group.end_link == "gripper_tcp"


def test_unknown_group(ur10_cell):
    with pytest.raises(UnknownGroupError, match="unknown move group 'arm'.*manipulator"):
        ur10_cell.group("arm")


@pytest.mark.parametrize(
    "edit, fragment",
    [
        (lambda d: d["move_groups"]["manipulator"].update(tip_lnk="x"), "unknown key.*tip_lnk"),
        (lambda d: d["move_groups"]["manipulator"].pop("base_link"), "base_link: a link name is required"),
        (lambda d: d["move_groups"]["manipulator"].update(tip_link="nowhere"), "manipulator.*nowhere"),
        (
            lambda d: d["move_groups"]["manipulator"].update(preferred_configuration=[9, 0, 0, 0, 0, 0]),
            "outside the joint limits",
        ),
        (lambda d: d["move_groups"]["manipulator"].update(joint_weights=[1, 1]), "joint_weights needs 6"),
        (lambda d: d["move_groups"]["manipulator"].update(ik_solver="magic"), "unknown IK solver 'magic'"),
        (lambda d: d["move_groups"]["manipulator"].update(tool_link="gripper_left_finger"), "not rigid"),
        (lambda d: d.pop("move_groups"), "at least one move group"),
        (lambda d: d["cell"].pop("robot"), "cell.robot: required"),
        (lambda d: d["cell"]["fixtures"][0].update(box=[1, -1, 1]), r"fixtures\[0\].box: dimensions must be positive"),
        (lambda d: d["cell"]["fixtures"][0].update(sphere=0.3), r"fixtures\[0\]: give exactly one"),
        (lambda d: d["cell"]["robot"].update(xyz=[0, 0]), "robot.xyz: expected a list of 3"),
    ],
)
def test_invalid_cell_configuration_names_the_key(cell_doc, edit, fragment):
    doc = copy.deepcopy(cell_doc)
    edit(doc)
    with pytest.raises(ConfigError, match=fragment):
        build_robot(doc, CELL_FILE.parent, str(CELL_FILE))


def test_name_clash_between_parts(cell_doc):
    doc = copy.deepcopy(cell_doc)
    doc["cell"]["fixtures"].append({"name": "tool0", "parent": "world", "box": [0.1, 0.1, 0.1]})
    with pytest.raises(RobotModelError, match="tool0.*already exists"):
        build_robot(doc, CELL_FILE.parent, str(CELL_FILE))


def test_missing_and_invalid_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read cell file"):
        load_robot(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("cell: [unclosed\n")
    with pytest.raises(ConfigError, match="invalid YAML"):
        load_robot(bad)


def test_part_without_world_link_gets_a_mount_joint(tmp_path):
    tool = tmp_path / "tool.urdf"
    tool.write_text(
        '<robot name="t"><link name="t_base"/><link name="t_tip"/>'
        '<joint name="tj" type="fixed"><parent link="t_base"/><child link="t_tip"/>'
        '<origin xyz="0 0 0.1"/></joint></robot>'
    )
    config = parse_cell({"robot": {"urdf": str(tool), "parent": "world", "xyz": [1, 2, 3], "rpy": [0, 0, 1.0]}})
    model = parse_urdf(compose_cell(config))
    T = model.rigid_transform("world", "t_tip")
    assert np.allclose(T[:3, 3], [1, 2, 3.1])
