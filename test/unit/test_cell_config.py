"""Cell composition and cell YAML: placement of parts, and configuration errors naming the key."""

import copy
import xml.etree.ElementTree as ET
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
import pytest
import yaml
from conftest import ROOT

from manipulation_framework.model.errors import ConfigError, RobotModelError, UnknownGroupError
from manipulation_framework.robot.cell import compose_cell, parse_cell
from manipulation_framework.robot.chain import KinematicChain
from manipulation_framework.robot.config import build_robot, load_robot
from manipulation_framework.robot.urdf_model import Box, parse_urdf

CELL_FILE = ROOT / "config" / "cells" / "ur10" / "cell.yaml"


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
        (lambda d: d["cell"].pop("robot"), "cell: give robot .* or robots"),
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
    with pytest.raises(ConfigError, match="not valid YAML"):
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


# ---- SRDF of a part: the `srdf:` key, the <pkg>/srdf/<urdf stem>.srdf convention, `srdf: false` ----------


def _arm_urdf(root: str = "r_base") -> str:
    """A two-link arm with collision boxes; `root` 'world' gives it its own world link."""
    box = '<collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>'
    world = '<link name="world"/><joint name="r_fix" type="fixed"><parent link="world"/><child link="r_base"/></joint>'
    return (
        '<robot name="r">'
        + (world if root == "world" else "")
        + f'<link name="r_base">{box}</link><link name="r_link1">{box}</link><link name="r_link2">{box}</link>'
        '<joint name="r_j1" type="revolute"><parent link="r_base"/><child link="r_link1"/><origin xyz="0 0 0.2"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>'
        '<joint name="r_j2" type="revolute"><parent link="r_link1"/><child link="r_link2"/><origin xyz="0 0 0.2"/>'
        '<axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>'
    )


def _srdf(*pairs: tuple[str, str]) -> str:
    body = "".join(f'<disable_collisions link1="{a}" link2="{b}" reason="Never"/>' for a, b in pairs)
    return f'<?xml version="1.0"?><robot name="r">{body}</robot>'


@pytest.fixture
def arm_package(tmp_path):
    """tmp/r_description/{urdf/r.urdf, srdf/r.srdf} (the convention's layout) and a cell YAML next to it."""
    package = tmp_path / "r_description"
    (package / "urdf").mkdir(parents=True)
    (package / "srdf").mkdir()
    (package / "urdf" / "r.urdf").write_text(_arm_urdf())
    (package / "srdf" / "r.srdf").write_text(_srdf(("r_base", "r_link2")))
    return package


def _cell_file(folder, robot: dict, **extra) -> object:
    doc = {
        "cell": {"name": "rc", "robot": {"parent": "world", **robot}, **extra},
        "move_groups": {"arm": {"base_link": "r_base", "tip_link": "r_link2"}},
    }
    path = folder / "rc.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_srdf_found_next_to_the_urdf_by_convention(arm_package, caplog):
    caplog.set_level("INFO", logger="manipulation_framework.robot.cell")
    robot = load_robot(_cell_file(arm_package.parent, {"urdf": "r_description/urdf/r.urdf"}))
    assert [(s.path, s.explicit) for s in robot.srdfs] == [(arm_package / "srdf" / "r.srdf", False)]
    assert robot.disabled_collisions == {("r_base", "r_link2")}
    assert "found next to the URDF" in caplog.text and "r.srdf" in caplog.text


def test_srdf_key_relative_to_the_cell_file_overrides_the_convention(arm_package):
    (arm_package.parent / "mine.srdf").write_text(_srdf(("r_link1", "r_link2"), ("r_base", "r_link1")))
    robot = load_robot(_cell_file(arm_package.parent, {"urdf": "r_description/urdf/r.urdf", "srdf": "mine.srdf"}))
    assert [(s.path.name, s.explicit) for s in robot.srdfs] == [("mine.srdf", True)]
    assert robot.disabled_collisions == {("r_link1", "r_link2"), ("r_base", "r_link1")}


def test_srdf_false_ignores_the_conventional_one(arm_package):
    robot = load_robot(_cell_file(arm_package.parent, {"urdf": "r_description/urdf/r.urdf", "srdf": False}))
    assert robot.srdfs == () and robot.disabled_collisions == frozenset()


def test_no_srdf_anywhere_is_not_an_error(tmp_path, caplog):
    caplog.set_level("INFO", logger="manipulation_framework.robot.cell")
    (tmp_path / "r.urdf").write_text(_arm_urdf())
    robot = load_robot(_cell_file(tmp_path, {"urdf": "r.urdf"}))
    assert robot.srdfs == ()
    assert "no SRDF" in caplog.text


def test_tool_srdf_key_and_file_uri(arm_package, tmp_path):
    tool = tmp_path / "tool.urdf"
    box = '<collision><geometry><box size="0.05 0.05 0.05"/></geometry></collision>'
    tool.write_text(f'<robot name="t"><link name="t_base">{box}</link></robot>')
    (tmp_path / "tool.srdf").write_text(_srdf(("t_base", "r_link1")))
    tools = [{"urdf": str(tool), "parent": "r_link2", "srdf": (tmp_path / "tool.srdf").as_uri()}]
    robot = load_robot(_cell_file(arm_package.parent, {"urdf": "r_description/urdf/r.urdf"}, tools=tools))
    assert [s.path.name for s in robot.srdfs] == ["r.srdf", "tool.srdf"]
    assert robot.disabled_collisions == {("r_base", "r_link2"), ("t_base", "r_link1")}


def test_srdf_of_a_part_with_its_own_world_is_renamed_to_the_mount(tmp_path):
    (tmp_path / "r.urdf").write_text(_arm_urdf(root="world"))
    (tmp_path / "r.srdf").write_text(_srdf(("world", "r_link1")))
    fixtures = [{"name": "table", "parent": "world", "box": [1.0, 1.0, 0.1]}]
    path = _cell_file(tmp_path, {"urdf": "r.urdf", "srdf": "r.srdf", "parent": "table"}, fixtures=fixtures)
    robot = load_robot(path)
    assert robot.model.parent_joint("r_base").parent == "table"
    assert robot.disabled_collisions == {("table", "r_link1")}


def test_srdf_pair_naming_an_absent_link_is_warned_and_dropped(tmp_path, caplog):
    (tmp_path / "r.urdf").write_text(_arm_urdf())
    (tmp_path / "r.srdf").write_text(_srdf(("r_base", "r_link2"), ("r_link1", "ghost")))
    robot = load_robot(_cell_file(tmp_path, {"urdf": "r.urdf", "srdf": "r.srdf"}))
    assert robot.disabled_collisions == {("r_base", "r_link2")}
    warnings = [r for r in caplog.records if r.levelname == "WARNING"]
    assert len(warnings) == 1 and "r_link1-ghost" in warnings[0].getMessage()


@pytest.mark.parametrize(
    "srdf, content, fragment",
    [
        (
            "missing.srdf",
            None,
            r"rc\.yaml:\d+:\d+: cell\.robot\.srdf: 'missing\.srdf' \(.*missing\.srdf\): cannot read",
        ),
        ("bad.srdf", "<robot><disable_collisions", r"cell\.robot\.srdf: 'bad\.srdf'.*malformed SRDF XML"),
        ("half.srdf", '<robot><disable_collisions link1="r_base"/></robot>', r"#0: link1 and link2 are required"),
        ("package://no_such_pkg/r.srdf", None, r"cell\.robot\.srdf: .*package 'no_such_pkg' not found"),
        (3, None, r"cell\.robot\.srdf: expected an SRDF path.*got 3"),
        ("", None, r"cell\.robot\.srdf: expected an SRDF path"),
        (None, None, r"cell\.robot: unknown key\(s\) \['srfd'\]"),
    ],
)
def test_bad_srdf_key_names_file_key_and_reason(tmp_path, srdf, content, fragment):
    (tmp_path / "r.urdf").write_text(_arm_urdf())
    if content is not None:
        (tmp_path / srdf).write_text(content)
    part = {"urdf": "r.urdf", "srdf": srdf} if srdf is not None else {"urdf": "r.urdf", "srfd": "r.srdf"}
    with pytest.raises(ConfigError, match=fragment):
        load_robot(_cell_file(tmp_path, part))


def test_malformed_conventional_srdf_says_where_it_was_found(arm_package):
    (arm_package / "srdf" / "r.srdf").write_text("<robot>")
    with pytest.raises(ConfigError, match=r"cell\.robot \(SRDF found next to the URDF; srdf: false ignores it\)"):
        load_robot(_cell_file(arm_package.parent, {"urdf": "r_description/urdf/r.urdf"}))


def test_composed_meshes_are_file_uris(ur10_cell):
    meshes = [m.get("filename") for m in ET.fromstring(ur10_cell.urdf).iter("mesh")]
    assert meshes and all(m.startswith("file:///") for m in meshes)
    assert all(Path(unquote(urlparse(m).path)).is_file() for m in meshes)


def _two_robots(folder, prefixes: tuple[str, str], mimic: bool = False):
    urdf = _arm_urdf(root="world")
    if mimic:  # a second joint that mimics the first: its reference is renamed too
        urdf = urdf.replace(
            '<axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>',
            '<axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/><mimic joint="r_j1"/></joint>',
        )
    (folder / "r.urdf").write_text(urdf)
    (folder / "r.srdf").write_text(_srdf(("r_base", "r_link2"), ("world", "r_link1")))
    robots = [
        {"urdf": "r.urdf", "srdf": "r.srdf", "parent": "world", "xyz": [0.0, y, 0.0], **({"prefix": p} if p else {})}
        for p, y in zip(prefixes, (0.5, -0.5))
    ]
    doc = {
        "cell": {"name": "two", "robots": robots},
        "move_groups": {
            f"{p}arm": {"base_link": f"{p}r_base", "tip_link": f"{p}r_link1"} for p in prefixes if p is not None
        },
    }
    path = folder / "two.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_robots_mounted_with_prefixes_keep_their_names_apart_and_their_srdf_pairs(tmp_path):
    robot = load_robot(_two_robots(tmp_path, ("left_", "right_"), mimic=True))
    assert sorted(robot.groups) == ["left_arm", "right_arm"]
    assert {"left_r_j1", "left_r_j2", "right_r_j1", "right_r_j2"} <= set(robot.model.joints)
    assert robot.model.joints["right_r_j2"].mimic.joint == "right_r_j1"
    assert robot.model.parent_joint("left_r_base").parent == "world"  # the part's own world is the cell's
    np.testing.assert_allclose(robot.model.rigid_transform("world", "right_r_base")[:3, 3], [0.0, -0.5, 0.0])
    assert robot.disabled_collisions == {
        ("left_r_base", "left_r_link2"),
        ("right_r_base", "right_r_link2"),
        ("world", "left_r_link1"),
        ("world", "right_r_link1"),
    }


@pytest.mark.parametrize("prefixes, fragment", [(("", ""), "this one has no prefix"), (("a_", "a_"), "as another")])
def test_two_robots_without_prefixes_are_refused_by_key(tmp_path, prefixes, fragment):
    with pytest.raises(ConfigError, match=rf"cell\.robots\[\d\]\.prefix: 2 robots need a prefix each.*{fragment}"):
        load_robot(_two_robots(tmp_path, prefixes))


def test_the_two_arm_cell_plans_each_arm_around_the_other(ur10_cell):
    robot = load_robot(ROOT / "config" / "cells" / "two_arm" / "cell.yaml")
    from manipulation_framework.planning.context import PlanningContext
    from manipulation_framework.planning.params import PlanningParams
    from manipulation_framework.robot.body import RobotBody
    from manipulation_framework.scene.acm import default_allowed
    from manipulation_framework.scene.planning_scene import PlanningScene

    body = RobotBody(robot.model)
    scene = PlanningScene(body, default_allowed(body, robot.urdf, samples=300))
    left, right = robot.group("left_arm"), robot.group("right_arm")
    # the right arm reaches over to the left side; the left arm's links are obstacles of its plan
    goal = np.array([1.2, -1.2, 1.2, -1.57, -1.57, 0.0])
    scene.set_robot_state(dict(zip(left.joint_names, left.preferred)))
    context = PlanningContext(scene, right, PlanningParams(planning_time=2.0, random_seed=3))
    result = context.plan_to_joints([goal], start=np.asarray(right.preferred))
    assert result, result.message
    assert robot.model.joints["left_tfg_left_finger_joint"].limits.upper == 0.0425
