#!/usr/bin/env python3
"""rostest: ~compute_fk / ~compute_ik of kinematics_server through a real master."""

import math
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseStamped

from manipulation_framework.msg import ErrorCodes
from manipulation_framework.srv import GetPositionFK, GetPositionIK

GROUP = "manipulator"
HOME = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]


class KinematicsServiceTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("kinematics_service_test")
        rospy.wait_for_service("/kinematics_server/compute_ik", timeout=60.0)
        cls.fk = rospy.ServiceProxy("/kinematics_server/compute_fk", GetPositionFK)
        cls.ik = rospy.ServiceProxy("/kinematics_server/compute_ik", GetPositionIK)

    def target(self, q, frame="world"):
        res = self.fk(group=GROUP, positions=q, frame_id=frame)
        self.assertEqual(res.code.val, ErrorCodes.SUCCESS, res.message)
        return PoseStamped(header=res.pose.header, pose=res.pose.pose)

    def solve(self, pose, group=GROUP, seed=()):
        return self.ik(group=group, pose=pose, max_solutions=0, seed=list(seed), timeout=0.0)

    def test_fk_of_home_in_world(self):
        pose = self.target(HOME)
        p = pose.pose.position
        # base_link 0.8 m up on the table; upper arm vertical, forearm level, wrist and the
        # 0.2 m gripper pointing down: x = a3 + d5, y = d4, z = 0.8 + d1 + a2 - d6 - 0.2
        self.assertAlmostEqual(p.x, 0.5723 + 0.1157, places=4)
        self.assertAlmostEqual(p.y, 0.163941, places=4)
        self.assertAlmostEqual(p.z, 0.8 + 0.1273 + 0.612 - 0.0922 - 0.2, places=4)
        self.assertEqual(pose.header.frame_id, "world")

    def test_robot_description_is_published(self):
        urdf = rospy.get_param("/robot_description")
        self.assertIn("gripper_tcp", urdf)
        self.assertIn("shoulder_pan_joint", urdf)

    def test_ik_round_trip_every_solution(self):
        q = [0.7, -1.1, 1.3, -1.6, -1.2, 0.4]
        pose = self.target(q)
        res = self.solve(pose)
        self.assertEqual(res.code.val, ErrorCodes.SUCCESS, res.message)
        self.assertEqual(res.solver, "ur_analytic")
        self.assertEqual(len(res.solutions), 8)
        self.assertEqual(list(res.costs), sorted(res.costs))
        self.assertTrue(any(max(abs(a - b) for a, b in zip(s.positions, q)) < 1e-6 for s in res.solutions))
        for sol in res.solutions:
            back = self.fk(group=GROUP, positions=sol.positions, frame_id="world").pose.pose
            self.assertLess(
                math.dist(
                    (back.position.x, back.position.y, back.position.z),
                    (pose.pose.position.x, pose.pose.position.y, pose.pose.position.z),
                ),
                1e-6,
            )

    def test_non_normalised_quaternion_is_accepted(self):
        pose = self.target(HOME)
        o = pose.pose.orientation
        o.x, o.y, o.z, o.w = 2 * o.x, 2 * o.y, 2 * o.z, 2 * o.w
        self.assertEqual(self.solve(pose).code.val, ErrorCodes.SUCCESS)

    def test_unreachable_pose(self):
        pose = self.target(HOME)
        pose.pose.position.x = 4.0
        res = self.solve(pose)
        self.assertEqual(res.code.val, ErrorCodes.NO_IK_SOLUTION)
        self.assertEqual(len(res.solutions), 0)
        self.assertIn("unreachable", res.message)

    def test_bad_inputs_get_specific_codes(self):
        good = self.target(HOME)
        cases = []
        nan = self.target(HOME)
        nan.pose.position.y = float("nan")
        cases.append((self.solve(nan), ErrorCodes.INVALID_GOAL_CONSTRAINTS, "NaN"))
        zero = self.target(HOME)
        zero.pose.orientation.x = zero.pose.orientation.y = zero.pose.orientation.z = zero.pose.orientation.w = 0.0
        cases.append((self.solve(zero), ErrorCodes.INVALID_GOAL_CONSTRAINTS, "quaternion is zero"))
        cases.append((self.solve(good, group="arm"), ErrorCodes.INVALID_GROUP_NAME, "unknown move group 'arm'"))
        unknown_frame = self.target(HOME)
        unknown_frame.header.frame_id = "camera_link"
        cases.append((self.solve(unknown_frame), ErrorCodes.INVALID_LINK_NAME, "camera_link"))
        cases.append((self.solve(good, seed=[0.0, 1.0]), ErrorCodes.INVALID_ROBOT_STATE, "expected 6"))
        cases.append(
            (self.fk(group=GROUP, positions=[0.0] * 5, frame_id=""), ErrorCodes.INVALID_ROBOT_STATE, "expected 6")
        )
        cases.append(
            (
                self.fk(group=GROUP, positions=HOME, frame_id="wrist_1_link"),
                ErrorCodes.FRAME_TRANSFORM_FAILURE,
                "not rigidly connected",
            )
        )
        for res, code, fragment in cases:
            self.assertEqual(res.code.val, code, res.message)
            self.assertIn(fragment, res.message)
        # the server is still healthy after every rejection
        self.assertEqual(self.solve(good).code.val, ErrorCodes.SUCCESS)

    def test_a_huge_quaternion_is_solved_as_its_rotation_not_the_identity(self):
        q = [0.7, -1.1, 1.3, -1.6, -1.2, 0.4]
        pose = self.target(q)
        o = pose.pose.orientation
        largest = max(abs(o.x), abs(o.y), abs(o.z), abs(o.w))
        o.x, o.y, o.z, o.w = (1e300 * v / largest for v in (o.x, o.y, o.z, o.w))
        res = self.solve(pose)
        self.assertEqual(res.code.val, ErrorCodes.SUCCESS, res.message)
        self.assertTrue(any(max(abs(a - b) for a, b in zip(s.positions, q)) < 1e-6 for s in res.solutions))

    def test_seeds_outside_the_limits_are_refused_naming_the_joint(self):
        pose = self.target(HOME)
        for value in (100.0, 1e10, 1e300):
            res = self.solve(pose, seed=[value] * 6)
            self.assertEqual(res.code.val, ErrorCodes.INVALID_ROBOT_STATE, res.message)
            self.assertIn("seed joint 'shoulder_pan_joint'", res.message)
            self.assertLess(len(res.message), 200)
        self.assertEqual(self.solve(pose, seed=HOME).code.val, ErrorCodes.SUCCESS)

    def test_frames_with_a_leading_slash_and_long_names(self):
        world = self.fk(group=GROUP, positions=HOME, frame_id="world")
        slash = self.fk(group=GROUP, positions=HOME, frame_id="/world")
        self.assertEqual(slash.code.val, ErrorCodes.SUCCESS, slash.message)
        self.assertAlmostEqual(slash.pose.pose.position.z, world.pose.pose.position.z, places=9)
        pose = self.target(HOME)
        pose.header.frame_id = "/world"
        self.assertEqual(self.solve(pose).code.val, ErrorCodes.SUCCESS)
        res = self.solve(pose, group="g" * 10_000)
        self.assertEqual(res.code.val, ErrorCodes.INVALID_NAME, res.message)
        self.assertLess(len(res.message), 300)
        res = self.ik(group=GROUP, pose=pose, max_solutions=0, seed=[], timeout=-1.0)
        self.assertEqual(res.code.val, ErrorCodes.INVALID_REQUEST, res.message)


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "kinematics_service", KinematicsServiceTest)
