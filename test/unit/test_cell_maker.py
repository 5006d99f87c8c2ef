"""make_cell (cell_maker/): what it infers of a robot and its gripper, that the shipped UR5 and Panda
cells are exactly what it writes, that what it writes runs its mission, and its refusals."""

import numpy as np
import pytest
from conftest import ROOT

from manipulation_framework.actions.mission import parse_mission, run_mission
from manipulation_framework.cell_maker import main
from manipulation_framework.cell_maker.inference import finger_joints, gripper_of, hand_link, tcp_of
from manipulation_framework.cell_maker.writer import Request, make
from manipulation_framework.model.errors import ConfigError
from manipulation_framework.model.yaml_file import parse_yaml, read_yaml
from manipulation_framework.robot.config import load_robot
from manipulation_framework.testing import SimStack

UR5 = "package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
PANDA = "package://example-robot-data/robots/panda_description/urdf/panda.urdf"
PANDA_SRDF = "package://example-robot-data/robots/panda_description/srdf/panda.srdf"
TWO_FINGER = "package://manipulation_framework/config/tools/two_finger_gripper.urdf"
FILES = ("cell.yaml", "sim.yaml", "skills.yaml", "actions.yaml", "world.yaml", "mission.yaml")
#: how each shipped cell was made: `make_cell <args> --out config/cells/<name>`
SHIPPED = {
    "ur5": [UR5, "--tool", TWO_FINGER, "--tool-parent", "tool0", "--group", "manipulator"],
    "panda": [PANDA, PANDA_SRDF, "--group", "panda_arm"],
}


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_the_shipped_cells_are_what_make_cell_writes_with_no_edit(name, tmp_path, capsys):
    assert main([*SHIPPED[name], "--out", str(tmp_path / name)]) == 0
    assert f"cell {name!r}" in capsys.readouterr().out
    for file in FILES + (("tcp.urdf",) if name == "ur5" else ()):
        assert (tmp_path / name / file).read_text() == (ROOT / "config" / "cells" / name / file).read_text(), file


def test_two_independent_fingers_closing_across_the_flange_get_a_tcp_between_their_tips(tmp_path):
    made = make(Request(UR5, out=tmp_path, tool=TWO_FINGER, tool_parent="tool0"))
    g = made.gripper
    assert g.joints == ("tfg_left_finger_joint", "tfg_right_finger_joint")
    assert g.finger_links == ("tfg_left_finger", "tfg_right_finger")
    assert g.tcp_link == "tfg_base_link_tcp" and g.hand_link == "tfg_base_link"
    np.testing.assert_allclose(g.tcp_in_hand[:3, 3], [0.0, 0.0, 0.13], atol=1e-9)  # 2 cm in from the tips
    # the TCP is made with x along the fingers' motion (the hand's y) and z out of the hand
    np.testing.assert_allclose(g.tcp_in_hand[:3, :3] @ g.closing_axis, [0.0, 1.0, 0.0], atol=1e-9)
    assert g.closing_axis == (1.0, 0.0, 0.0) and g.approach_axis == (0.0, 0.0, 1.0)
    assert (g.scale, g.offset, g.min_opening, g.max_opening) == (2.0, 0.0, 0.0, 0.085)
    assert made.arm.joints[0] == "shoulder_pan_joint" and made.arm.name == "arm"
    assert "collides" in made.home_source  # a UR at zero reaches into the table: home is made above it
    sim = parse_yaml(made.files["sim.yaml"]).data["sim"]
    assert sim["controllers"]["gripper_controller"]["joints"] == list(g.joints)


def test_a_mimic_hand_closing_along_y_keeps_its_srdf_tcp_and_home(tmp_path):
    made = make(Request(PANDA, PANDA_SRDF, out=tmp_path))
    g = made.gripper
    assert g.joints == ("panda_finger_joint1",) and g.tcp_link == "panda_hand_tcp" and g.tcp_in_hand is None
    assert g.closing_axis == (0.0, 1.0, 0.0) and g.approach_axis == (0.0, 0.0, 1.0)
    assert g.scale == 2.0 and g.offset == 0.0 and 0.079 <= g.max_opening <= 0.08
    assert made.arm.name == "arm" and made.arm.tip_link == "panda_link7"  # the SRDF's group of those joints
    assert made.home_source == "the SRDF's group_state 'default'"
    np.testing.assert_allclose(made.home, [0, -0.785398, 0, -2.35619, 0, 1.5707, 0.785398])


def test_the_ur10_grippers_region_is_what_its_hand_written_simulation_says():
    """The inference reproduces the UR10 cell's hand-tuned gripper (config/cells/ur10/sim.yaml)."""
    model = load_robot(ROOT / "config" / "cells" / "ur10" / "cell.yaml").model
    fingers = finger_joints(model, None, None)
    g = gripper_of(model, fingers, tcp_of(model, hand_link(model, fingers), None, None))
    shipped = read_yaml(ROOT / "config" / "cells" / "ur10" / "sim.yaml")["sim"]["gripper"]
    assert g.tcp_link == "gripper_tcp" and g.joints == ("gripper_finger_joint",)
    assert list(g.closing_axis) == shipped["closing_axis"] and list(g.approach_axis) == shipped["approach_axis"]
    np.testing.assert_allclose(g.reach, shipped["reach"], atol=1e-9)
    np.testing.assert_allclose(g.depth, shipped["depth"], atol=1e-9)
    assert g.scale == 2.0 and g.max_opening == 0.14


def test_bad_fingers_and_a_robot_without_a_hand_are_refused_by_name(tmp_path, capsys):
    with pytest.raises(ConfigError, match=r"--fingers: no joint 'ghost_joint' in the cell"):
        make(Request(UR5, out=tmp_path, tool=TWO_FINGER, tool_parent="tool0", fingers=["ghost_joint"]))
    with pytest.raises(ConfigError, match=r"no finger joints found .* name them with --fingers"):
        make(Request(UR5, out=tmp_path))
    with pytest.raises(ConfigError, match=r"--tool-parent: the link the tool is mounted on is required"):
        make(Request(UR5, out=tmp_path, tool=TWO_FINGER))
    assert not list(tmp_path.iterdir())  # nothing written
    assert main([UR5, "--out", str(tmp_path / "x")]) == 1
    assert "make_cell: no finger joints found" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_a_made_cell_runs_its_mission_in_the_simulated_cell(name):
    folder = ROOT / "config" / "cells" / name
    stack = SimStack.of_cell(folder)
    try:
        steps = parse_mission(read_yaml(folder / "mission.yaml")["mission"])
        report = run_mission(steps, lambda action, params: stack.actions.run(action, params))
        assert report.ok, report.table() + "\n" + report.message
        placed = [r.slot for r in report.records if r.action == "place"]
        assert sorted(placed) == ["tray_0", "tray_1", "tray_2"]
        held = stack.cell.world.held()
        assert held is None
        for obj in stack.cell.world.objects():  # the simulated cubes lie where the world model has them
            model = stack.world.snapshot().objects[obj.name]
            assert np.linalg.norm(obj.pose[:3, 3] - model.pose[:3, 3]) < 0.01, obj.name
    finally:
        stack.close()
