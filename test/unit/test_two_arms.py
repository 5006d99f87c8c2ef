"""Two arms over one scene and one world model (issue 35): each arm with its own skills, Action Manager,
gripper and controller configurations; the two-arm cell's mission in process, steps naming their arm."""

from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from manipulation_framework.actions.mission import parse_mission, run_mission
from manipulation_framework.model.errors import ConfigError
from manipulation_framework.model.yaml_file import read_yaml
from manipulation_framework.testing import SimStack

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
    waits for it to end, plans again and goes. The simulated joints, sampled every 10 ms, keep the arms apart."""
    import threading
    import time

    from manipulation_framework.collision.crossing import CrossingCheck
    from manipulation_framework.model.geometry import Pose
    from manipulation_framework.model.world import Location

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
        check = CrossingCheck(stack.scene.body, {g: robot.group(g).joint_names for g in arms})
        names = [*robot.group("left_arm").joint_names, *right.joint_names]
        closest, done = [np.inf], threading.Event()

        def watch():  # the ground truth: the simulated cell's joints, every 10 ms
            while not done.is_set():
                names_now, q, _ = stack.cell.joint_state()
                values = dict(zip(names_now, q.tolist()))
                closest[0] = min(closest[0], check.clearance({n: values[n] for n in names})[0])
                time.sleep(0.01)

        watcher = threading.Thread(target=watch)
        swept = {}
        mover = threading.Thread(
            target=lambda: swept.update(
                r=arms["right_arm"].skills.run("follow_trajectory", {"trajectory": there_and_back})
            )
        )
        traffic = arms["left_arm"].skills.context.traffic
        watcher.start()
        mover.start()
        deadline = time.monotonic() + 10.0
        while "right_arm" not in traffic.under_way() and time.monotonic() < deadline:
            time.sleep(0.01)  # the sweep is under way
        went = arms["left_arm"].skills.run("move_to", {"location": "middle_left"})
        mover.join()
        done.set()
        watcher.join()
        assert swept["r"], swept["r"].message
        assert went, went.message
        assert went.data["waited"] > 0.5, went.data  # it waited for the right arm's sweep
        assert closest[0] > 0.0, closest[0]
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
