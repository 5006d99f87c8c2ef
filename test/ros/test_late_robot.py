#!/usr/bin/env python3
"""rostest: the controller manager and the configuration manager come up 5 s after the planning node. The
node says what it waits for, serves its actions only once they answer (and after its planning services),
and the first action succeeds; with queue_goals a second goal waits its turn, its feedback saying so."""

import datetime
import glob
import os
import re
import time
import unittest
from pathlib import Path

import actionlib
import rospkg
import rospy
import rostest

from manipulation_framework.model.codes import Code
from manipulation_framework.msg import GoToAction, GoToGoal
from manipulation_framework.ros.mission_client import ActionsClient, result_of

SERVER = "/planning_server"


def logged(node: str) -> list[tuple[float, str]]:
    """What a node of this launch logged, with the wall time of each line, from its log files."""
    run_dir = os.path.join(rospkg.get_log_dir(), rospy.get_param("/run_id"))
    out = []
    for path in glob.glob(os.path.join(run_dir, f"{node}-*.log")):
        for line in Path(path).read_text().splitlines():
            found = re.match(r"\[rosout\]\[\w+\] (\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d+): (.*)", line)
            if found:
                stamp = datetime.datetime.strptime(found.group(1), "%Y-%m-%d %H:%M:%S,%f").timestamp()
                out.append((stamp, found.group(2)))
    return sorted(out)


class LateRobotTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("late_robot_test")

    def test_the_node_waits_for_the_robot_saying_what_for_and_the_first_action_succeeds(self):
        rospy.wait_for_service(f"{SERVER}/plan", timeout=120.0)  # planning needs no robot: served first
        planning_at = time.time()
        actions = ActionsClient(SERVER, "manipulator", wait=240.0)
        served_at = time.time()
        said = logged("planning_server")
        waiting = [(t, m) for t, m in said if "waiting" in m and "for:" in m]
        self.assertTrue(waiting, f"the node never said what it waits for: {said[-5:]}")
        self.assertTrue(any("controller manager" in m or "configuration manager" in m for _, m in waiting), waiting)
        cell_ready = [t for t, m in logged("sim_cell") if "sim_cell ready" in m]
        configuration_ready = [t for t, m in logged("configuration_manager") if "configuration_manager ready" in m]
        self.assertTrue(cell_ready and configuration_ready)
        ready = [t for t, m in said if m.startswith("planning_server ready in")]
        self.assertTrue(ready)
        self.assertGreater(ready[0], max(cell_ready[0], configuration_ready[0]), "ready before the robot answered")
        self.assertLess(waiting[0][0], cell_ready[0], "it did not wait")
        self.assertLess(planning_at, served_at)
        self.assertTrue(any("the robot answers" in m for _, m in said))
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
