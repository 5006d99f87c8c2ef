#!/usr/bin/env python3
"""rostest: planning_server's location, scene and plan services through a real master."""

import math
import unittest
from pathlib import Path

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Pose
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from visualization_msgs.msg import MarkerArray

from manipulation_framework.model.geometry import matrix_to_pose
from manipulation_framework.msg import CollisionObject, ErrorCodes, Location
from manipulation_framework.robot.config import load_robot
from manipulation_framework.srv import (
    AddCollisionObjects,
    AddLocations,
    GetLocationIk,
    GetScene,
    ListLocations,
    Plan,
    RemoveCollisionObjects,
    RemoveLocations,
)

NS = "/planning_server/"
GROUP = "manipulator"
HOME = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
CELL = Path(__file__).resolve().parents[2] / "config" / "cells" / "ur10" / "cell.yaml"


def pose_msg(position, quat=(0.0, 0.0, 0.0, 1.0)):
    p = Pose()
    p.position.x, p.position.y, p.position.z = position
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = quat
    return p


class PlanningServerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("planning_server_test")
        rospy.wait_for_service(NS + "plan", timeout=120.0)
        call = lambda name, kind: rospy.ServiceProxy(NS + name, kind)  # noqa: E731
        cls.add = call("add_locations", AddLocations)
        cls.remove = call("remove_locations", RemoveLocations)
        cls.list = call("list_locations", ListLocations)
        cls.get_ik = call("get_location_ik", GetLocationIk)
        cls.add_objects = call("add_collision_objects", AddCollisionObjects)
        cls.remove_objects = call("remove_collision_objects", RemoveCollisionObjects)
        cls.scene = call("get_scene", GetScene)
        cls.plan = call("plan", Plan)
        cls.robot = load_robot(CELL)
        cls.states = rospy.Publisher("/joint_states", JointState, queue_size=1, latch=True)
        cls.states.publish(JointState(name=cls.robot.group(GROUP).joint_names, position=HOME))

    def location(self, name, q, frame="world"):
        """A location at the TCP of configuration q (10 cm approach, 15 cm leave along the tool axis)."""
        group = self.robot.group(GROUP)
        world = self.robot.model.rigid_transform("world", "base_link") @ group.fk(np.array(q))
        position, quat = matrix_to_pose(world)
        msg = Location(name=name, frame=frame, pose=pose_msg(position, quat))
        msg.approach_pose, msg.leave_pose = pose_msg((0, 0, -0.1)), pose_msg((0, 0, -0.15))
        return msg

    def joints(self, delta):
        q = list(HOME)
        q[0] += delta
        return q

    def names(self):
        return sorted(loc.name for loc in self.list().locations)

    def tearDown(self):
        extra = [n for n in self.names() if n not in ("bin_left", "bin_right")]
        if extra:
            self.remove(extra)
        ids = [o.id for o in self.scene().objects if o.id != "crate"]
        if ids:
            self.remove_objects(ids)

    def test_world_yaml_was_loaded(self):
        self.assertEqual(self.names(), ["bin_left", "bin_right"])
        self.assertIn("crate", [o.id for o in self.scene().objects])
        markers = rospy.wait_for_message(NS + "markers", MarkerArray, timeout=10.0)
        self.assertIn("locations", {m.ns for m in markers.markers})

    def test_add_list_and_get_ik(self):
        res = self.add([self.location("a", self.joints(0.4))], [])
        self.assertEqual(res.code.val, ErrorCodes.SUCCESS, res.message)
        self.assertIn("a", self.names())
        ik = self.get_ik("a", GROUP)
        self.assertEqual(ik.code.val, ErrorCodes.SUCCESS, ik.message)
        self.assertEqual(list(ik.ik.joint_names), self.robot.group(GROUP).joint_names)
        self.assertGreaterEqual(len(ik.ik.pose), 2)
        self.assertEqual(len(ik.ik.approach), len(ik.ik.pose))
        # the first solution is the preferred-side one: the configuration the pose came from
        self.assertTrue(any(np.allclose(s.positions, self.joints(0.4), atol=1e-6) for s in ik.ik.pose))

    def test_plan_reaches_the_cheapest_then_avoids_an_obstacle_there(self):
        self.add([self.location("near", self.joints(0.8)), self.location("far", self.joints(-1.2))], [])
        res = self.plan(group=GROUP, locations=["far", "near"], phase="pose", solution=-1, start=HOME)
        self.assertEqual(res.code.val, ErrorCodes.SUCCESS, res.message)
        self.assertEqual(res.location, "near")
        goals = [s.positions for n in ("near", "far") for s in self.get_ik(n, GROUP).ik.pose]
        cheapest = min(np.linalg.norm(np.array(g) - HOME) for g in goals)
        self.assertAlmostEqual(res.cost, cheapest, places=6)
        self.assertEqual(list(res.trajectory.joint_names), self.robot.group(GROUP).joint_names)
        self.assertTrue(np.allclose(res.trajectory.points[0].positions, HOME, atol=1e-6))
        # a crate where the cheapest location is: the plan goes to the other one
        tcp = self.robot.model.rigid_transform("world", "base_link") @ self.robot.group(GROUP).fk(
            np.array(self.joints(0.8))
        )
        box = CollisionObject(id="blocker", frame_id="world", pose=pose_msg(tcp[:3, 3]))
        box.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.2, 0.2, 0.2])]
        box.primitive_poses = [pose_msg((0, 0, 0))]
        self.assertEqual(self.add_objects([box]).code.val, ErrorCodes.SUCCESS)
        res = self.plan(group=GROUP, locations=["far", "near"], phase="pose", solution=-1, start=HOME)
        self.assertEqual(res.code.val, ErrorCodes.SUCCESS, res.message)
        self.assertEqual(res.location, "far")

    def test_start_defaults_to_joint_states(self):
        self.add([self.location("s", self.joints(0.5))], [])
        res = self.plan(group=GROUP, locations=["s"], phase="approach", solution=-1)
        self.assertEqual(res.code.val, ErrorCodes.SUCCESS, res.message)
        self.assertTrue(np.allclose(res.trajectory.points[0].positions, HOME, atol=1e-6))

    def test_bad_locations_get_codes_and_change_nothing(self):
        before = self.names()
        good = self.location("good", self.joints(0.2))
        nan = self.location("nan", self.joints(0.3))
        nan.pose.position.x = math.nan
        zero = self.location("zero", self.joints(0.3))
        zero.pose.orientation.w = zero.pose.orientation.x = zero.pose.orientation.y = zero.pose.orientation.z = 0.0
        cases = [
            (
                [good, self.location("tf", self.joints(0.3), frame="no_such_frame")],
                ErrorCodes.FRAME_TRANSFORM_FAILURE,
                "no_such_frame",
            ),
            ([good, good], ErrorCodes.DUPLICATE_NAME, "good"),
            ([good, self.location("", self.joints(0.3))], ErrorCodes.INVALID_NAME, "name"),
            ([good, nan], ErrorCodes.INVALID_GOAL_CONSTRAINTS, "nan"),
            ([good, zero], ErrorCodes.INVALID_GOAL_CONSTRAINTS, "zero"),
            ([self.location("bin_left", self.joints(0.3))], ErrorCodes.DUPLICATE_NAME, "bin_left"),
        ]
        for batch, code, word in cases:
            res = self.add(batch, [])
            self.assertEqual(res.code.val, code, res.message)
            self.assertIn(word, res.message.lower())
            self.assertEqual(self.names(), before)
        res = self.add([good], ["left_arm"])
        self.assertEqual(res.code.val, ErrorCodes.INVALID_GROUP_NAME, res.message)
        self.assertEqual(self.names(), before)

    def test_fifty_locations_with_one_unreachable_add_none(self):
        batch = [self.location(f"slot_{i:02d}", self.joints(-1.0 + 0.04 * i)) for i in range(50)]
        batch[23].pose.position.x = 9.0
        res = self.add(batch, [])
        self.assertEqual(res.code.val, ErrorCodes.NO_IK_SOLUTION, res.message)
        self.assertIn("slot_23", res.message)
        self.assertEqual(self.names(), ["bin_left", "bin_right"])

    def test_bad_plan_requests_get_codes(self):
        res = self.plan(group="left_arm", locations=["bin_left"], phase="pose", solution=-1, start=HOME)
        self.assertEqual(res.code.val, ErrorCodes.INVALID_GROUP_NAME, res.message)
        res = self.plan(group=GROUP, locations=["bin_left", "ghost"], phase="pose", solution=-1, start=HOME)
        self.assertEqual(res.code.val, ErrorCodes.UNKNOWN_NAME, res.message)
        self.assertIn("ghost", res.message)
        res = self.plan(group=GROUP, joint_goal=[0.0] * 5, start=HOME, solution=-1)
        self.assertEqual(res.code.val, ErrorCodes.INVALID_ROBOT_STATE, res.message)
        res = self.plan(group=GROUP, start=HOME, solution=-1)
        self.assertEqual(res.code.val, ErrorCodes.INVALID_GOAL_CONSTRAINTS, res.message)

    def test_moveits_plan_kinematic_path_plans_a_joint_goal_and_refuses_an_unknown_planner(self):
        # MoveIt's name and messages (issue 36): /plan_kinematic_path beside our own plan
        from moveit_msgs.msg import Constraints, JointConstraint, MotionPlanRequest, MoveItErrorCodes
        from moveit_msgs.srv import GetMotionPlan, QueryPlannerInterfaces

        rospy.wait_for_service("/plan_kinematic_path", timeout=30.0)
        plan = rospy.ServiceProxy("/plan_kinematic_path", GetMotionPlan)
        group = self.robot.group(GROUP)
        goal = self.joints(0.5)
        request = MotionPlanRequest(group_name=GROUP, allowed_planning_time=2.0)
        request.start_state.joint_state.name, request.start_state.joint_state.position = group.joint_names, HOME
        request.goal_constraints = [
            Constraints(
                joint_constraints=[
                    JointConstraint(joint_name=n, position=v, tolerance_above=1e-3, tolerance_below=1e-3, weight=1.0)
                    for n, v in zip(group.joint_names, goal)
                ]
            )
        ]
        answer = plan(request).motion_plan_response
        self.assertEqual(answer.error_code.val, MoveItErrorCodes.SUCCESS)
        trajectory = answer.trajectory.joint_trajectory
        self.assertEqual(list(trajectory.joint_names), group.joint_names)
        self.assertTrue(np.allclose(trajectory.points[0].positions, HOME, atol=1e-6))
        self.assertTrue(np.allclose(trajectory.points[-1].positions, goal, atol=1e-6))
        self.assertEqual(
            dict(zip(answer.trajectory_start.joint_state.name, answer.trajectory_start.joint_state.position))[
                group.joint_names[1]
            ],
            HOME[1],
        )
        request.planner_id = "MagicPlannerkConfigDefault"
        self.assertEqual(plan(request).motion_plan_response.error_code.val, MoveItErrorCodes.INVALID_GROUP_NAME)
        request.planner_id, request.group_name = "", "left_arm"
        self.assertEqual(plan(request).motion_plan_response.error_code.val, MoveItErrorCodes.INVALID_GROUP_NAME)
        interfaces = rospy.ServiceProxy("/query_planner_interface", QueryPlannerInterfaces)().planner_interfaces
        self.assertIn("CompiledRRTConnect", interfaces[0].planner_ids)

    def test_moveits_compute_fk_and_compute_ik_agree_with_each_other_and_refuse_with_moveits_codes(self):
        from moveit_msgs.msg import MoveItErrorCodes, RobotState
        from moveit_msgs.srv import GetPositionFK, GetPositionIK, GetPositionIKRequest

        rospy.wait_for_service("/compute_ik", timeout=30.0)
        fk, ik = rospy.ServiceProxy("/compute_fk", GetPositionFK), rospy.ServiceProxy("/compute_ik", GetPositionIK)
        group = self.robot.group(GROUP)
        state = RobotState()
        state.joint_state.name, state.joint_state.position = group.joint_names, self.joints(0.4)
        answer = fk(fk_link_names=[group.end_link], robot_state=state, header=rospy.Header(frame_id="world"))
        self.assertEqual(answer.error_code.val, MoveItErrorCodes.SUCCESS)
        expected = self.robot.model.rigid_transform("world", "base_link") @ group.fk(np.array(self.joints(0.4)))
        got = answer.pose_stamped[0].pose.position
        self.assertTrue(np.allclose([got.x, got.y, got.z], expected[:3, 3], atol=1e-6))
        request = GetPositionIKRequest()
        request.ik_request.group_name, request.ik_request.pose_stamped = GROUP, answer.pose_stamped[0]
        request.ik_request.ik_link_name = group.end_link  # the TCP, rigidly on the chain's tip (MoveIt's default)
        request.ik_request.robot_state, request.ik_request.avoid_collisions = state, True
        solved = ik(request)
        self.assertEqual(solved.error_code.val, MoveItErrorCodes.SUCCESS)
        q = dict(zip(solved.solution.joint_state.name, solved.solution.joint_state.position))
        self.assertTrue(np.allclose([q[n] for n in group.joint_names], self.joints(0.4), atol=1e-6))  # nearest the seed
        self.assertEqual(
            fk(fk_link_names=["no_link"], robot_state=state).error_code.val, MoveItErrorCodes.INVALID_LINK_NAME
        )
        request.ik_request.group_name = "left_arm"
        self.assertEqual(ik(request).error_code.val, MoveItErrorCodes.INVALID_GROUP_NAME)
        request.ik_request.group_name = GROUP
        request.ik_request.pose_stamped.pose.orientation.x = float("nan")
        self.assertEqual(ik(request).error_code.val, MoveItErrorCodes.INVALID_GOAL_CONSTRAINTS)
        request.ik_request.pose_stamped.pose.orientation.x = 0.0
        request.ik_request.pose_stamped.pose.position.x = 9.0  # out of reach
        self.assertEqual(ik(request).error_code.val, MoveItErrorCodes.NO_IK_SOLUTION)

    def test_moveits_check_state_validity_lists_the_contacts_of_a_state_in_the_crate(self):
        from moveit_msgs.msg import ContactInformation, RobotState
        from moveit_msgs.srv import GetStateValidity

        rospy.wait_for_service("/check_state_validity", timeout=30.0)
        check = rospy.ServiceProxy("/check_state_validity", GetStateValidity)
        group = self.robot.group(GROUP)
        state = RobotState()
        state.joint_state.name, state.joint_state.position = group.joint_names, HOME
        self.assertTrue(check(robot_state=state, group_name=GROUP).valid)
        low = list(HOME)
        low[1] = 0.6  # the shoulder down: the arm in the table
        state.joint_state.position = low
        answer = check(robot_state=state, group_name=GROUP)
        self.assertFalse(answer.valid)
        self.assertTrue(answer.contacts)
        self.assertTrue(
            all(
                c.body_type_1 in (ContactInformation.ROBOT_LINK, ContactInformation.ROBOT_ATTACHED)
                for c in answer.contacts
            )
        )
        self.assertFalse(check(robot_state=state, group_name="left_arm").valid)

    def test_a_plan_during_shutdown_is_refused_with_its_code(self):
        # the service object in this process, stopped as rospy's shutdown stops it
        from manipulation_framework.locations.manager import LocationsManager
        from manipulation_framework.robot.body import RobotBody
        from manipulation_framework.ros.planning_service import PlanningService
        from manipulation_framework.scene.acm import default_allowed
        from manipulation_framework.scene.planning_scene import PlanningScene
        from manipulation_framework.srv import PlanRequest

        body = RobotBody(self.robot.model)
        scene = PlanningScene(body, default_allowed(body, self.robot.urdf, samples=100))
        service = PlanningService(LocationsManager(scene, self.robot.groups))
        service.stop()
        res = service.plan(PlanRequest(group=GROUP, joint_goal=self.joints(0.5), start=HOME, solution=-1))
        self.assertEqual(res.code.val, ErrorCodes.SHUTTING_DOWN, res.message)
        self.assertIn("shutting down", res.message)

    def test_duplicate_object_is_rejected_and_the_scene_unchanged(self):
        version = self.scene().version
        box = CollisionObject(id="crate", frame_id="world", pose=pose_msg((0.5, 0.5, 1.0)))
        box.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.1, 0.1, 0.1])]
        box.primitive_poses = [pose_msg((0, 0, 0))]
        res = self.add_objects([box])
        self.assertEqual(res.code.val, ErrorCodes.DUPLICATE_NAME, res.message)
        self.assertEqual(self.scene().version, version)


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "planning_services", PlanningServerTest)
