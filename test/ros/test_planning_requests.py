#!/usr/bin/env python3
"""rostest: every planning_server service called through a real master; bad requests get their own
code and a message with the key words, and change nothing (issue 11)."""

import math
import time
import unittest
from pathlib import Path

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import Pose, PoseStamped, TransformStamped
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from std_srvs.srv import Trigger

from manipulation_framework.model.geometry import matrix_to_pose
from manipulation_framework.msg import CollisionObject, ErrorCodes, Location
from manipulation_framework.robot.config import load_robot
from manipulation_framework.srv import (
    AddCollisionObjects,
    AddLocations,
    AttachObject,
    DetachObject,
    GetLocationIk,
    GetScene,
    ListCollisionObjects,
    ListLocations,
    MoveCollisionObject,
    Plan,
    RemoveCollisionObjects,
    RemoveLocations,
)

NS = "/planning_server/"
GROUP = "manipulator"
HOME = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
CELL = Path(__file__).resolve().parents[2] / "config" / "cells" / "ur10" / "cell.yaml"
FIXTURE_FRAME = "fixture_plate"  # published on TF by this test, not a robot link


def pose_msg(position=(0.0, 0.0, 0.0), quat=(0.0, 0.0, 0.0, 1.0)):
    p = Pose()
    p.position.x, p.position.y, p.position.z = position
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = quat
    return p


def box_msg(oid, position, size=(0.1, 0.1, 0.1), frame="world", quat=(0, 0, 0, 1)):
    msg = CollisionObject(id=oid, frame_id=frame, pose=pose_msg(position, quat))
    msg.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=list(size))]
    msg.primitive_poses = [pose_msg()]
    return msg


class PlanningRequestsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("planning_requests_test")
        rospy.wait_for_service(NS + "plan", timeout=120.0)
        services = {
            "add_locations": AddLocations,
            "remove_locations": RemoveLocations,
            "list_locations": ListLocations,
            "get_location_ik": GetLocationIk,
            "add_collision_objects": AddCollisionObjects,
            "remove_collision_objects": RemoveCollisionObjects,
            "move_collision_object": MoveCollisionObject,
            "list_collision_objects": ListCollisionObjects,
            "attach_object": AttachObject,
            "detach_object": DetachObject,
            "clear_octomap": Trigger,
            "get_scene": GetScene,
            "plan": Plan,
        }
        for name, kind in services.items():
            setattr(cls, name, rospy.ServiceProxy(NS + name, kind))
        cls.robot = load_robot(CELL)
        cls.group = cls.robot.group(GROUP)
        cls.states = rospy.Publisher("/joint_states", JointState, queue_size=10, latch=True)
        cls.publish_state(HOME)
        cls.broadcaster = tf2_ros.StaticTransformBroadcaster()
        plate = TransformStamped()
        plate.header.frame_id, plate.child_frame_id = "world", FIXTURE_FRAME
        plate.transform.translation.x, plate.transform.translation.z = 0.5, 0.8
        plate.transform.rotation.w = 1.0
        cls.broadcaster.sendTransform(plate)
        cls.rosout = []
        rospy.Subscriber("/rosout", Log, lambda m: cls.rosout.append(m.msg))
        time.sleep(0.5)

    @classmethod
    def publish_state(cls, q):
        cls.states.publish(JointState(name=cls.robot.group(GROUP).joint_names, position=list(q)))
        time.sleep(0.2)

    def tcp(self, q, frame="world"):
        world = self.robot.model.rigid_transform("world", "base_link") @ self.group.fk(np.array(q))
        if frame == FIXTURE_FRAME:
            world = np.linalg.inv(np.array([[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 0.8], [0, 0, 0, 1.0]])) @ world
        return world

    def location(self, name, q, frame="world"):
        position, quat = matrix_to_pose(self.tcp(q, frame))
        msg = Location(name=name, frame=frame, pose=pose_msg(position, quat))
        msg.approach_pose, msg.leave_pose = pose_msg((0, 0, -0.1)), pose_msg((0, 0, -0.15))
        return msg

    def joints(self, delta):
        q = list(HOME)
        q[0] += delta
        return q

    def state(self):
        """What a refused request must leave as it was: locations, scene objects and their poses."""
        scene = self.get_scene()
        objects = {o.id: (o.pose.position.x, o.pose.position.y, o.pose.position.z) for o in scene.objects}
        names = sorted(loc.name for loc in self.list_locations().locations)
        return scene.version, names, objects, sorted(scene.attached_ids)

    def expect(self, response, code, *words):
        self.assertEqual(response.code.val, code, response.message)
        for word in words:
            self.assertIn(word.lower(), response.message.lower())
        self.assertLess(len(response.message), 1000, response.message[:200])

    def tearDown(self):
        self.publish_state(HOME)
        scene = self.get_scene()
        for oid in scene.attached_ids:
            self.detach_object(oid)
        extra = [o.id for o in self.get_scene().objects if o.id != "crate"]
        if extra:
            self.expect(self.remove_collision_objects(extra), ErrorCodes.SUCCESS)
        names = [n.name for n in self.list_locations().locations if n.name not in ("bin_left", "bin_right")]
        if names:
            self.expect(self.remove_locations(names), ErrorCodes.SUCCESS)

    # ---- collision objects ------------------------------------------------------------------
    def test_bad_objects_are_refused_and_change_nothing(self):
        before = self.state()
        garbage = Path(rospy.get_param("~tmp", "/tmp")) / f"garbage_{time.time_ns()}.stl"
        garbage.write_bytes(bytes(range(256)) * 5)
        empty = garbage.with_name(garbage.stem + "_empty.stl")
        empty.write_bytes(b"")

        def mesh(uri):
            msg = CollisionObject(id="part", frame_id="world", pose=pose_msg((0.6, 0, 1)))
            msg.mesh_files, msg.mesh_poses = [uri], [pose_msg()]
            return msg

        two = box_msg("two", (0.6, 0, 1.0))
        two.primitives = two.primitives * 2
        cases = [
            (mesh("file:///no/such/part.stl"), ErrorCodes.INVALID_OBJECT, ["part.stl", "does not exist"]),
            (mesh(empty.as_uri()), ErrorCodes.INVALID_OBJECT, [empty.name, "empty"]),
            (mesh(garbage.as_uri()), ErrorCodes.INVALID_OBJECT, [garbage.name]),
            (mesh("file:///tmp"), ErrorCodes.INVALID_OBJECT, ["/tmp", "directory"]),
            (mesh("meshes/part.stl"), ErrorCodes.INVALID_OBJECT, ["relative path"]),
            (two, ErrorCodes.INVALID_OBJECT, ["2 primitives but 1 primitive_poses", "primitive_poses is short"]),
            (box_msg("big", (0.6, 0, 1), size=(1e9, 1, 1)), ErrorCodes.INVALID_OBJECT, ["1e+09"]),
            (box_msg("tiny", (0.6, 0, 1), size=(1e-300, 1, 1)), ErrorCodes.INVALID_OBJECT, ["1e-300"]),
            (box_msg("far", (1e300, 0, 1)), ErrorCodes.INVALID_OBJECT, ["1e+300", "workspace"]),
            (box_msg("nan", (math.nan, 0, 1)), ErrorCodes.INVALID_OBJECT, ["nan"]),
            (box_msg("a\x00b", (0.6, 0, 1)), ErrorCodes.INVALID_NAME, ["control character"]),
            (box_msg("n" * 10_000, (0.6, 0, 1)), ErrorCodes.INVALID_NAME, ["10000 characters"]),
            (box_msg("crate", (0.6, 0, 1)), ErrorCodes.DUPLICATE_NAME, ["'crate' already exists"]),
            (box_msg("nowhere", (0.6, 0, 1), frame="no_such_frame"), ErrorCodes.FRAME_TRANSFORM_FAILURE, ["no_such"]),
        ]
        for msg, code, words in cases:
            self.expect(self.add_collision_objects([box_msg("fine", (0.6, 0.3, 1.0)), msg]), code, *words)
            self.assertEqual(self.state(), before)
        twice = box_msg("twice", (0.6, 0.3, 1.0))
        self.expect(self.add_collision_objects([twice, twice]), ErrorCodes.DUPLICATE_NAME, "appears twice")
        self.assertEqual(self.state(), before)

    def test_objects_with_huge_quaternions_keep_their_rotation_and_slash_frames_work(self):
        msg = box_msg("turned", (0.5, 0.4, 1.2), size=(0.3, 0.05, 0.05), frame="/world", quat=(1e300, 0, 0, 1e300))
        self.expect(self.add_collision_objects([msg]), ErrorCodes.SUCCESS, "'turned'")
        got = next(o for o in self.get_scene().objects if o.id == "turned")
        o = got.pose.orientation
        self.assertTrue(np.allclose([o.x, o.y, o.z, o.w], [math.sqrt(0.5), 0, 0, math.sqrt(0.5)], atol=1e-9))
        self.assertAlmostEqual(got.pose.position.z, 1.2, places=9)

    def test_move_list_attach_detach_remove_and_clear_octomap(self):
        self.expect(self.add_collision_objects([box_msg("part", (0.6, 0.3, 1.0))]), ErrorCodes.SUCCESS)
        self.assertEqual(sorted(self.list_collision_objects().ids), ["crate", "part"])
        target = PoseStamped(pose=pose_msg((0.1, 0.0, 0.2)))
        target.header.frame_id = FIXTURE_FRAME  # a TF frame that is not a robot link
        self.expect(self.move_collision_object("part", target), ErrorCodes.SUCCESS, "moved 'part'")
        part = next(o for o in self.get_scene().objects if o.id == "part")
        self.assertAlmostEqual(part.pose.position.x, 0.6, places=6)
        self.assertAlmostEqual(part.pose.position.z, 1.0, places=6)
        self.expect(
            self.attach_object("part", "tool0", ["gripper_left_finger", "gripper_right_finger"]), ErrorCodes.SUCCESS
        )
        scene = self.get_scene()
        self.assertEqual(list(scene.attached_ids), ["part"])
        self.assertEqual(list(scene.attached_links), ["tool0"])
        self.assertEqual(list(self.list_collision_objects().attached_ids), ["part"])
        before = self.state()
        self.expect(self.move_collision_object("part", target), ErrorCodes.OBJECT_ATTACHED, "attached to link 'tool0'")
        self.expect(self.remove_collision_objects(["part"]), ErrorCodes.OBJECT_ATTACHED, "detach it first")
        self.expect(self.attach_object("part", "tool0", []), ErrorCodes.OBJECT_ATTACHED, "already attached")
        self.expect(self.detach_object("crate"), ErrorCodes.UNKNOWN_NAME, "not attached")
        self.expect(self.attach_object("crate", "no_link", []), ErrorCodes.INVALID_LINK_NAME, "no_link")
        self.assertEqual(self.state(), before)
        self.expect(self.detach_object("part"), ErrorCodes.SUCCESS, "detached 'part'")
        scene = self.get_scene()
        self.assertEqual(list(scene.attached_ids), [])
        self.assertIn("part", [o.id for o in scene.objects])
        self.expect(self.remove_collision_objects(["part", "part"]), ErrorCodes.DUPLICATE_NAME, "appears twice")
        self.expect(self.remove_collision_objects(["part", "ghost"]), ErrorCodes.UNKNOWN_NAME, "'ghost'")
        self.expect(self.remove_collision_objects(["part"]), ErrorCodes.SUCCESS, "removed 1 object(s): ['part']")
        self.assertEqual(sorted(o.id for o in self.get_scene().objects), ["crate"])
        cleared = self.clear_octomap()
        self.assertTrue(cleared.success, cleared.message)
        self.assertEqual(self.get_scene().octomap_voxels, 0)

    # ---- locations ------------------------------------------------------------------------
    def test_location_messages_name_the_entry_and_the_problem(self):
        before = self.state()
        self.expect(self.add_locations([], []), ErrorCodes.INVALID_REQUEST, "no locations given")
        a = self.location("a", self.joints(0.3))
        self.expect(self.add_locations([a, a], []), ErrorCodes.DUPLICATE_NAME, "'a'", "appears twice in the request")
        self.expect(self.add_locations([self.location("x\n", self.joints(0.3))], []), ErrorCodes.INVALID_NAME, "U+000A")
        long = self.location("l" * 10_000, self.joints(0.3))
        self.expect(self.add_locations([long], []), ErrorCodes.INVALID_NAME, "10000 characters")
        self.expect(self.add_locations([a], ["g" * 10_000]), ErrorCodes.INVALID_NAME, "group name")
        self.expect(self.remove_locations([]), ErrorCodes.INVALID_REQUEST, "no location names")
        self.expect(self.remove_locations(["bin_left", "bin_left"]), ErrorCodes.DUPLICATE_NAME, "appears twice")
        self.expect(self.remove_locations(["ghost"]), ErrorCodes.UNKNOWN_NAME, "'ghost'", "nothing removed")
        self.expect(self.get_location_ik("ghost", GROUP), ErrorCodes.UNKNOWN_NAME, "'ghost'")
        self.assertEqual(self.state(), before)
        self.expect(self.add_locations([a, self.location("b", self.joints(0.5), "/world")], []), ErrorCodes.SUCCESS)
        self.expect(self.remove_locations(["a", "b"]), ErrorCodes.SUCCESS, "removed 2 location(s): ['a', 'b']")

    # ---- plans ------------------------------------------------------------------------------
    def test_plan_to_a_location_in_a_tf_frame_then_down_and_out_on_lines(self):
        self.expect(
            self.add_locations([self.location("plate", self.joints(0.6), FIXTURE_FRAME)], []), ErrorCodes.SUCCESS
        )
        approach = self.plan(group=GROUP, locations=["plate"], phase="APPROACH", solution=-1, start=HOME)
        self.expect(approach, ErrorCodes.SUCCESS, "start: the request")
        self.assertEqual(approach.location, "plate")
        k = approach.solution
        self.assertGreaterEqual(k, 0)
        end = approach.trajectory.points[-1].positions
        self.assertTrue(np.allclose(end, self.get_location_ik("plate", GROUP).ik.approach[k].positions, atol=1e-6))
        down = self.plan(group=GROUP, locations=["plate"], phase="pose", cartesian=True, solution=k, start=end)
        self.expect(down, ErrorCodes.SUCCESS, "straight line")
        at = down.trajectory.points[-1].positions
        pose = self.tcp(at, FIXTURE_FRAME)
        self.assertTrue(np.allclose(pose, self.tcp(self.joints(0.6), FIXTURE_FRAME), atol=1e-4))
        out = self.plan(group=GROUP, locations=["plate"], phase="leave", cartesian=True, solution=k, start=at)
        self.expect(out, ErrorCodes.SUCCESS)
        lifted = self.tcp(out.trajectory.points[-1].positions, FIXTURE_FRAME)[:3, 3] - pose[:3, 3]
        self.assertAlmostEqual(float(np.linalg.norm(lifted)), 0.15, places=3)
        solution = self.plan(group=GROUP, locations=["plate"], phase="leave", solution=k, start=HOME)
        self.expect(solution, ErrorCodes.SUCCESS)
        self.assertEqual(solution.solution, k)
        self.expect(
            self.plan(group=GROUP, locations=["plate"], phase="sideways", solution=-1, start=HOME),
            ErrorCodes.INVALID_REQUEST,
            "'sideways'",
            "approach, pose, leave",
        )

    def test_plan_to_a_pose_goal_in_world_and_slash_world(self):
        q = self.joints(-0.7)
        position, quat = matrix_to_pose(self.tcp(q))
        for frame in ("world", "/world"):
            goal = PoseStamped(pose=pose_msg(position, quat))
            goal.header.frame_id = frame
            res = self.plan(group=GROUP, pose_goal=goal, solution=-1, start=HOME)
            self.expect(res, ErrorCodes.SUCCESS)
            reached = self.tcp(res.trajectory.points[-1].positions)
            self.assertTrue(np.allclose(reached, self.tcp(q), atol=1e-6))
            self.assertEqual(list(res.start), HOME)

    def test_nan_in_joint_states_is_warned_once_and_the_plan_says_which_start(self):
        self.publish_state(self.joints(0.2))
        bad = self.joints(0.2)
        bad[2] = math.nan
        for _ in range(3):
            self.publish_state(bad)
        res = self.plan(group=GROUP, joint_goal=self.joints(0.5), solution=-1)
        self.expect(res, ErrorCodes.SUCCESS, "/joint_states", "elbow_joint", "last valid")
        self.assertTrue(np.allclose(res.start, self.joints(0.2), atol=1e-9))
        time.sleep(1.0)  # rosout
        warnings = [m for m in self.rosout if "elbow_joint is NaN" in m]
        self.assertEqual(len(warnings), 1, warnings)
        self.publish_state(HOME)
        res = self.plan(group=GROUP, joint_goal=self.joints(0.5), solution=-1)
        self.expect(res, ErrorCodes.SUCCESS, "/joint_states")
        self.assertNotIn("nan", res.message.lower())

    def test_bad_plans_print_values_short(self):
        start = list(HOME)
        start[2] = 1e300
        res = self.plan(group=GROUP, joint_goal=self.joints(0.5), solution=-1, start=start)
        self.expect(res, ErrorCodes.INVALID_ROBOT_STATE, "elbow_joint", "1e+300")
        res = self.plan(group=GROUP, joint_goal=[math.nan] * 6, solution=-1, start=HOME)
        self.assertNotEqual(res.code.val, ErrorCodes.SUCCESS)
        self.assertIn("nan", res.message.lower())


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "planning_requests", PlanningRequestsTest)
