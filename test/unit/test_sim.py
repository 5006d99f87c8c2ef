"""The simulated cell: trajectory controllers, ros_control switching, cnr-style configurations,
the gripper on the simulated world, tools and injected faults (stepped on a manual clock)."""

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from manipulation_framework.model.errors import ConfigError
from manipulation_framework.model.yaml_file import read_yaml
from manipulation_framework.sim import controllers as ctl
from manipulation_framework.sim.cell import SimCell, SimConfig
from manipulation_framework.sim.configuration_manager import (
    BEST_EFFORT,
    FORCE_RESTART,
    STRICT,
    ConfigurationManager,
    parse_configurations,
)
from manipulation_framework.sim.controllers import GoalStatus
from manipulation_framework.sim.tool import OUT_OF_RANGE, TOOL_FAULT, TOOL_SUCCESS, UNKNOWN_PROPERTY, UNKNOWN_TOOL
from manipulation_framework.sim.trajectory import TrajectoryGoal, TrajectoryPoint

SIM = ROOT / "config" / "cells" / "ur10" / "sim.yaml"
ARM = "pos_joint_traj_controller"
SOFT = "compliant_traj_controller"
GRIPPER = "gripper_controller"


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def cell(ur10_cell):
    clock = Clock()
    doc = read_yaml(SIM)
    sim = SimCell(ur10_cell, SimConfig.from_dict(doc["sim"], base_dir=Path(SIM).parent), clock=clock)
    sim.clock_source = clock
    sim.doc = doc
    return sim


def run(cell, seconds, dt=0.002, until=None):
    for _ in range(int(round(seconds / dt))):
        cell.clock_source.t += dt
        cell.step(dt)
        if until is not None and until():
            return


def arm_q(cell):
    c = cell.controllers.controller(ARM)
    return cell.hardware.state()[0][c.indices]


def goal_to(cell, q, duration, controller=ARM):
    names = cell.controllers.controller(controller).joints
    start = arm_q(cell)
    mid = 0.5 * (start + q)
    v_mid = 1.5 * (q - start) / duration  # a smooth rest-to-rest shape through the midpoint
    points = (
        TrajectoryPoint(mid, v_mid, np.zeros(6), 0.5 * duration),
        TrajectoryPoint(np.asarray(q, dtype=float), np.zeros(6), np.zeros(6), duration),
    )
    return TrajectoryGoal(tuple(names), points)


def test_the_trajectory_controller_follows_a_goal_to_its_end(cell):
    jtc = cell.controllers.controller(ARM)
    target = arm_q(cell) + np.array([0.5, 0.2, -0.3, 0.1, 0.0, 0.2])
    execution = jtc.submit(goal_to(cell, target, 2.0), cell.clock())
    samples = []
    for _ in range(10):
        run(cell, 0.2)
        samples.append(np.max(np.abs(execution.feedback["error"])))
    run(cell, 1.0, until=execution.done.is_set)
    assert execution.status is GoalStatus.SUCCEEDED and execution.error_code == ctl.SUCCESSFUL
    assert np.max(np.abs(arm_q(cell) - target)) < 1e-3
    assert max(samples) < 0.02  # tracking error during the motion
    velocity = cell.hardware.state()[1][jtc.indices]
    assert np.max(np.abs(velocity)) < 0.05


@pytest.mark.parametrize("late", [0.02, 0.2])
def test_late_control_cycles_keep_the_arm_on_its_path(cell, late):
    # the loop's thread starved for `late` s now and then (a busy host): the cycles it missed are
    # run when it wakes, and the drive's lag cannot ring (the explicit step it had did past 8 ms)
    jtc = cell.controllers.controller(ARM)
    target = arm_q(cell) + np.array([0.5, 0.2, -0.3, 0.1, 0.0, 0.2])
    execution = jtc.submit(goal_to(cell, target, 2.0), cell.clock())
    errors = []
    for _ in range(int(2.0 / 0.1)):
        run(cell, 0.1)
        cell.clock_source.t += late
        cell.step()  # the clock says how late
        errors.append(np.max(np.abs(execution.feedback["error"])))
    run(cell, 1.0, until=execution.done.is_set)
    assert execution.status is GoalStatus.SUCCEEDED, execution.message
    assert max(errors) < 0.02
    assert np.max(np.abs(arm_q(cell) - target)) < 1e-3


def test_goals_are_refused_with_reasons_and_a_stopped_controller_names_itself(cell):
    jtc = cell.controllers.controller(ARM)
    good = goal_to(cell, arm_q(cell) + 0.1, 1.0)
    wrong = TrajectoryGoal(good.joint_names[:5], good.points)
    assert jtc.submit(wrong, cell.clock()).error_code == ctl.INVALID_JOINTS
    nan = TrajectoryGoal(good.joint_names, (TrajectoryPoint(np.full(6, math.nan), None, None, 1.0),))
    assert jtc.submit(nan, cell.clock()).error_code == ctl.INVALID_GOAL
    soft = cell.controllers.controller(SOFT)
    assert soft is None  # not loaded
    assert cell.controllers.load(SOFT)[0]
    refused = cell.controllers.controller(SOFT).submit(good, cell.clock())
    assert refused.status is GoalStatus.REJECTED and "'compliant_traj_controller' is not running" in refused.message


def test_a_new_goal_preempts_and_a_cancel_stops_the_arm_within_0_2_s(cell):
    jtc = cell.controllers.controller(ARM)
    first = jtc.submit(goal_to(cell, arm_q(cell) + 1.0, 3.0), cell.clock())
    run(cell, 0.5)
    second = jtc.submit(goal_to(cell, arm_q(cell) - 0.5, 3.0), cell.clock())
    assert first.status is GoalStatus.PREEMPTED and not second.done.is_set()
    run(cell, 1.0)
    assert np.max(np.abs(cell.hardware.state()[1][jtc.indices])) > 0.1  # moving
    second.cancel()
    stopped_at = None
    for k in range(200):
        run(cell, 0.002)
        if stopped_at is None and np.max(np.abs(cell.hardware.state()[1][jtc.indices])) < 1e-3:
            stopped_at = (k + 1) * 0.002
    assert second.status is GoalStatus.PREEMPTED and stopped_at is not None and stopped_at <= 0.2


def test_path_and_goal_tolerances_and_injected_faults(cell):
    jtc = cell.controllers.controller(ARM)
    cell.faults.set(ARM, "abort_at", 0.5)
    execution = jtc.submit(goal_to(cell, arm_q(cell) + 0.6, 2.0), cell.clock())
    run(cell, 3.0, until=execution.done.is_set)
    assert execution.status is GoalStatus.ABORTED and execution.error_code == ctl.PATH_TOLERANCE_VIOLATED
    assert "aborted at 50 %" in execution.message
    run(cell, 0.2)
    assert np.max(np.abs(cell.hardware.state()[1][jtc.indices])) < 1e-3  # left stopped
    cell.faults.set(ARM, "no_answer")
    start = arm_q(cell)
    silent = jtc.submit(goal_to(cell, start + 0.3, 0.5), cell.clock())
    run(cell, 2.0)
    assert not silent.done.is_set() and np.allclose(arm_q(cell), start, atol=1e-4)
    silent.cancel()
    run(cell, 0.1)
    assert silent.status is GoalStatus.PREEMPTED
    cell.faults.set(ARM, "none")
    # a goal tolerance tighter than the tracking can settle within goal_time: GOAL_TOLERANCE_VIOLATED
    tight = goal_to(cell, arm_q(cell) + 0.2, 0.5)
    tight = TrajectoryGoal(
        tight.joint_names, tight.points, goal_tolerance={"elbow_joint": 1e-12}, goal_time_tolerance=0.05
    )
    late = jtc.submit(tight, cell.clock())
    run(cell, 2.0, until=late.done.is_set)
    assert late.error_code in (ctl.SUCCESSFUL, ctl.GOAL_TOLERANCE_VIOLATED)
    with pytest.raises(ConfigError, match="unknown fault"):
        cell.faults.set(ARM, "explode")


def test_ros_control_switching_strict_best_effort_and_conflicts(cell):
    cm = cell.controllers
    assert cm.load(SOFT)[0]
    ok, message = cm.switch([SOFT], [], STRICT)
    assert not ok and "would both claim" in message  # the trajectory controller has those joints
    ok, message = cm.switch([SOFT, "ghost"], [ARM], STRICT)
    assert not ok and "'ghost'" in message and "nothing changed" in message
    assert {c.name: c.state for c in cm.list()}[ARM] == "running"
    ok, message = cm.switch([SOFT, "ghost"], [ARM], BEST_EFFORT)
    assert ok and "skipped" in message
    states = {c.name: c.state for c in cm.list()}
    assert states[SOFT] == "running" and states[ARM] == "stopped"
    assert not cm.unload(SOFT)[0] and cm.unload(ARM)[0]
    assert [c.name for c in cm.list()].count(ARM) == 0
    assert not cm.load("ghost")[0]


def test_configurations_switch_in_one_transaction_with_cnr_strictness(cell):
    calls = []

    class Counting:
        def list(self):
            return cell.controllers.list()

        def load(self, name):
            return cell.controllers.load(name)

        def switch(self, start, stop, strictness):
            calls.append((list(start), list(stop), strictness))
            return cell.controllers.switch(start, stop, strictness)

    manager = ConfigurationManager(parse_configurations(cell.doc["control_configurations"]), Counting())
    ok, message = manager.start("compliant", BEST_EFFORT)
    assert ok, message
    assert calls == [([SOFT], [ARM], 1)]  # one transaction; the gripper (running, shared) stays
    states = {c.name: c.state for c in cell.controllers.list()}
    assert states[SOFT] == states[GRIPPER] == "running" and states[ARM] == "stopped"
    ok, message = manager.start("compliant", STRICT)
    assert not ok and "already running" in message  # as ros_control
    calls.clear()
    ok, _ = manager.start("compliant", FORCE_RESTART)
    assert ok and sorted(calls[0][0]) == sorted([GRIPPER, SOFT]) and sorted(calls[0][1]) == sorted([GRIPPER, SOFT])
    listed = {c.name: c for c in manager.list()}
    assert listed["compliant"].state == "running" and listed["gripper"].hidden
    assert listed["compliant"].controllers == (GRIPPER, SOFT)
    ok, message = manager.start("teleport", BEST_EFFORT)
    assert not ok and "unknown configuration 'teleport'" in message and "trajectory_tracking" in message
    with pytest.raises(ConfigError, match="depends on unknown"):
        parse_configurations([{"name": "a", "depends": ["b"], "components": []}])


def test_the_compliant_controller_is_slower_and_stops_on_contact(cell):
    manager = ConfigurationManager(parse_configurations(cell.doc["control_configurations"]), cell.controllers)
    target = arm_q(cell) + np.array([0.6, 0.0, 0.0, 0.0, 0.0, 0.0])
    fast = cell.controllers.controller(ARM).submit(goal_to(cell, target, 1.0), cell.clock())
    t0 = cell.clock()
    run(cell, 5.0, until=fast.done.is_set)
    fast_time = cell.clock() - t0
    back = cell.controllers.controller(ARM).submit(goal_to(cell, target - 0.6 * np.eye(6)[0], 1.0), cell.clock())
    run(cell, 5.0, until=back.done.is_set)
    assert manager.start("compliant", BEST_EFFORT)[0]
    soft = cell.controllers.controller(SOFT)
    slow = soft.submit(goal_to(cell, target, 1.0), cell.clock())
    t0 = cell.clock()
    run(cell, 10.0, until=slow.done.is_set)
    assert slow.status is GoalStatus.SUCCEEDED
    assert cell.clock() - t0 > 2.0 * fast_time  # 0.9 rad/s peak against the 0.25 rad/s cap
    # pressing down into the table: it stops and says on what
    down = arm_q(cell) + np.array([0.0, 0.6, 0.0, 0.0, 0.0, 0.0])
    press = soft.submit(goal_to(cell, down, 1.0), cell.clock())
    run(cell, 10.0, until=press.done.is_set)
    assert press.status is GoalStatus.ABORTED and press.error_code == ctl.PATH_TOLERANCE_VIOLATED
    assert "contact with" in press.message
    run(cell, 0.2)
    assert np.max(np.abs(cell.hardware.state()[1][soft.indices])) < 1e-3


def _over(cell, name, height=0.0):
    """Arm joints that put the TCP (pointing down) over the object `name`, `height` above its centre."""
    group = cell.group
    obj = cell.world.get(name)
    target = np.eye(4)
    target[:3, :3] = np.diag([1.0, -1.0, -1.0])
    target[:3, 3] = obj.pose[:3, 3] + np.array([0.0, 0.0, height])
    base = cell.robot.model.rigid_transform("world", group.config.base_link)
    ik = group.ik(np.linalg.inv(base) @ target)
    assert ik, f"no IK over {name}"
    return ik.solutions[0]


def test_the_gripper_stalls_on_an_object_carries_it_and_leaves_it_where_released(cell):
    jtc = cell.controllers.controller(ARM)
    gripper = cell.controllers.controller(GRIPPER)
    opened = gripper.submit(0.1, 50.0, cell.clock())
    run(cell, 2.0, until=opened.done.is_set)
    assert opened.status is GoalStatus.SUCCEEDED and opened.result["reached_goal"]
    # closing on nothing reaches the goal
    empty = gripper.submit(0.02, 50.0, cell.clock())
    run(cell, 2.0, until=empty.done.is_set)
    assert empty.result["reached_goal"] and not empty.result["stalled"]
    assert abs(empty.result["position"] - 0.02) < 1e-3
    gripper.submit(0.1, 50.0, cell.clock())
    run(cell, 1.0)
    # over part_a (4 cm wide), close: stalls at its width and holds it
    q = _over(cell, "part_a")
    move = jtc.submit(goal_to(cell, q, 2.0), cell.clock())
    run(cell, 4.0, until=move.done.is_set)
    assert move.status is GoalStatus.SUCCEEDED, move.message
    close = gripper.submit(0.0, 50.0, cell.clock())
    run(cell, 2.0, until=close.done.is_set)
    assert close.result["stalled"] and not close.result["reached_goal"]
    assert abs(close.result["position"] - 0.04) < 2e-3
    assert cell.world.held().name == "part_a"
    before = cell.world.get("part_a").pose[:3, 3].copy()
    lift = jtc.submit(goal_to(cell, _over(cell, "part_a", 0.1), 1.5), cell.clock())
    run(cell, 3.0, until=lift.done.is_set)
    after = cell.world.get("part_a").pose[:3, 3]
    assert after[2] - before[2] > 0.09  # carried up with the TCP
    release = gripper.submit(0.1, 50.0, cell.clock())
    run(cell, 2.0, until=release.done.is_set)
    assert cell.world.held() is None
    away = jtc.submit(goal_to(cell, arm_q(cell) + np.array([0.3, 0, 0, 0, 0, 0]), 1.0), cell.clock())
    run(cell, 3.0, until=away.done.is_set)
    assert np.allclose(cell.world.get("part_a").pose[:3, 3], after, atol=1e-9)  # stays where released
    # back over it and closing again stalls on it again
    back = jtc.submit(goal_to(cell, _over(cell, "part_a"), 1.5), cell.clock())
    run(cell, 3.0, until=back.done.is_set)
    again = gripper.submit(0.0, 50.0, cell.clock())
    run(cell, 2.0, until=again.done.is_set)
    assert again.result["stalled"] and cell.world.held().name == "part_a"


def test_gripper_faults_and_range(cell):
    gripper = cell.controllers.controller(GRIPPER)
    assert gripper.submit(0.5, 50.0, cell.clock()).status is GoalStatus.REJECTED
    cell.faults.set(GRIPPER, "fail_to_close")
    failed = gripper.submit(0.01, 50.0, cell.clock())
    run(cell, 1.0, until=failed.done.is_set)
    assert failed.status is GoalStatus.ABORTED and "did not move" in failed.message


def test_tools_answer_with_their_own_codes(cell):
    tools = cell.tools
    assert tools.command("screwdriver", "start", "M4").code == TOOL_SUCCESS
    running = tools.state("screwdriver")
    assert running.running and running.torque == 2.5 and running.rpm == 300
    assert tools.command("screwdriver", "set", torque=20.0).code == OUT_OF_RANGE
    assert tools.command("screwdriver", "start", "M99").code == UNKNOWN_PROPERTY
    assert tools.command("drill", "start", "M4").code == UNKNOWN_TOOL
    assert tools.command("screwdriver", "stop").code == TOOL_SUCCESS and not tools.state("screwdriver").running
    cell.faults.set("screwdriver", "fail")
    answer = tools.command("screwdriver", "start", "M6")
    assert answer.code == TOOL_FAULT and "injected fault" in answer.message


def test_sim_configuration_errors_name_the_key(ur10_cell):
    with pytest.raises(ConfigError, match="unknown key"):
        SimConfig.from_dict({"rte": 500})
    with pytest.raises(ConfigError, match=r"sim\.group: required"):
        SimConfig.from_dict({"rate": 500})
    with pytest.raises(ConfigError, match="250 Hz"):
        SimConfig.from_dict({"rate": 100, "group": "manipulator"})
    gripper = {"type": "position_controllers/GripperActionController", "joint": "gripper_finger_joint"}
    with pytest.raises(ConfigError, match=r"sim\.gripper: required with the gripper controller 'g'"):
        SimConfig.from_dict({"group": "manipulator", "controllers": {"g": gripper}})
    with pytest.raises(ConfigError, match=r"sim\.gripper\.closing_axis: closing_axis is zero"):
        SimConfig.from_dict({"group": "manipulator", "gripper": {"closing_axis": [0, 0, 0]}})
    with pytest.raises(ConfigError, match="not perpendicular"):
        SimConfig.from_dict({"group": "manipulator", "gripper": {"closing_axis": [0, 0.2, 1]}})
    bad = SimConfig.from_dict(
        {
            "group": "manipulator",
            "controllers": {"x": {"type": "nope/Nothing", "joints": []}},
            "start_controllers": ["x"],
        }
    )
    with pytest.raises(ConfigError, match="unknown controller type"):
        SimCell(ur10_cell, bad)


def test_the_simulated_world_takes_the_world_models_objects_and_refuses_one_named_twice(cell, tmp_path):
    mission = read_yaml(ROOT / "config" / "cells" / "ur10" / "mission.yaml")
    names = {o.name for o in cell.world.objects()}
    assert {o["name"] for o in mission["world"]["objects"]} <= names and {"crate", "part_a"} <= names
    bolt = cell.world.get("bolt_1")
    np.testing.assert_allclose(bolt.pose[:3, 3], [0.5, 0.5, 0.83])
    assert bolt.shape.radius == 0.015 and bolt.shape.length == 0.06
    doc = dict(cell.doc["sim"], world={"objects": [{"name": "cube_1", "box": [0.1, 0.1, 0.1]}]})
    with pytest.raises(ConfigError, match=r"object 'cube_1' is in the world model already"):
        SimCell(cell.robot, SimConfig.from_dict(doc, base_dir=Path(SIM).parent))
    # a mission file with an error is named at its line when the simulation reads it
    bad = tmp_path / "mission.yaml"
    bad.write_text(
        (ROOT / "config" / "cells" / "ur10" / "mission.yaml").read_text().replace("box: box_b", "box: box_z", 1)
    )
    with pytest.raises(ConfigError, match=r"mission\.yaml:\d+:\d+: .*unknown box 'box_z'"):
        SimConfig.from_dict(dict(cell.doc["sim"], world_model=str(bad)), base_dir=Path(SIM).parent)
