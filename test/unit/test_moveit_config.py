"""A MoveIt config package as our cell (issue 36): the shipped UR3 package's SRDF groups, group states,
joint limits, kinematics and controllers; groups as joint lists and of subgroups, virtual joints; what is
read past is named; a bad package is refused naming what is wrong."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT, urdf_joint, urdf_link

from manipulation_framework.model.errors import ConfigError
from manipulation_framework.robot.config import build_robot
from manipulation_framework.robot.moveit_config import MoveItConfig, load_moveit_config
from manipulation_framework.robot.resources import resolve_uri

PACKAGE = ROOT / "config" / "moveit_configs" / "ur3_moveit_config"
UR3_URDF = "package://example-robot-data/robots/ur_description/urdf/ur3_robot.urdf"


def read(name: str):
    return yaml.safe_load((PACKAGE / "config" / name).read_text())


def ur3_config(**changes) -> MoveItConfig:
    """The parameters the UR3 package's launch files put on the parameter server."""
    values = {
        "urdf": resolve_uri(UR3_URDF, None).read_text(),
        "srdf": (PACKAGE / "config" / "ur3.srdf").read_text(),
        "kinematics": read("kinematics.yaml"),
        "planning": {**read("joint_limits.yaml"), **read("cartesian_limits.yaml")},
        "ompl": read("ompl_planning.yaml"),
        "controllers": read("simple_moveit_controllers.yaml")["controller_list"],
    }
    values.update(changes)
    return MoveItConfig(**values)


def test_the_shipped_ur3_package_becomes_a_cell_with_its_limits_targets_and_controllers(tmp_path):
    loaded = load_moveit_config(ur3_config(), tmp_path)
    robot = build_robot(loaded.cell, None, "ur3 package")
    group = robot.group("manipulator")
    assert (group.config.base_link, group.config.tip_link) == ("base_link", "tool0")
    assert loaded.named_targets["manipulator"]["up"] == [0.0, -1.5708, 0.0, -1.5708, 0.0, 0.0]
    assert np.allclose(group.preferred, [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])  # the SRDF's home
    assert np.allclose(group.chain.acceleration_limits, 4.0)  # joint_limits.yaml (URDF has none)
    assert loaded.planning == {"max_velocity_scaling_factor": 0.5, "max_acceleration_scaling_factor": 0.5}
    assert group.config.ik_timeout == pytest.approx(0.005)
    assert ("wrist_1_link", "wrist_3_link") in robot.disabled_collisions
    controller = loaded.controllers["manipulator_controller"]
    assert (controller.action, controller.joints) == (
        "manipulator_controller/follow_joint_trajectory",
        tuple(group.joint_names),
    )
    assert loaded.planner_configs["RRTConnect"] == ("geometric::RRTConnect", {"range": 0.0})
    assert loaded.initial_positions["elbow_joint"] == pytest.approx(1.5708)
    ignored = "\n".join(loaded.ignored)
    for key in (
        "kinematics_solver ",
        "projection_evaluator",
        "group endeffector",
        "end_effector moveit_ee",
        "cartesian_limits",
        "ompl_planning/endeffector",
    ):
        assert key in ignored
    assert "kinematics_solver_timeout" not in ignored


def test_joint_limits_override_the_urdf_velocities(tmp_path):
    planning = {"joint_limits": {"wrist_3_joint": {"has_velocity_limits": True, "max_velocity": 1.0}}}
    robot = build_robot(load_moveit_config(ur3_config(planning=planning), tmp_path).cell, None, "ur3")
    chain = robot.group("manipulator").chain
    assert chain.velocity_limits[-1] == pytest.approx(1.0)
    assert chain.velocity_limits[0] == pytest.approx(2.16)  # the URDF's where the file says nothing
    assert np.all(np.isinf(chain.acceleration_limits))


def two_arms_urdf() -> str:
    parts = [urdf_link("base", '<box size="0.2 0.2 0.1"/>', "0 0 0")]
    for side, y in (("l", 0.3), ("r", -0.3)):
        parts += [
            urdf_link(f"{side}1", '<cylinder radius="0.03" length="0.3"/>', "0 0 0.15"),
            urdf_link(f"{side}2", '<cylinder radius="0.03" length="0.3"/>', "0 0 0.15"),
            urdf_link(f"{side}_tip", '<sphere radius="0.02"/>', "0 0 0"),
            urdf_joint(f"{side}_j1", "revolute", "base", f"{side}1", f"0 {y} 0.1"),
            urdf_joint(f"{side}_j2", "revolute", f"{side}1", f"{side}2", "0 0 0.3", axis="0 1 0"),
            urdf_joint(f"{side}_fixed", "fixed", f"{side}2", f"{side}_tip", "0 0 0.3"),
        ]
    return '<robot name="duo">' + "".join(parts) + "</robot>"


SRDF = """<robot name="duo">
  <virtual_joint name="fixed_base" type="fixed" parent_frame="world" child_link="base"/>
  <group name="left"><joint name="fixed_base"/><joint name="l_j1"/><joint name="l_j2"/><joint name="l_fixed"/></group>
  <group name="right"><chain base_link="base" tip_link="r_tip"/></group>
  <group name="both"><group name="left"/><group name="right"/></group>
  <group name="hand"><link name="l_tip"/></group>
  <group_state name="ready" group="left"><joint name="l_j1" value="0.5"/><joint name="l_j2" value="0.2"/></group_state>
  <disable_collisions link1="l1" link2="base" reason="Adjacent"/>
</robot>"""


def test_groups_as_joint_lists_chains_and_subgroups_and_a_virtual_joint(tmp_path):
    loaded = load_moveit_config(MoveItConfig(two_arms_urdf(), SRDF), tmp_path)
    assert loaded.cell["move_groups"]["left"] == {
        "base_link": "base",
        "tip_link": "l_tip",
        "preferred_configuration": [0.5, 0.2],
    }
    assert loaded.cell["move_groups"]["both"] == {"groups": ["left", "right"]}
    assert loaded.cell["cell"]["world_link"] == "world"  # the virtual joint's parent frame
    robot = build_robot(loaded.cell, None, "duo")
    assert robot.model.root == "world" and robot.model.parent_joint("base") is not None
    assert robot.group("both").joint_names == ["l_j1", "l_j2", "r_j1", "r_j2"]
    assert any("group hand" in note for note in loaded.ignored)
    assert loaded.initial_positions == {"l_j1": 0.5, "l_j2": 0.2, "r_j1": 0.0, "r_j2": 0.0}
    floating = SRDF.replace('type="fixed"', 'type="floating"')
    assert any(
        "type floating" in n for n in load_moveit_config(MoveItConfig(two_arms_urdf(), floating), tmp_path).ignored
    )


@pytest.mark.parametrize(
    "change, words",
    [
        (
            {"planning": {"joint_limits": {"no_joint": {"has_velocity_limits": True, "max_velocity": 1.0}}}},
            "joint_limits/no_joint",
        ),
        (
            {"planning": {"joint_limits": {"elbow_joint": {"has_velocity_limits": True, "max_velocity": -1}}}},
            "max_velocity must be > 0",
        ),
        ({"planning": {"default_velocity_scaling_factor": 1.5}}, "within (0, 1]"),
        (
            {"srdf": "<robot name='ur3'><group name='hand'><link name='tool0'/></group></robot>"},
            "no group with a chain",
        ),
        (
            {
                "srdf": "<robot name='ur3'><group name='arm'><chain base_link='base_link' tip_link='tool0'/></group>"
                "<group_state name='x' group='arm'><joint name='elbow_joint' value='0'/></group_state></robot>"
            },
            "group_state x of group arm lacks",
        ),
        ({"srdf": "<robot"}, "malformed SRDF"),
        (
            {"controllers": [{"name": "c", "type": "JointPositionController", "joints": ["elbow_joint"]}]},
            "is not one of",
        ),
        ({"controllers": [{"name": "c", "type": "FollowJointTrajectory"}]}, "joints: a list"),
        ({"kinematics": {"manipulator": {"kinematics_solver_timeout": 0}}}, "kinematics_solver_timeout must be > 0"),
        ({"ompl": {"planner_configs": {"X": {"range": 1.0}}}}, "planner_configs/X: a mapping with a type"),
    ],
)
def test_a_bad_package_is_refused_naming_what_is_wrong(tmp_path, change, words):
    with pytest.raises(ConfigError, match=words.replace("(", r"\(").replace(")", r"\)").replace("]", r"\]")):
        load_moveit_config(ur3_config(**change), tmp_path)


def test_the_urdf_and_srdf_are_files_named_by_their_content(tmp_path):
    first = load_moveit_config(ur3_config(), tmp_path)
    again = load_moveit_config(ur3_config(), tmp_path)
    assert first.cell["cell"]["robot"] == again.cell["cell"]["robot"]
    assert len(list(Path(tmp_path).iterdir())) == 2
