#!/usr/bin/env python3
"""rostest: the controller manager and the configuration manager come up 5 s after the planning node. The
node says what it waits for, serves its actions only once they answer (and after its planning services),
and the first action succeeds; with queue_goals a second goal waits its turn, its feedback saying so."""

import threading
import time
import unittest

import actionlib
import rospy
import rostest
from rosgraph_msgs.msg import Log

from manipulation_framework.model.codes import Code
from manipulation_framework.msg import GoToAction, GoToGoal
from manipulation_framework.ros.mission_client import ActionsClient, result_of

SERVER = "/planning_server"


class LateRobotTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("late_robot_test")
        cls.started = time.monotonic()
        cls.lines, cls.lock = [], threading.Lock()
        rospy.Subscriber("/rosout_agg", Log, cls._on_log, queue_size=1000)

    @classmethod
    def _on_log(cls, msg):
        with cls.lock:
            cls.lines.append((time.monotonic(), msg.name, msg.msg))

    def said(self, node, words):
        with self.lock:
            return [(t, m) for t, n, m in self.lines if n == node and all(w in m for w in words)]

    def test_the_node_waits_for_the_robot_saying_what_for_and_the_first_action_succeeds(self):
        rospy.wait_for_service(f"{SERVER}/plan", timeout=120.0)  # planning needs no robot: served first
        planning_at = time.monotonic()
        actions = ActionsClient(SERVER, "manipulator", wait=240.0)
        served_at = time.monotonic()
        waiting = self.said(SERVER, ["waiting", "for:"])
        self.assertTrue(waiting, "the node never said what it waits for")
        self.assertTrue(any("controller manager" in m or "configuration manager" in m for _, m in waiting), waiting)
        cell_ready = self.said("/sim_cell", ["sim_cell ready"])
        configuration_ready = self.said("/configuration_manager", ["configuration_manager ready"])
        self.assertTrue(cell_ready and configuration_ready)
        self.assertGreater(served_at, max(cell_ready[0][0], configuration_ready[0][0]), "served before the robot")
        self.assertLess(planning_at, served_at)
        self.assertTrue(self.said(SERVER, ["the robot answers"]))
        first = actions.run("go_to", {"location_names": ["home"]})
        self.assertTrue(first, first.message)
        picked = actions.run("pick", {"object_names": ["cube_1"]})
        self.assertTrue(picked, picked.message)

    def test_with_queue_goals_a_second_goal_waits_its_turn_and_says_so(self):
        ActionsClient(SERVER, "manipulator", wait=240.0)
        clients, feedback = [], []
        for _ in range(2):
            client = actionlib.ActionClient(f"{SERVER}/manipulator/go_to", GoToAction)
            self.assertTrue(client.wait_for_server(rospy.Duration(30.0)))
            clients.append(client)
        first = clients[0].send_goal(GoToGoal(location_names=["screw_spot"]))
        time.sleep(0.3)
        second = clients[1].send_goal(
            GoToGoal(location_names=["home"]), feedback_cb=lambda _, fb: feedback.append(fb.phase)
        )
        deadline = time.monotonic() + 120
        while second.get_comm_state() != actionlib.CommState.DONE and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertTrue(any(p.startswith("queued behind go_to") for p in feedback), feedback)
        self.assertEqual(first.get_comm_state(), actionlib.CommState.DONE)
        for handle in (first, second):
            result = result_of("go_to", handle.get_result().outcome)
            self.assertEqual(result.code, Code.SUCCESS, result.message)


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "late_robot", LateRobotTest)
