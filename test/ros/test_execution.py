#!/usr/bin/env python3
"""rostest: skills executed on the simulated UR10 cell through a real master: goals reached within
tolerance, configurations switching controllers, the gripper on the simulated world, injected
faults, cancel, and bad input (issue 12)."""

import math
import threading
import time
import unittest
from pathlib import Path

import actionlib
import numpy as np
import rospy
import rostest
import yaml
from actionlib_msgs.msg import GoalStatus
from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal, FollowJointTrajectoryResult
from controller_manager_msgs.srv import ListControllers, SwitchController
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectoryPoint

from manipulation_framework.model.geometry import Pose, pose_error
from manipulation_framework.msg import ErrorCodes, RunSkillAction, RunSkillGoal
from manipulation_framework.robot.config import load_robot
from manipulation_framework.srv import SetFault

ROOT = Path(__file__).resolve().parents[2]
GROUP = "manipulator"
HOME = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
ARM = "pos_joint_traj_controller"
SOFT = "compliant_traj_controller"


class Outcome:
    """A RunSkill result with its data parsed (`parsed`)."""

    def __init__(self, msg) -> None:
        self.msg = msg
        self.parsed = yaml.safe_load(msg.data) if msg.data else {}

    def __getattr__(self, name):
        return getattr(self.msg, name)


class ExecutionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("execution_test")
        cls.skills = actionlib.SimpleActionClient("/planning_server/run_skill", RunSkillAction)
        assert cls.skills.wait_for_server(rospy.Duration(180.0)), "no run_skill"
        rospy.wait_for_service("/configuration_manager/start_configuration", timeout=60.0)
        cls.fault = rospy.ServiceProxy("/sim_cell/set_fault", SetFault)
        cls.list_controllers = rospy.ServiceProxy("/controller_manager/list_controllers", ListControllers)
        cls.switch = rospy.ServiceProxy("/controller_manager/switch_controller", SwitchController)
        cls.robot = load_robot(ROOT / "config" / "cells" / "ur10" / "cell.yaml")
        cls.group = cls.robot.group(GROUP)
        cls.world = yaml.safe_load((ROOT / "config" / "cells" / "ur10" / "world.yaml").read_text())
        cls.state = None
        cls.lock = threading.Lock()
        rospy.Subscriber("/joint_states", JointState, cls._on_state, queue_size=50)
        rospy.wait_for_message("/joint_states", JointState, timeout=30.0)

    @classmethod
    def _on_state(cls, msg):
        with cls.lock:
            cls.state = msg

    def arm(self):
        with self.lock:
            index = {n: i for i, n in enumerate(self.state.name)}
            q = np.array([self.state.position[index[n]] for n in self.group.joint_names])
            v = np.array([self.state.velocity[index[n]] for n in self.group.joint_names])
        return q, v

    def run_skill(self, skill, timeout=60.0, **params):
        self.skills.send_goal(RunSkillGoal(skill=skill, parameters=yaml.safe_dump(params, default_flow_style=True)))
        self.assertTrue(self.skills.wait_for_result(rospy.Duration(timeout)), f"{skill}: no result")
        return Outcome(self.skills.get_result())

    def expect(self, result, code, *words):
        self.assertEqual(result.code.val, code, result.message)
        for word in words:
            self.assertIn(word.lower(), result.message.lower())

    def tcp(self, q):
        return self.robot.model.rigid_transform("world", "base_link") @ self.group.fk(np.asarray(q))

    def setUp(self):
        self.fault(ARM, "none", 0.0)
        self.fault("gripper_controller", "none", 0.0)
        self.fault("screwdriver", "none", 0.0)
        self.expect(self.run_skill("start_configuration", name="trajectory_tracking"), ErrorCodes.SUCCESS)

    def tearDown(self):
        self.fault(ARM, "none", 0.0)
        self.fault("gripper_controller", "none", 0.0)

    # ---- reaching goals ----------------------------------------------------------------------
    def test_a_planned_trajectory_reaches_its_goal_within_tolerance(self):
        self.expect(self.run_skill("move_joints", joints=HOME), ErrorCodes.SUCCESS)
        entry = next(e for e in self.world["locations"] if e["name"] == "bin_left")
        target = Pose.from_list(entry["pose"]).matrix()
        result = self.run_skill("move_to", location="bin_left", phase="pose")
        self.expect(result, ErrorCodes.SUCCESS, "executed on pos_joint_traj_controller")
        final = np.array(result.parsed["final"])
        q, v = self.arm()
        self.assertLess(float(np.max(np.abs(q - final))), 1e-3)
        dp, dr = pose_error(self.tcp(q), target)
        rospy.loginfo(
            "reached bin_left: TCP %.3g mm, %.3g deg from the target; joints %.3g rad",
            1000 * dp,
            math.degrees(dr),
            float(np.max(np.abs(q - final))),
        )
        self.assertLess(dp, 1e-4)  # 0.1 mm
        self.assertLess(math.degrees(dr), 0.01)
        goal = self.group.ik(np.linalg.inv(self.robot.model.rigid_transform("world", "base_link")) @ target)
        self.assertLess(min(float(np.max(np.abs(s - q))) for s in goal.solutions), 0.01)  # joints vs goal
        self.assertGreater(result.planned_duration, 0.2)
        self.assertGreaterEqual(result.actual_duration, result.planned_duration)

    def test_switching_configurations_changes_which_controller_accepts_goals(self):
        q, _ = self.arm()
        direct = actionlib.SimpleActionClient(f"/{ARM}/follow_joint_trajectory", FollowJointTrajectoryAction)
        soft = actionlib.SimpleActionClient(f"/{SOFT}/follow_joint_trajectory", FollowJointTrajectoryAction)
        self.assertTrue(direct.wait_for_server(rospy.Duration(10)) and soft.wait_for_server(rospy.Duration(10)))

        def hold_goal():
            goal = FollowJointTrajectoryGoal()
            goal.trajectory.joint_names = self.group.joint_names
            goal.trajectory.points = [JointTrajectoryPoint(positions=list(q), time_from_start=rospy.Duration(0.5))]
            return goal

        self.expect(self.run_skill("start_configuration", name="compliant"), ErrorCodes.SUCCESS)
        states = {c.name: c.state for c in self.list_controllers().controller}
        self.assertEqual((states[ARM], states[SOFT], states["gripper_controller"]), ("stopped", "running", "running"))
        direct.send_goal_and_wait(hold_goal(), rospy.Duration(5))
        self.assertEqual(direct.get_state(), GoalStatus.REJECTED)
        self.assertIn("'pos_joint_traj_controller' is not running", direct.get_goal_status_text())
        soft.send_goal_and_wait(hold_goal(), rospy.Duration(10))
        self.assertEqual(soft.get_state(), GoalStatus.SUCCEEDED)
        self.expect(self.run_skill("start_configuration", name="trajectory_tracking"), ErrorCodes.SUCCESS)
        states = {c.name: c.state for c in self.list_controllers().controller}
        self.assertEqual((states[ARM], states[SOFT]), ("running", "stopped"))
        direct.send_goal_and_wait(hold_goal(), rospy.Duration(10))
        self.assertEqual(direct.get_state(), GoalStatus.SUCCEEDED)
        # ros_control semantics through the real services: STRICT refuses a conflict, changing nothing
        self.assertFalse(self.switch(start_controllers=[SOFT], stop_controllers=[], strictness=2).ok)
        self.assertEqual({c.name: c.state for c in self.list_controllers().controller}[ARM], "running")

    def test_the_gripper_stalls_on_an_object_and_reaches_its_goal_on_nothing(self):
        self.expect(self.run_skill("gripper", action="open"), ErrorCodes.SUCCESS)
        self.expect(self.run_skill("move_to", location="bin_right", phase="approach"), ErrorCodes.SUCCESS)
        nothing = self.run_skill("gripper", action="close", width=0.02)
        self.expect(nothing, ErrorCodes.SUCCESS, "nothing held")
        self.assertTrue(nothing.parsed["reached_goal"] and not nothing.parsed["stalled"])
        self.expect(self.run_skill("gripper", action="open"), ErrorCodes.SUCCESS)
        approach = self.run_skill("move_to", location="part_a", phase="approach")
        self.expect(approach, ErrorCodes.SUCCESS)
        k = approach.parsed["solution"]
        self.expect(self.run_skill("move_to", location="part_a", phase="pose", cartesian=True, solution=k), 1)
        grasp = self.run_skill("gripper", action="close")
        self.expect(grasp, ErrorCodes.SUCCESS, "stalled")
        self.assertTrue(grasp.parsed["stalled"] and not grasp.parsed["reached_goal"])
        self.assertAlmostEqual(grasp.parsed["position"], 0.04, delta=0.002)  # part_a is 4 cm wide
        self.expect(self.run_skill("gripper", action="open"), ErrorCodes.SUCCESS)  # left where it was
        self.expect(self.run_skill("move_to", location="part_a", phase="leave", cartesian=True, solution=k), 1)

    # ---- faults and cancel --------------------------------------------------------------------
    def assert_stopped(self):
        time.sleep(0.15)
        _, v = self.arm()
        self.assertLess(float(np.max(np.abs(v))), 1e-3)

    def test_injected_faults_become_skill_failures_and_leave_the_arm_stopped(self):
        self.assertTrue(self.fault(ARM, "abort_at", 0.5).ok)
        aborted = self.run_skill("move_joints", joints=[0.8] + HOME[1:])
        self.expect(aborted, ErrorCodes.CONTROL_FAILED, "aborted at 50 %")
        self.assert_stopped()
        self.assertTrue(self.fault(ARM, "no_answer", 0.0).ok)
        silent = self.run_skill("move_joints", joints=HOME)
        self.expect(silent, ErrorCodes.TIMED_OUT, "did not finish within")
        allowed = silent.planned_duration * 1.2 + 0.5
        self.assertLess(silent.actual_duration, allowed + 1.5)  # within the monitoring timeout (+ the stop)
        self.assert_stopped()
        self.fault(ARM, "none", 0.0)
        self.assertTrue(self.fault("gripper_controller", "fail_to_close", 0.0).ok)
        self.expect(self.run_skill("gripper", action="close"), ErrorCodes.GRIPPER_FAILED, "did not move")
        self.assertTrue(self.fault("screwdriver", "fail", 0.0).ok)
        self.expect(
            self.run_skill("tool", tool_id="screwdriver", action="start", property_id="M4"),
            ErrorCodes.TOOL_FAILED,
            "injected fault",
        )
        self.assertFalse(self.fault(ARM, "explode", 0.0).ok)

    def test_a_cancel_mid_trajectory_stops_the_arm_within_0_2_s(self):
        self.expect(self.run_skill("move_joints", joints=[-0.8] + HOME[1:]), ErrorCodes.SUCCESS)
        params = yaml.safe_dump({"joints": [1.2] + HOME[1:]}, default_flow_style=True)
        self.skills.send_goal(RunSkillGoal(skill="move_joints", parameters=params))
        deadline = time.monotonic() + 10
        while float(np.max(np.abs(self.arm()[1]))) < 0.3 and time.monotonic() < deadline:
            time.sleep(0.005)
        self.assertGreater(float(np.max(np.abs(self.arm()[1]))), 0.3)
        self.skills.cancel_goal()
        t0 = time.monotonic()
        while float(np.max(np.abs(self.arm()[1]))) > 1e-3 and time.monotonic() - t0 < 2.0:
            time.sleep(0.002)
        stopped_after = time.monotonic() - t0
        rospy.loginfo("arm stopped %.3f s after the cancel", stopped_after)
        self.assertLess(stopped_after, 0.2)
        self.skills.wait_for_result(rospy.Duration(10))
        self.assertEqual(self.skills.get_state(), GoalStatus.PREEMPTED)
        self.assertEqual(self.skills.get_result().code.val, ErrorCodes.PREEMPTED)

    # ---- bad input --------------------------------------------------------------------------
    def test_bad_input_gets_its_own_code_and_nothing_moves(self):
        before, _ = self.arm()
        cases = [
            ("teleport", {}, ErrorCodes.UNKNOWN_SKILL, "teleport"),
            (
                "move_joints",
                {"joints": HOME, "configuration": "juggling"},
                ErrorCodes.UNKNOWN_CONFIGURATION,
                "juggling",
            ),
            ("move_joints", {"joints": {"elbow": 1.0}}, ErrorCodes.UNKNOWN_JOINT, "elbow"),
            ("move_joints", {"joints": [float("nan")] * 6}, ErrorCodes.INVALID_GOAL_CONSTRAINTS, "nan"),
            ("tool", {"tool_id": "drill", "action": "start"}, ErrorCodes.UNKNOWN_TOOL, "drill"),
            ("gripper", {"action": "close", "width": 0.9}, ErrorCodes.INVALID_GRIPPER_COMMAND, "0.9"),
            ("move_to", {"location": "nowhere"}, ErrorCodes.UNKNOWN_NAME, "nowhere"),
            ("move_joints", {"goal": HOME}, ErrorCodes.INVALID_REQUEST, "unknown parameter"),
        ]
        for skill, params, code, word in cases:
            result = self.run_skill(skill, **params)
            self.expect(result, code, word)
            self.assertEqual(self.skills.get_state(), GoalStatus.ABORTED)
        self.skills.send_goal(RunSkillGoal(skill="wait", parameters="[not, a, mapping]"))
        self.skills.wait_for_result(rospy.Duration(10))
        self.assertEqual(self.skills.get_result().code.val, ErrorCodes.INVALID_REQUEST)
        # a trajectory whose joints do not match the controller: the controller refuses it
        direct = actionlib.SimpleActionClient(f"/{ARM}/follow_joint_trajectory", FollowJointTrajectoryAction)
        direct.wait_for_server(rospy.Duration(10))
        goal = FollowJointTrajectoryGoal()
        goal.trajectory.joint_names = self.group.joint_names[:5]
        goal.trajectory.points = [JointTrajectoryPoint(positions=[0.0] * 5, time_from_start=rospy.Duration(1.0))]
        direct.send_goal_and_wait(goal, rospy.Duration(5))
        self.assertEqual(direct.get_state(), GoalStatus.REJECTED)
        self.assertEqual(direct.get_result().error_code, FollowJointTrajectoryResult.INVALID_JOINTS)
        after, _ = self.arm()
        self.assertLess(float(np.max(np.abs(after - before))), 1e-4)


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "execution", ExecutionTest)
