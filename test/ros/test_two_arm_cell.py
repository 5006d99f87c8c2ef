#!/usr/bin/env python3
"""rostest on make demo's launch file with the two-arm cell (issue 35): the mission through the planning
node's per-arm action servers, its together steps moving both arms at the same time; the simulated cell's
ground truth (every control cycle checked for the two arms' links in contact) shows they never touch; the
world model agrees with the simulated world; both arms, as the one group both_arms, planned through plan,
the trajectory free of contacts between its samples; a pose goal for that group refused with its reason."""

import threading
import unittest

import numpy as np
import rospy
import rostest
from sensor_msgs.msg import JointState

from manipulation_framework.actions.mission import parse_mission, run_mission
from manipulation_framework.collision import CollisionChecker
from manipulation_framework.collision.fcl_reference import ReferenceChecker
from manipulation_framework.model.yaml_file import read_yaml
from manipulation_framework.msg import ErrorCodes
from manipulation_framework.planning.paths import densify
from manipulation_framework.robot.config import load_robot
from manipulation_framework.robot.resources import resolve_uri
from manipulation_framework.ros.mission_client import ActionsClient
from manipulation_framework.scene.planning_scene import PlanningScene
from manipulation_framework.srv import GetSimWorld, ListObjects, Plan, PlanRequest
from manipulation_framework.testing import BOTH_ARMS_GOAL, BOTH_ARMS_START, answer_disagreements

SERVER = "/planning_server"
ARMS = ("left_arm", "right_arm")
FOLDER = resolve_uri("package://manipulation_framework/config/cells/two_arm")
#: rad/s: an arm is moving when one of its joints is faster than this
MOVING = 0.05


class TwoArmCellTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("two_arm_cell_test")
        cls.clients = {arm: ActionsClient(SERVER, arm, wait=300.0) for arm in ARMS}
        for name in ("plan", "list_objects", "reset_world_model"):
            rospy.wait_for_service(f"{SERVER}/{name}", timeout=120.0)
        rospy.wait_for_service("/sim_cell/get_world", timeout=60.0)
        cls.plan = rospy.ServiceProxy(f"{SERVER}/plan", Plan)
        cls.list_objects = rospy.ServiceProxy(f"{SERVER}/list_objects", ListObjects)
        cls.sim_world = rospy.ServiceProxy("/sim_cell/get_world", GetSimWorld)
        cls.robot = load_robot(FOLDER / "cell.yaml")
        cls.lock = threading.Lock()
        cls.moving: list[tuple[float, bool, bool]] = []  # (stamp, left moving, right moving)
        joints = {arm: set(cls.robot.group(arm).joint_names) for arm in ARMS}

        def on_joints(msg):
            speed = dict(zip(msg.name, np.abs(msg.velocity)))
            flags = [any(speed.get(n, 0.0) > MOVING for n in joints[arm]) for arm in ARMS]
            with cls.lock:
                cls.moving.append((msg.header.stamp.to_sec(), *flags))

        cls.subscriber = rospy.Subscriber("/joint_states", JointState, on_joints, queue_size=50)

    def both_moving_seconds(self, since: float) -> float:
        """How long both arms moved at the same time since `since` (ROS time, s)."""
        with self.lock:
            rows = [r for r in self.moving if r[0] >= since]
        return sum(b[0] - a[0] for a, b in zip(rows, rows[1:]) if a[1] and a[2])

    def test_2_the_mission_moves_both_arms_at_once_and_the_ground_truth_shows_they_never_touch(self):
        before = self.sim_world()
        started = rospy.get_time()
        steps = parse_mission(read_yaml(FOLDER / "mission.yaml")["mission"], "mission")
        self.assertTrue(any(s.together for s in steps))
        runs = {arm: client.run for arm, client in self.clients.items()}
        report = run_mission(steps, runs["left_arm"], arms=runs)
        self.assertTrue(report.ok, report.table() + "\n" + report.message)
        placed = {r.slot for r in report.records if r.action == "place"}
        self.assertEqual(len(placed), 6, report.table())  # three cubes into each arm's tray
        self.assertGreater(self.both_moving_seconds(started), 3.0, "the arms did not move at the same time")
        after = self.sim_world()
        rospy.loginfo(
            "two arms: %d control cycles checked, %d in contact, closest %.1f mm (%s)",
            after.arms_ticks - before.arms_ticks,
            after.arms_contacts - before.arms_contacts,
            1000 * after.arms_closest,
            " / ".join(after.arms_closest_links),
        )
        self.assertGreater(after.arms_ticks - before.arms_ticks, 500 * 10)  # the mission's seconds at 500 Hz
        self.assertEqual(after.arms_contacts, 0)
        self.assertGreater(after.arms_closest, 0.0)
        self.assertEqual(answer_disagreements(self.list_objects().objects, after), [])

    def test_1_both_arms_plan_as_one_group_through_plan_free_between_the_samples(self):
        # plan only (nothing moves), in the world as configured: before the mission fills the trays
        group = self.robot.group("both_arms")
        answer = self.plan(
            PlanRequest(group="both_arms", joint_goal=BOTH_ARMS_GOAL, start=BOTH_ARMS_START, solution=-1)
        )
        self.assertEqual(answer.code.val, ErrorCodes.SUCCESS, answer.message)
        trajectory = answer.trajectory
        self.assertEqual(list(trajectory.joint_names), group.joint_names)  # 12 joints, left then right
        positions = np.array([p.positions for p in trajectory.points])
        self.assertTrue(np.allclose(positions[0], BOTH_ARMS_START) and np.allclose(positions[-1], BOTH_ARMS_GOAL))
        # the straight line is blocked by the arms themselves; what was planned is free, re-checked here on the
        # robot alone (its links, the two arms against each other): every 0.001 rad, and by plain FCL
        samples = int(rospy.get_param(f"{SERVER}/acm_samples", 2000))  # the allowed pairs the node has
        scene = PlanningScene.of_cell(self.robot, acm_samples=samples)
        checker = CollisionChecker(scene.body, scene.snapshot(), group.chain)
        line = densify(np.array([BOTH_ARMS_START, BOTH_ARMS_GOAL]), 0.01)
        self.assertFalse(checker.valid_states(line).all())
        dense = densify(positions, 0.001)
        hits = {(c.a, c.b) for q in dense[~checker.valid_states(dense)][:5] for c in checker.contacts(q)}
        self.assertEqual(hits, set(), "the planned trajectory has contacts between its samples")
        # and every pair of the two arms is checked: none is allowed to touch for having been apart in samples
        allowed = scene.snapshot().allowed
        self.assertFalse(
            any(
                allowed.allowed(a, b)
                for a in scene.body.links
                for b in scene.body.links
                if a.startswith("left_") and b.startswith("right_")
            )
        )
        reference = ReferenceChecker(scene.body, scene.snapshot(), group.chain)
        self.assertTrue(all(reference.valid(q) for q in densify(positions, 0.05)))

    def test_3_a_pose_goal_for_the_group_of_both_arms_is_refused_naming_its_members(self):
        request = PlanRequest(group="both_arms", solution=-1, start=BOTH_ARMS_START)
        request.pose_goal.header.frame_id = "world"
        request.pose_goal.pose.orientation.w = 1.0
        answer = self.plan(request)
        self.assertEqual(answer.code.val, ErrorCodes.INVALID_GOAL_CONSTRAINTS, answer.message)
        self.assertIn("ask IK of left_arm or right_arm", answer.message)


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "two_arm_cell", TwoArmCellTest)
