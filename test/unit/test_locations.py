"""Locations Manager: cached index-paired IK, all-or-nothing adds, best-of-many planning."""

import numpy as np
import pytest

from manipulation_framework.locations.manager import LocationsManager
from manipulation_framework.model.codes import Code, code_for
from manipulation_framework.model.errors import (
    DuplicateNameError,
    InvalidNameError,
    InvalidPoseError,
    InvalidRequestError,
    TransformError,
    UnknownGroupError,
    UnknownNameError,
    UnreachableError,
)
from manipulation_framework.model.geometry import Pose, transform
from manipulation_framework.model.shapes import Box
from manipulation_framework.model.world_model import Location, Phase
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.robot.body import RobotBody
from manipulation_framework.robot.move_group import MoveGroup, MoveGroupConfig
from manipulation_framework.scene.acm import default_allowed
from manipulation_framework.scene.objects import make_object
from manipulation_framework.scene.planning_scene import PlanningScene

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
APPROACH = Pose((0.0, 0.0, -0.1))  # 10 cm back along the tool axis
LEAVE = Pose((0.0, 0.0, -0.15))


@pytest.fixture(scope="module")
def cell(ur10_cell):
    body = RobotBody(ur10_cell.model)
    return ur10_cell, body, default_allowed(body, ur10_cell.urdf, samples=300)


@pytest.fixture
def manager(cell):
    robot, body, allowed = cell
    scene = PlanningScene(body, allowed)
    params = PlanningParams(planning_time=2.0, random_seed=5)
    return LocationsManager(scene, {"manipulator": robot.group("manipulator")}, params)


def location_at(manager, name, q, frame="world"):
    """A location whose pose is the TCP at configuration q."""
    scene, group = manager.scene, manager.groups["manipulator"]
    world = scene.frame_pose(group.config.base_link) @ group.fk(np.asarray(q, dtype=float))
    local = np.linalg.inv(scene.frame_pose(frame)) @ world
    return Location(name, frame, Pose.from_matrix(local), APPROACH, LEAVE)


def joints(delta0):
    q = HOME.copy()
    q[0] += delta0
    return q


def test_added_locations_cache_index_paired_ik_sorted_by_preference(manager):
    manager.add_locations([location_at(manager, "a", joints(0.4)), location_at(manager, "b", joints(-0.6))])
    assert manager.names() == ["a", "b"]
    group = manager.groups["manipulator"]
    base = manager.scene.frame_pose(group.config.base_link)
    for name in ("a", "b"):
        ik = manager.ik(name, "manipulator")
        targets = manager.get(name).targets
        assert len(ik.pose) >= 2 and np.all(np.diff(ik.costs) >= -1e-12)
        for k in range(len(ik.pose)):
            for phase in Phase:
                reached = base @ group.fk(ik.phase(phase)[k])
                assert np.allclose(reached, targets[phase], atol=1e-6)
            # approach and leave of solution k stay on solution k's branch
            assert np.max(np.abs(ik.approach[k] - ik.pose[k])) < 1.0
            assert np.max(np.abs(ik.leave[k] - ik.pose[k])) < 1.0
        # the approach pose is 10 cm back along the location's z axis
        offset = np.linalg.inv(targets[Phase.POSE]) @ targets[Phase.APPROACH]
        assert np.allclose(offset[:3, 3], [0, 0, -0.1])


def test_frames_are_resolved_to_the_planning_frame(manager):
    q = joints(0.3)
    manager.add_location(location_at(manager, "in_base", q, frame="base_link"))
    manager.add_location(location_at(manager, "in_world", q, frame="world"))
    a, b = manager.get("in_base").targets[Phase.POSE], manager.get("in_world").targets[Phase.POSE]
    assert np.allclose(a, b, atol=1e-9)


def _bad_inputs(manager):
    good = location_at(manager, "good", joints(0.2))
    nan = Location("nan", "world", Pose((float("nan"), 0, 1)))
    zero_q = Location("zero_q", "world", Pose((0.5, 0, 1), (0, 0, 0, 0)))
    far = Location("far", "world", Pose((5.0, 0.0, 1.0)))
    return [
        ([good, good], DuplicateNameError, "twice"),
        ([good, Location("", "world", Pose((0.5, 0, 1)))], InvalidNameError, "non-empty"),
        ([good, nan], InvalidPoseError, "nan"),
        ([good, zero_q], InvalidPoseError, "zero"),
        ([good, Location("tf", "no_such_frame", Pose((0.5, 0, 1)))], TransformError, "no_such_frame"),
        ([good, far], UnreachableError, "far"),
    ]


def test_bad_input_adds_nothing_and_names_what_failed(manager):
    manager.add_location(location_at(manager, "kept", joints(0.1)))
    before = manager.names()
    for batch, error, word in _bad_inputs(manager):
        with pytest.raises(error) as info:
            manager.add_locations(batch)
        assert word in str(info.value).lower()
        assert code_for(info.value) != Code.FAILURE  # a specific code at the ROS edge
        assert manager.names() == before
    with pytest.raises(DuplicateNameError, match="kept"):
        manager.add_location(location_at(manager, "kept", joints(0.5)))
    with pytest.raises(UnknownGroupError):
        manager.add_locations([location_at(manager, "x", joints(0.5))], groups=["left_arm"])
    assert manager.names() == before


def test_fifty_locations_with_one_invalid_add_none(manager):
    batch = [location_at(manager, f"slot_{i:02d}", joints(-1.0 + 0.04 * i)) for i in range(50)]
    batch[37] = Location("slot_37", "world", Pose((9.0, 9.0, 9.0)))
    with pytest.raises(UnreachableError, match="slot_37"):
        manager.add_locations(batch)
    assert manager.names() == []
    batch[37] = location_at(manager, "slot_37", joints(0.48))
    manager.add_locations(batch)
    assert len(manager.names()) == 50


def test_remove_is_all_or_nothing(manager):
    manager.add_locations([location_at(manager, "a", joints(0.2)), location_at(manager, "b", joints(0.4))])
    with pytest.raises(UnknownNameError, match="nope"):
        manager.remove_locations(["a", "nope"])
    assert manager.names() == ["a", "b"]
    manager.remove_locations(["a"])
    assert manager.names() == ["b"]


def test_plan_reaches_the_cheapest_candidate(manager):
    near, far = location_at(manager, "near", joints(0.3)), location_at(manager, "far", joints(-1.2))
    manager.add_locations([far, near])
    plan = manager.plan_to("manipulator", ["far", "near"], Phase.POSE, start=HOME)
    assert plan, plan.message
    assert plan.location == "near"
    ik = manager.ik("near", "manipulator")
    assert np.allclose(plan.result.path[-1], ik.pose[plan.solution])
    all_goals = np.vstack([manager.ik(n, "manipulator").pose for n in ("far", "near")])
    cheapest = np.min(np.linalg.norm(all_goals - HOME, axis=1))
    assert plan.cost == pytest.approx(cheapest, abs=1e-9)
    traj = plan.result.trajectory
    assert traj is not None and np.allclose(traj.positions[-1], plan.result.path[-1], atol=1e-6)


def test_an_obstacle_at_the_cheapest_candidate_moves_the_plan_to_another(manager):
    manager.add_locations([location_at(manager, "near", joints(0.8)), location_at(manager, "far", joints(-1.2))])
    assert manager.plan_to("manipulator", ["near", "far"], Phase.POSE, start=HOME).location == "near"
    tcp = manager.get("near").targets[Phase.POSE]
    manager.scene.add_object(make_object("crate", [(Box((0.2, 0.2, 0.2)), np.eye(4))], transform(None, tcp[:3, 3])))
    plan = manager.plan_to("manipulator", ["near", "far"], Phase.POSE, start=HOME)
    assert plan, plan.message
    assert plan.location == "far"


def test_plan_bad_input_gets_codes(manager):
    manager.add_location(location_at(manager, "a", joints(0.3)))
    with pytest.raises(UnknownGroupError):
        manager.plan_to("left_arm", ["a"])
    with pytest.raises(UnknownNameError, match="ghost"):
        manager.plan_to("manipulator", ["a", "ghost"])
    with pytest.raises(InvalidRequestError, match="at least one candidate"):
        manager.plan_to("manipulator", [])
    with pytest.raises(InvalidRequestError, match=r"unknown phase 'sideways' \(valid: approach, pose, leave\)"):
        manager.plan_to("manipulator", ["a"], phase="sideways")
    assert manager.plan_to("manipulator", ["a"], phase="APPROACH", start=HOME)  # any case


def test_approach_then_straight_line_to_the_pose_and_out(manager):
    manager.add_location(location_at(manager, "bin", joints(0.5)))
    approach = manager.plan_to("manipulator", ["bin"], Phase.APPROACH, start=HOME)
    assert approach, approach.message
    down = manager.plan_to(
        "manipulator", ["bin"], Phase.POSE, start=approach.result.path[-1], cartesian=True, solution=approach.solution
    )
    assert down, down.message
    group, scene = manager.groups["manipulator"], manager.scene
    base = scene.frame_pose(group.config.base_link)
    tcp = np.array([(base @ group.fk(q))[:3, 3] for q in down.result.path])
    a, b = manager.get("bin").targets[Phase.APPROACH][:3, 3], manager.get("bin").targets[Phase.POSE][:3, 3]
    # every waypoint on the segment approach -> pose
    u = (b - a) / np.linalg.norm(b - a)
    off_line = np.linalg.norm((tcp - a) - np.outer((tcp - a) @ u, u), axis=1)
    assert np.max(off_line) < 1e-4 and np.allclose(tcp[-1], b, atol=1e-5)


def test_several_groups_in_one_manager_and_managers_sharing_one_scene(cell):
    robot, body, allowed = cell

    flange = MoveGroup(
        robot.model, MoveGroupConfig("flange", "base_link", "tool0", preferred_configuration=tuple(HOME))
    )
    scene = PlanningScene(body, allowed)
    both = LocationsManager(scene, {"manipulator": robot.group("manipulator"), "flange": flange})
    other = LocationsManager(scene, {"flange": flange})
    target = location_at(both, "spot", joints(0.5))
    both.add_location(target)
    # one location, solved for each group's own end link
    tcp, flange_q = both.ik("spot", "manipulator").pose[0], both.ik("spot", "flange").pose[0]
    assert not np.allclose(tcp, flange_q)
    base = scene.frame_pose("base_link")
    assert np.allclose(base @ flange.fk(flange_q), both.get("spot").targets[Phase.POSE], atol=1e-6)
    only_flange = LocationsManager(scene, {"manipulator": robot.group("manipulator"), "flange": flange})
    only_flange.add_locations([location_at(both, "f_only", joints(0.6))], groups=["flange"])
    with pytest.raises(UnknownNameError, match="not solved"):
        only_flange.ik("f_only", "manipulator")
    # the scene is shared: an obstacle added once blocks plans of both managers
    other.add_location(location_at(both, "spot", joints(0.5)), groups=["flange"])
    assert other.plan_to("flange", ["spot"], Phase.POSE, start=HOME)
    tip = both.get("spot").targets[Phase.POSE][:3, 3]
    scene.add_object(make_object("pillar", [(Box((0.25, 0.25, 0.6)), np.eye(4))], transform(None, tip)))
    for manager, group in ((both, "manipulator"), (other, "flange")):
        blocked = manager.plan_to(group, ["spot"], Phase.POSE, start=HOME)
        assert not blocked and blocked.code == Code.GOAL_IN_COLLISION, blocked.message


def test_a_location_only_one_arm_reaches_is_kept_for_that_arm_and_said_so(caplog):
    from conftest import ROOT

    from manipulation_framework.robot.config import load_robot

    robot = load_robot(ROOT / "config" / "cells" / "two_arm" / "cell.yaml")
    body = RobotBody(robot.model)
    scene = PlanningScene(body, default_allowed(body, robot.urdf, samples=300))
    for group in robot.groups.values():  # both arms at home, over the table
        scene.set_robot_state(dict(zip(group.joint_names, group.preferred)))
    manager = LocationsManager(scene, robot.groups, PlanningParams(random_seed=2))
    down = [1.0, 0.0, 0.0, 0.0]  # the tool pointing down
    far_left = Location("far_left", "world", Pose.from_list([0.3, 1.15, 0.1, *down]))
    middle = Location("middle", "world", Pose.from_list([0.35, 0.0, 0.1, *down]))
    with pytest.raises(UnreachableError, match="right_arm"):
        manager.add_locations([far_left, middle])  # all or nothing: neither is added
    assert manager.names() == []
    caplog.set_level("WARNING", logger="manipulation_framework.locations.manager")
    assert sorted(manager.add_locations([far_left, middle], skip_unreachable=True)) == ["far_left", "middle"]
    assert "1 location(s) kept for left_arm only (right_arm reach none of their poses): far_left" in caplog.text
    assert manager.ik("far_left", "left_arm") and manager.ik("middle", "right_arm")
    with pytest.raises(UnknownNameError, match="not solved for group 'right_arm'"):
        manager.ik("far_left", "right_arm")
    with pytest.raises(UnreachableError, match="location 'far_left' was not solved for group 'right_arm'"):
        manager.plan_to("right_arm", ["far_left"])
    assert manager.plan_to("right_arm", ["far_left", "middle"]).location == "middle"  # the other arm's is skipped
    assert manager.plan_to("left_arm", ["far_left"]).result
