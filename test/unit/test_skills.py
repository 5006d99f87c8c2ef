"""The Skills Manager on the simulated cell (in process, its own stepping thread) and on scripted
fakes: one lifecycle, MoveIt-style monitoring, configuration switching, faults, bad input."""

import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from manipulation_framework.execution.interfaces import GoalResult, GoalState
from manipulation_framework.execution.monitor import ExecutionParams
from manipulation_framework.locations.manager import LocationsManager
from manipulation_framework.model.codes import Code
from manipulation_framework.model.errors import ConfigError, ControlError
from manipulation_framework.model.geometry import Pose, pose_error
from manipulation_framework.model.world_model import Location
from manipulation_framework.model.yaml_file import read_yaml
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.robot.body import RobotBody
from manipulation_framework.scene.acm import default_allowed
from manipulation_framework.scene.planning_scene import PlanningScene
from manipulation_framework.sim.adapters import (
    SimConfigurationSwitcher,
    SimGripperDriver,
    SimJointStates,
    SimToolDriver,
    SimTrajectoryExecutor,
)
from manipulation_framework.sim.cell import SimCell, SimConfig
from manipulation_framework.sim.configuration_manager import ConfigurationManager, parse_configurations
from manipulation_framework.skills.base import SKILLS, Skill, SkillStatus, Step
from manipulation_framework.skills.context import SkillContext, SkillsConfig
from manipulation_framework.skills.manager import SkillsManager

SIM = ROOT / "config" / "cells" / "ur10" / "sim.yaml"
SKILLS_YAML = ROOT / "config" / "cells" / "ur10" / "skills.yaml"
HOME = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]


class Rig:
    """The simulated cell stepping on its own, the framework's side over it, and counters."""

    def __init__(self, robot, skills_overrides=None):
        doc = read_yaml(SIM)
        self.cell = SimCell(robot, SimConfig.from_dict(doc["sim"], base_dir=Path(SIM).parent))
        self.switches = []
        rig = self

        class CountingControllers:
            def list(self):
                return rig.cell.controllers.list()

            def load(self, name):
                return rig.cell.controllers.load(name)

            def switch(self, start, stop, strictness):
                rig.switches.append((list(start), list(stop)))
                return rig.cell.controllers.switch(start, stop, strictness)

        self.configurations = ConfigurationManager(
            parse_configurations(doc["control_configurations"]), CountingControllers()
        )
        body = RobotBody(robot.model)
        self.scene = PlanningScene(body, default_allowed(body, robot.urdf, srdf=robot.disabled_collisions, samples=300))
        locations = LocationsManager(self.scene, robot.groups, PlanningParams(random_seed=5))
        config_data = dict(read_yaml(SKILLS_YAML)["skills"])
        config_data.update(skills_overrides or {})
        self.context = SkillContext(
            SkillsConfig.from_dict(config_data),
            SimTrajectoryExecutor(self.cell),
            SimGripperDriver(self.cell),
            SimToolDriver(self.cell),
            SimConfigurationSwitcher(self.configurations),
            SimJointStates(self.cell),
            locations,
        )
        self.skills = SkillsManager(self.context)
        self.robot = robot
        self.cell.start()

    def arm(self):
        return self.context.current()

    def arm_speed(self):
        return float(np.max(np.abs(self.context.joint_states.velocities(self.robot.group("manipulator").joint_names))))

    def tcp(self, q):
        group = self.robot.group("manipulator")
        return self.robot.model.rigid_transform("world", "base_link") @ group.fk(np.asarray(q))

    def close(self):
        self.cell.close()


@pytest.fixture
def rig(ur10_cell):
    r = Rig(ur10_cell)
    yield r
    r.close()


def joints(delta):
    q = list(HOME)
    q[0] += delta
    return q


def test_move_joints_reaches_the_goal_within_tolerance(rig):
    goal = joints(0.5)
    outcome = rig.skills.run("move_joints", {"joints": goal})
    assert outcome, outcome.message
    assert outcome.code == Code.SUCCESS and outcome.status is SkillStatus.SUCCEEDED
    final = np.array(outcome.data["final"])
    assert np.max(np.abs(final - goal)) < 0.01  # allowed_goal_tolerance
    dp, dr = pose_error(rig.tcp(final), rig.tcp(goal))
    assert dp < 1e-4 and dr < math.radians(0.01)
    assert outcome.planned_duration > 0.3 and outcome.actual_duration >= outcome.planned_duration
    assert outcome.configuration == "trajectory_tracking" and outcome.first_command_at is not None


def test_move_to_a_location_reaches_its_pose(rig):
    target = rig.tcp(joints(-0.4))
    rig.context.locations.add_locations([Location("spot", "world", Pose.from_matrix(target))])
    outcome = rig.skills.run("move_to", {"location": "spot", "phase": "POSE"})
    assert outcome, outcome.message
    assert outcome.data["location"] == "spot"
    reached = rig.tcp(rig.arm())
    dp, dr = pose_error(reached, target)
    assert dp < 1e-4 and dr < math.radians(0.01)


def test_configurations_switch_only_when_needed_and_change_which_controller_accepts(rig):
    assert rig.skills.run("move_joints", {"joints": joints(0.2)})
    switches_after_first = len(rig.switches)
    assert rig.skills.run("move_joints", {"joints": joints(0.3)})
    assert len(rig.switches) == switches_after_first  # the same configuration: no switch
    t0 = time.monotonic()
    fast = rig.skills.run("move_joints", {"joints": joints(0.9)})
    fast_time = time.monotonic() - t0
    slow = rig.skills.run("move_joints", {"joints": joints(0.3), "configuration": "compliant"})
    assert slow, slow.message
    assert slow.configuration == "compliant" and len(rig.switches) == switches_after_first + 1
    assert slow.actual_duration > 1.5 * fast_time  # the compliant controller caps the speed
    # under compliant, the trajectory controller is stopped: it refuses goals, naming itself
    from manipulation_framework.sim.trajectory import TrajectoryGoal, TrajectoryPoint

    jtc = rig.cell.controllers.controller("pos_joint_traj_controller")
    refused = jtc.submit(TrajectoryGoal(jtc.joints, (TrajectoryPoint(np.array(HOME), time=1.0),)), rig.cell.clock())
    assert "'pos_joint_traj_controller' is not running" in refused.message
    assert fast


def test_the_gripper_reaches_its_goal_on_nothing(rig):
    open_ = rig.skills.run("gripper", {"action": "open"})
    assert open_ and open_.data["reached_goal"]
    closed = rig.skills.run("gripper", {"action": "close", "width": 0.03})
    assert closed and closed.data["reached_goal"] and not closed.data["stalled"]
    assert abs(closed.data["position"] - 0.03) < 1e-3


def test_injected_faults_become_skill_failures_and_leave_the_arm_stopped(rig):
    rig.cell.faults.set("pos_joint_traj_controller", "abort_at", 0.4)
    aborted = rig.skills.run("move_joints", {"joints": joints(0.8)})
    assert aborted.code == Code.CONTROL_FAILED and "aborted at 40 %" in aborted.message
    time.sleep(0.1)
    assert rig.arm_speed() < 1e-3
    rig.cell.faults.set("pos_joint_traj_controller", "no_answer")
    before = rig.arm()
    silent = rig.skills.run("move_joints", {"joints": joints(0.0)})
    assert silent.code == Code.TIMED_OUT and "did not finish within" in silent.message
    expected = silent.planned_duration * 1.2 + 0.5
    assert expected <= silent.actual_duration < expected + 1.0  # the monitoring timeout, not more
    assert np.allclose(rig.arm(), before, atol=1e-3) and rig.arm_speed() < 1e-3
    rig.cell.faults.set("pos_joint_traj_controller", "none")
    rig.cell.faults.set("gripper_controller", "fail_to_close")
    jam = rig.skills.run("gripper", {"action": "close"})
    assert jam.code == Code.GRIPPER_FAILED and "did not move" in jam.message


def test_a_cancel_mid_trajectory_stops_the_arm_within_0_2_s(rig):
    cancel = threading.Event()
    result = {}
    worker = threading.Thread(
        target=lambda: result.update(o=rig.skills.run("move_joints", {"joints": joints(1.2)}, cancel))
    )
    worker.start()
    deadline = time.monotonic() + 5.0
    while rig.arm_speed() < 0.2 and time.monotonic() < deadline:
        time.sleep(0.005)
    assert rig.arm_speed() >= 0.2  # moving
    cancel.set()
    t0 = time.monotonic()
    while rig.arm_speed() > 1e-3 and time.monotonic() - t0 < 1.0:
        time.sleep(0.002)
    stopped_after = time.monotonic() - t0
    worker.join(timeout=5.0)
    assert stopped_after <= 0.2
    assert result["o"].status is SkillStatus.PREEMPTED and result["o"].code == Code.PREEMPTED


def test_bad_input_is_refused_with_its_own_code_and_nothing_moves(rig):
    before = rig.arm()
    cases = [
        ("teleport", {}, Code.UNKNOWN_SKILL, "unknown skill 'teleport'"),
        ("move_joints", {"joints": joints(0.2), "configuration": "juggling"}, Code.UNKNOWN_CONFIGURATION, "juggling"),
        ("start_configuration", {"name": "juggling"}, Code.UNKNOWN_CONFIGURATION, "juggling"),
        ("move_joints", {"joints": {"elbow": 1.0}}, Code.UNKNOWN_JOINT, "'elbow'"),
        ("move_joints", {"joints": [math.nan] * 6}, Code.INVALID_GOAL_CONSTRAINTS, "nan"),
        ("move_joints", {"joints": [0.0] * 5}, Code.INVALID_REQUEST, "6 values"),
        ("move_joints", {"goal": [0.0] * 6}, Code.INVALID_REQUEST, "unknown parameter"),
        ("tool", {"tool_id": "drill", "action": "start", "property_id": "M4"}, Code.UNKNOWN_TOOL, "'drill'"),
        (
            "tool",
            {"tool_id": "screwdriver", "action": "start", "torque": 99.0, "rpm": 100.0},
            Code.TOOL_FAILED,
            "torque",
        ),
        ("gripper", {"action": "close", "width": 0.5}, Code.INVALID_GRIPPER_COMMAND, "0.5"),
        ("gripper", {"action": "squeeze"}, Code.INVALID_REQUEST, "squeeze"),
        ("move_to", {"location": "nowhere"}, Code.UNKNOWN_NAME, "'nowhere'"),
        ("wait", {"duration": -1.0}, Code.INVALID_REQUEST, "duration"),
    ]
    for skill, params, code, words in cases:
        outcome = rig.skills.run(skill, params)
        assert outcome.code == code, f"{skill} {params}: {outcome.code.name} {outcome.message}"
        assert words.lower() in outcome.message.lower(), outcome.message
        assert not outcome
    assert np.allclose(rig.arm(), before, atol=1e-6)


def test_unknown_and_mismatched_controllers_are_refused(ur10_cell):
    rig = Rig(ur10_cell, {"configurations": {"trajectory_tracking": {"arm_controller": "ghost_controller"}}})
    try:
        outcome = rig.skills.run("move_joints", {"joints": joints(0.2)})
        assert outcome.code == Code.UNKNOWN_CONTROLLER and "'ghost_controller'" in outcome.message
    finally:
        rig.close()
    rig = Rig(ur10_cell, {"group": "manipulator"})
    try:
        executor = rig.context.executor
        original = executor.joints
        executor.joints = lambda controller: original(controller)[:5]  # a controller of 5 joints
        outcome = rig.skills.run("move_joints", {"joints": joints(0.2)})
        assert outcome.code == Code.JOINTS_MISMATCH and "nothing sent" in outcome.message
    finally:
        rig.close()


# ---- the lifecycle on scripted fakes ---------------------------------------------------------------


class Handle:
    def __init__(self, result=None):
        self.sent_at = time.monotonic()
        self.done_at = None
        self._result = result
        self.canceled = False

    def wait(self, timeout):
        if self._result is None and not self.canceled:
            time.sleep(min(timeout, 0.01))
            return False
        return True

    def cancel(self):
        self.canceled = True

    def result(self):
        return GoalResult(GoalState.PREEMPTED) if self.canceled else self._result


def test_one_outcome_exceptions_abort_and_cleanup_always_runs():
    calls = []

    class Boom(Skill):
        name = "boom"

        class Params:
            pass

        def update(self):
            self.handle = self.track(Handle())  # a goal still running when the hook raises
            raise RuntimeError("hook exploded")

        def terminate(self, status):
            calls.append((status, self.handle.canceled))

    outcome = Boom(None, None).run()
    assert outcome.status is SkillStatus.ABORTED and "hook exploded" in outcome.message
    assert calls == [(SkillStatus.ABORTED, True)]  # terminated once, after the goal was stopped

    class Fine(Skill):
        name = "fine"

        def update(self):
            return Step(Code.SUCCESS, "done")

        def terminate(self, status):
            raise ValueError("cleanup broke")

    broken = Fine(None, None).run()
    assert broken.status is SkillStatus.ABORTED and "cleanup failed" in broken.message

    class Slow(Skill):
        name = "slow"

        def update(self):
            time.sleep(0.01)
            return None

    cancel = threading.Event()
    threading.Timer(0.05, cancel.set).start()
    assert Slow(None, None).run(cancel).status is SkillStatus.PREEMPTED
    assert "move_to" in SKILLS and "start_configuration" in SKILLS


def test_execution_parameters_have_moveit_names_and_defaults():
    params = ExecutionParams()
    assert (params.allowed_execution_duration_scaling, params.allowed_goal_duration_margin) == (1.2, 0.5)
    assert params.allowed_start_tolerance == 0.01
    with pytest.raises(Exception, match="unknown key"):
        ExecutionParams.from_dict({"allowed_start_tolerence": 0.1})


class Silent:
    """A configuration manager (or controller manager) that does not answer for its first `calls` calls."""

    def __init__(self, inner, calls):
        self.inner, self.calls = inner, calls

    def __getattr__(self, name):
        method = getattr(self.inner, name)

        def call(*args, **kwargs):
            if self.calls > 0:
                self.calls -= 1
                raise ControlError("the configuration manager at /configuration_manager did not answer: unavailable")
            return method(*args, **kwargs)

        return call


def test_a_robot_interface_that_does_not_answer_is_an_outcome_never_an_exception(rig):
    rig.context.configurations = Silent(rig.context.configurations, 1000)
    outcome = rig.skills.run("move_joints", {"joints": joints(0.2)})
    assert outcome.code == Code.CONTROL_FAILED and outcome.status is SkillStatus.FAILED, outcome.message
    assert "did not answer" in outcome.message
    rig.context.configurations = Silent(rig.context.configurations.inner, 0)
    broken = rig.skills.run("gripper", {"action": "open", "width": float("nan")})
    assert broken.code == Code.INVALID_GRIPPER_COMMAND  # still an outcome


def test_waiting_for_the_robot_says_what_it_waits_for_and_ends_when_it_answers(rig, caplog):
    late = Silent(rig.context.configurations, 6)
    rig.context.configurations = late
    with caplog.at_level("INFO", logger="manipulation_framework.skills.manager"):
        waited = rig.skills.wait_for_robot(timeout=30, poll=0.05)
    assert late.calls == 0 and waited > 0.1
    said = [r.getMessage() for r in caplog.records]
    assert any("waiting" in m and "configuration manager" in m for m in said), said
    assert any("the robot answers" in m for m in said), said
    assert rig.context.waiting_for() == []


def test_a_robot_that_never_answers_is_named_after_the_timeout_and_a_missing_configuration_at_once(rig):
    rig.context.configurations = Silent(rig.context.configurations, 10**6)
    with pytest.raises(ControlError, match="still waiting for: the configuration manager"):
        rig.skills.wait_for_robot(timeout=0.3, poll=0.05)
    rig.context.configurations = rig.context.configurations.inner
    skills = read_yaml(SKILLS_YAML)["skills"]
    skills["configurations"]["fast"] = {"arm_controller": "pos_joint_traj_controller"}
    rig.context.config = SkillsConfig.from_dict(skills)
    with pytest.raises(ConfigError, match=r"'fast'.*not among the configuration manager's"):
        rig.skills.wait_for_robot(timeout=5)
