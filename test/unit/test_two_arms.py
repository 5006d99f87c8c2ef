"""Two arms over one scene and one world model (issue 35): each arm with its own skills, Action Manager,
gripper and controller configurations; the two-arm cell's mission in process, steps naming their arm."""

from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from manipulation_framework.actions.mission import parse_mission, run_mission
from manipulation_framework.model.errors import ConfigError
from manipulation_framework.model.yaml_file import read_yaml
from manipulation_framework.testing import BOTH_ARMS_GOAL, BOTH_ARMS_START, SimStack

FOLDER = ROOT / "config" / "cells" / "two_arm"


def two_arm_stack(mission: Path = FOLDER / "mission.yaml") -> SimStack:
    return SimStack.of_cell(FOLDER, mission)


def test_each_arm_runs_its_own_steps_over_one_world_model_and_the_simulation_agrees():
    stack = two_arm_stack()
    try:
        arms = stack.stack.arms
        assert list(arms) == ["left_arm", "right_arm"]
        runs = {g: a.actions.run for g, a in arms.items()}
        picked = runs["left_arm"]("pick", {"box_names": ["box_left"]})
        assert picked, picked.message
        # the left gripper holds it, in the world model and in the simulation; the right one holds nothing
        world = stack.world.snapshot()
        assert world.held("left_tfg_base_link_tcp").object.name == picked.object
        assert world.held("right_tfg_base_link_tcp") is None
        assert stack.cell.world.held("left_gripper_controller").name == picked.object
        refused = runs["right_arm"]("place", {"slots_group_names": ["tray_right"]})
        assert not refused and refused.code.name == "NOTHING_HELD", refused.message
        assert runs["left_arm"]("place", {"slots_group_names": ["tray_left"]})
        report = run_mission(stack.stack.mission, runs["left_arm"], arms=runs)
        assert report.ok, report.table() + "\n" + report.message
        slots = {r.slot for r in report.records if r.action == "place"}
        assert {s for s in slots if s.startswith("right_")} == {"right_tray_0", "right_tray_1", "right_tray_2"}
        by_arm = {r.object.split("_")[0] for r in report.records if r.action == "pick"}
        assert by_arm == {"left", "right"}
        for obj in stack.cell.world.objects():  # the simulated cubes lie where the world model has them
            model = stack.world.snapshot().objects[obj.name]
            assert np.linalg.norm(obj.pose[:3, 3] - model.pose[:3, 3]) < 0.01, obj.name
    finally:
        stack.close()


def test_a_step_naming_an_arm_without_actions_is_refused_at_load(tmp_path):
    doc = read_yaml(FOLDER / "mission.yaml")
    doc["mission"][0]["together"][0]["arm"] = "middle_arm"
    bad = tmp_path / "mission.yaml"
    bad.write_text(__import__("yaml").safe_dump(doc))
    with pytest.raises(ConfigError, match=r"mission\[0\]\.together\[0\]\.arm: 'middle_arm' is not an arm with"):
        two_arm_stack(bad)
    steps = parse_mission(doc["mission"])
    assert steps[0].together[0].arm == "middle_arm" and steps[1].together[1].arm == "right_arm"
    doc["mission"][1]["together"][1]["arm"] = "left_arm"  # two steps of one arm cannot run at once
    with pytest.raises(ConfigError, match=r"mission\[1\]\.together: two steps or more, each naming a different arm"):
        parse_mission(doc["mission"])


def test_an_arm_waits_for_the_other_arms_motion_it_would_cross_and_the_arms_never_touch():
    """The right arm sweeps over the middle of the table and back; the left arm is sent to the middle while
    it moves: its plan (made with the right arm where it stood) would cross the right arm's motion, so it
    waits for it to end, plans again and goes. The simulated cell's ground truth, every control cycle
    checked, keeps the arms apart."""
    import threading
    import time

    from manipulation_framework.model.geometry import Pose
    from manipulation_framework.model.world_model import Location

    stack = two_arm_stack()
    try:
        arms, robot = stack.stack.arms, stack.robot
        for arm in arms.values():
            assert arm.actions.run("go_to", {"location_names": ["home"]})
        right = robot.group("right_arm")
        down = [1.0, 0.0, 0.0, 0.0]
        home = np.asarray(right.preferred)
        over = right.ik(Pose.from_list([0.45, 0.03, 0.30, *down]).matrix(), frame="world").solutions
        sweep = min(over, key=lambda q: np.linalg.norm(q - home))
        planning = arms["right_arm"].skills.context.planning()
        path = np.array([home, sweep, home])  # slow: the left arm's plan (a new checker) is made while it runs
        there_and_back = planning.parameterize(path, planning.checker(), max_velocity=0.4)
        stack.locations.add_locations(
            [Location("middle_left", "world", Pose.from_list([0.45, 0.14, 0.30, *down]))], groups=["left_arm"]
        )
        before = stack.cell.arms_clearance(settle=10.0)
        swept = {}
        mover = threading.Thread(
            target=lambda: swept.update(
                r=arms["right_arm"].skills.run("follow_trajectory", {"trajectory": there_and_back})
            )
        )
        traffic = arms["left_arm"].skills.context.traffic
        mover.start()
        deadline = time.monotonic() + 10.0
        while "right_arm" not in traffic.under_way() and time.monotonic() < deadline:
            time.sleep(0.01)  # the sweep is under way
        went = arms["left_arm"].skills.run("move_to", {"location": "middle_left"})
        mover.join()
        assert swept["r"], swept["r"].message
        assert went, went.message
        assert went.data["waited"] > 0.5, went.data  # it waited for the right arm's sweep
        seen = stack.cell.arms_clearance(settle=10.0)  # the ground truth: every control cycle checked
        assert seen.ticks - before.ticks > 500 * 2.0 and seen.pending == 0, seen  # the sweep's seconds at 500 Hz
        assert seen.contacts == 0 and 0.0 < seen.closest < 0.3, seen
    finally:
        stack.close()


def test_the_crossing_check_finds_two_motions_that_meet_and_none_once_one_has_passed():
    from manipulation_framework.collision.crossing import CrossingCheck, Motion
    from manipulation_framework.robot.body import RobotBody
    from manipulation_framework.robot.config import load_robot

    robot = load_robot(FOLDER / "cell.yaml")
    left, right = robot.group("left_arm"), robot.group("right_arm")
    check = CrossingCheck(RobotBody(robot.model), {"left_arm": left.joint_names, "right_arm": right.joint_names})
    home = np.asarray(left.preferred)
    toward = home.copy()
    toward[0] -= 1.4  # the left arm's pan turned toward the right arm: its tool sweeps to the middle
    times = np.array([0.0, 1.0, 2.0])
    sweep = Motion("left_arm", tuple(left.joint_names), times, np.array([home, toward, home]), np.zeros((3, 6)), 10.0)
    reach = home.copy()
    reach[0] += 1.4  # the right arm's pan turned toward the left arm
    meet = Motion("right_arm", tuple(right.joint_names), times, np.array([home, reach, home]), np.zeros((3, 6)), 10.0)
    crossing = check.first_crossing([sweep, meet])
    assert crossing is not None and crossing.groups == ("left_arm", "right_arm") and 10.2 < crossing.time < 11.8
    later = Motion("right_arm", tuple(right.joint_names), times, meet.positions, meet.velocities, 12.5)
    assert check.first_crossing([sweep, later], dict(zip(right.joint_names, home))) is None
    distance, _ = check.clearance({**dict(zip(left.joint_names, home)), **dict(zip(right.joint_names, home))})
    assert distance > 0.3


BOTH_START, BOTH_GOAL = np.array(BOTH_ARMS_START), np.array(BOTH_ARMS_GOAL)


@pytest.fixture(scope="module")
def both_arms():
    from manipulation_framework.robot.config import load_robot
    from manipulation_framework.scene.planning_scene import PlanningScene

    robot = load_robot(FOLDER / "cell.yaml")
    return robot, PlanningScene.of_cell(robot)


def test_a_group_of_both_arms_plans_as_one_around_the_other_arm_free_between_its_samples(both_arms):
    """both_arms (groups: [left_arm, right_arm]) is one group of 12 joints: its checker moves both arms'
    links, checks them against each other, agrees with plain FCL state by state, and its plans pass the
    re-check that single-arm plans pass (every 0.001 rad of the timed trajectory, and FCL alone)."""
    from manipulation_framework.collision.fcl_reference import ReferenceChecker
    from manipulation_framework.planning.context import PlanningContext, group_params
    from manipulation_framework.planning.params import PlanningParams
    from manipulation_framework.planning.paths import densify

    robot, scene = both_arms
    group = robot.group("both_arms")
    left, right = robot.group("left_arm"), robot.group("right_arm")
    assert group.joint_names == left.joint_names + right.joint_names and group.config.base_link == "world"
    assert np.array_equal(group.preferred, np.r_[left.preferred, right.preferred])
    context = PlanningContext(scene, group, group_params(PlanningParams(random_seed=7), group))  # its own 5 s
    checker = context.checker()
    reference = ReferenceChecker(scene.body, scene.snapshot(), group.chain)  # plain FCL, none of the kernel
    rng = np.random.default_rng(4)
    along = rng.uniform(0.0, 1.0, (150, 1))  # about the straight line, where the forearms meet
    states = np.concatenate(
        [
            BOTH_START + along * (BOTH_GOAL - BOTH_START) + 0.1 * rng.uniform(-1.0, 1.0, (150, 12)),
            group.preferred + rng.uniform(-1.0, 1.0, (100, 12)),
        ]
    )
    valid = checker.valid_states(states)
    assert np.array_equal(valid, [reference.valid(q) for q in states])
    assert 0.1 < valid.mean() < 0.9  # both answers occur, contacts between the arms among them
    assert any(
        c.a.startswith("left") and c.b.startswith("right") for q in states[~valid][:40] for c in checker.contacts(q)
    )

    assert checker.is_valid(BOTH_START) and checker.is_valid(BOTH_GOAL)
    line = densify(np.array([BOTH_START, BOTH_GOAL]), 0.01)
    hits = {(c.a, c.b) for q in line[~checker.valid_states(line)] for c in checker.contacts(q)}
    assert hits and all({a.split("_")[0], b.split("_")[0]} == {"left", "right"} for a, b in hits), hits
    result = context.plan_to_joints(BOTH_GOAL[None], BOTH_START)
    assert result, result.message
    assert result.trajectory.joint_names == group.joint_names
    assert np.allclose(result.path[0], BOTH_START) and np.allclose(result.path[-1], BOTH_GOAL)
    assert checker.valid_states(densify(result.trajectory.positions, 0.001)).all()
    assert all(reference.valid(q) for q in densify(result.path, 0.02))


def test_an_arm_after_the_group_of_both_arms_reads_the_shared_tables_at_its_own_joints(both_arms):
    """The right arm's tables are the same files as both_arms' right branch (keyed by place on the branch),
    read at joints 2-5 of the arm but 8-11 of both_arms: an arm's checker made after the group's reads each
    at its own (a planning node warms both_arms first; read at the group's, the kernel read past the arm's
    joints and crashed)."""
    from manipulation_framework.collision import CollisionChecker
    from manipulation_framework.collision.fcl_reference import ReferenceChecker

    robot, scene = both_arms
    state = scene.snapshot()
    joined = CollisionChecker(scene.body, state, robot.group("both_arms").chain)
    right = robot.group("right_arm")
    checker = CollisionChecker(scene.body, state, right.chain)
    tables = [info.table for info in checker.checked_pairs() if info.table is not None]
    joined_tables = [info.table for info in joined.checked_pairs() if info.table is not None]
    assert tables and max(j for t in tables for j in t.joints) < 6
    assert max(j for t in joined_tables for j in t.joints) >= 6  # the right branch's, at the group's indices
    reference = ReferenceChecker(scene.body, state, right.chain)
    rng = np.random.default_rng(5)
    states = right.preferred + rng.uniform(-2.0, 2.0, (200, 6))
    assert np.array_equal(checker.valid_states(states), [reference.valid(q) for q in states])


def test_a_group_of_groups_has_no_ik_of_its_own_and_a_bad_one_is_refused_at_load(both_arms, tmp_path):
    import yaml

    from manipulation_framework.model.codes import Code
    from manipulation_framework.model.errors import InvalidRequestError
    from manipulation_framework.planning.context import PlanningContext
    from manipulation_framework.robot.config import load_robot

    robot, scene = both_arms
    group = robot.group("both_arms")
    with pytest.raises(InvalidRequestError, match=r"'both_arms' is made of groups \['left_arm', 'right_arm'\]"):
        group.ik(np.eye(4))
    outcome = PlanningContext(scene, group).plan_to_pose(np.eye(4))
    assert outcome.code == Code.INVALID_GOAL_CONSTRAINTS and "ask IK of left_arm or right_arm" in outcome.message
    tips = [frames[:, :3, 3] for frames in group.end_frames(np.array([group.preferred]))]
    assert np.allclose(tips[0], robot.group("left_arm").fk(group.preferred[:6])[None, :3, 3] + [0.0, 0.45, 0.0])
    cell = read_yaml(FOLDER / "cell.yaml")
    for groups, extra, message in [
        (["left_arm", "middle_arm"], {}, r"both_arms\.groups: 'middle_arm' is not a move group of one chain"),
        (["left_arm"], {}, r"both_arms\.groups: a list of at least two group names"),
        (["left_arm", "left_arm"], {}, r"both_arms\.groups: a group is listed twice"),
        (["left_arm", "right_arm"], {"tip_link": "left_tool0"}, r"\['tip_link'\] do not apply to a group of groups"),
    ]:
        doc = {**cell, "move_groups": {**cell["move_groups"], "both_arms": {"groups": groups, **extra}}}
        doc["cell"] = {
            **doc["cell"],
            "tools": [
                {**t, "urdf": t["urdf"].replace("../ur5", str(FOLDER.parent / "ur5"))} for t in doc["cell"]["tools"]
            ],
        }
        bad = tmp_path / "cell.yaml"
        bad.write_text(yaml.safe_dump(doc))
        with pytest.raises(ConfigError, match=message):
            load_robot(bad)


def test_the_simulated_cells_watch_of_two_arms_counts_every_cycle_they_touch(both_arms):
    """ArmsWatch (the sim's ground truth of several arms): every recorded control cycle is checked, a
    cycle repeating the last positions counted as it; contacts between two arms are counted and named."""
    from manipulation_framework.collision import CollisionChecker
    from manipulation_framework.planning.paths import densify
    from manipulation_framework.robot.body import RobotBody
    from manipulation_framework.sim.arms_watch import ArmsWatch
    from manipulation_framework.sim.hardware import joint_specs

    robot, scene = both_arms
    names = [spec.name for spec in joint_specs(robot.model)]
    group = robot.group("both_arms")
    checker = CollisionChecker(RobotBody(robot.model), scene.snapshot(), group.chain)
    line = densify(np.array([BOTH_START, BOTH_GOAL]), 0.02)
    touching = line[~checker.valid_states(line)]
    assert len(touching)

    def hardware(q12):
        values = dict(zip(group.joint_names, q12))
        return np.array([values.get(n, 0.0) for n in names])

    watch = ArmsWatch(robot, ["left_arm", "right_arm"], names)
    try:
        for _ in range(3):
            watch.record(hardware(group.preferred))  # still: three cycles, one check
        apart = watch.settle()
        assert (apart.ticks, apart.contacts, apart.pending) == (3, 0, 0) and 0.3 < apart.closest < 2.0, apart
        for q in touching:
            watch.record(hardware(q))
        watch.record(hardware(touching[-1]))
        seen = watch.settle()
        assert seen.ticks == 3 + len(touching) + 1 and seen.contacts == len(touching) + 1, seen
        assert seen.closest == 0.0 and {side.split("_")[0] for side in seen.links} == {"left", "right"}, seen
        assert seen.dropped == 0
    finally:
        watch.close()
