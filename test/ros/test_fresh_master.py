#!/usr/bin/env python3
"""rostest: planning_server.launch on a fresh master (rostest starts one per .test file)."""

import glob
import os
import threading
import unittest
from pathlib import Path

import numpy as np
import rosnode
import rospkg
import rospy
import rostest
import tf2_ros
from sensor_msgs.msg import JointState

from manipulation_framework.model.geometry import quaternion_to_matrix
from manipulation_framework.robot.chain import KinematicChain
from manipulation_framework.robot.config import load_robot
from manipulation_framework.ros.mission_client import wait_for_param

ROOT = Path(__file__).resolve().parents[2]
CELL = ROOT / "config" / "cells" / "ur10" / "cell.yaml"
GROUP = "manipulator"
Q = [0.3, -1.2, 1.4, -1.7, -1.5, 0.4]
FINGER = ("gripper_finger_joint", 0.03)


class FreshMasterTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("fresh_master_test")
        rospy.wait_for_service("/planning_server/plan", timeout=120.0)
        cls.robot = load_robot(CELL)
        cls.tf = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.tf)
        cls.states = rospy.Publisher("/joint_states", JointState, queue_size=1, latch=True)
        names = [*cls.robot.group(GROUP).joint_names, FINGER[0]]
        state = JointState(name=names, position=[*Q, FINGER[1]])
        state.header.stamp = rospy.Time.now()
        cls.states.publish(state)

    def test_a_client_waits_for_a_parameter_the_launch_sets_later(self):
        # run_demo starts the mission client beside roslaunch: its node can start as soon as the
        # master answers, before the launch's parameters are uploaded (a demo once read no
        # mission_file there, and its shutdown killed the server's kernel build)
        name = "/fresh_master_test/late_mission_file"
        timer = threading.Timer(0.5, rospy.set_param, (name, "mission.yaml"))
        timer.start()
        try:
            self.assertEqual(wait_for_param(name, timeout=10.0), "mission.yaml")
        finally:
            timer.cancel()
        self.assertEqual(wait_for_param("/fresh_master_test/never_set", timeout=0.3), "")

    def test_robot_state_publisher_is_alive(self):
        self.assertTrue(rosnode.rosnode_ping("/robot_state_publisher", max_count=1, verbose=False))
        # and it published the cell's fixed frames (it read robot_description at start)
        self.tf.lookup_transform("world", "table", rospy.Time(0), rospy.Duration(10.0))

    def test_tf_has_world_to_tool0_at_the_published_state(self):
        msg = self.tf.lookup_transform("world", "tool0", rospy.Time(0), rospy.Duration(10.0)).transform
        model = self.robot.model
        flange = KinematicChain(model, "base_link", "tool0").fk(np.array(Q))
        expected = model.rigid_transform("world", "base_link") @ flange
        t, r = msg.translation, msg.rotation
        np.testing.assert_allclose([t.x, t.y, t.z], expected[:3, 3], atol=1e-6)
        np.testing.assert_allclose(quaternion_to_matrix((r.x, r.y, r.z, r.w)), expected[:3, :3], atol=1e-6)

    def test_robot_description_is_the_composed_cell(self):
        self.assertEqual(rospy.get_param("/robot_description"), self.robot.urdf)
        # the meshes load without ROS_PACKAGE_PATH knowing example-robot-data (RViz needs that)
        self.assertNotIn("package://", self.robot.urdf)

    def test_start_up_log_names_cell_and_world(self):
        run_dir = os.path.join(rospkg.get_log_dir(), rospy.get_param("/run_id"))
        logs = glob.glob(os.path.join(run_dir, "planning_server-*.log"))
        self.assertTrue(logs, f"no planning_server log in {run_dir}")
        text = "".join(Path(p).read_text() for p in logs)
        self.assertRegex(
            text,
            r"cell 'ur10_cell' from rosparam /planning_server/ \(cell_file \S+/config/cells/ur10/cell\.yaml\): "
            r"robot URDF package://example-robot-data/\S+/ur10_robot\.urdf, tools \S+parallel_gripper_2f140\.urdf, "
            r"SRDF none",
        )
        self.assertRegex(
            text,
            r"world from rosparam /planning_server/world \(world_file \S+/demo_world\.yaml\): 2 locations, 1 objects",
        )


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "fresh_master", FreshMasterTest)
