#!/usr/bin/env python3
"""rostest: a planning node with a bad actions file says FATAL naming the file, its line and column, the key
path and the reason, serves none of its services or actions, and its process ends (so that roslaunch's
`required` stops a launch)."""

import glob
import os
import time
import unittest
from pathlib import Path

import rosgraph
import rospkg
import rospy
import rostest

BAD = Path(__file__).resolve().parents[1] / "data" / "bad_actions.yaml"


class BadConfigTest(unittest.TestCase):
    def test_a_bad_actions_file_stops_the_node_naming_where(self):
        rospy.init_node("bad_config_test")
        master = rosgraph.Master("/bad_config_test")
        run_dir = os.path.join(rospkg.get_log_dir(), rospy.get_param("/run_id"))
        served, fatal = set(), []
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and not fatal:  # until the node said why it stops
            served |= {name for name, _ in master.getSystemState()[2] if name.startswith("/planning_server/")}
            fatal = [  # rospy writes a FATAL as CRITICAL in the node's log file
                line
                for p in glob.glob(os.path.join(run_dir, "planning_server*.log"))
                for line in Path(p).read_text().splitlines()
                if "[CRITICAL]" in line
            ]
            time.sleep(0.1)
        self.assertTrue(fatal, f"no FATAL in the planning node's log in {run_dir}")
        line = next(i for i, t in enumerate(BAD.read_text().splitlines(), 1) if "propety_id: $property" in t)
        self.assertIn(f"{BAD.name}:{line}:", fatal[0])
        self.assertIn("actions.custom.screw.steps[2].params", fatal[0])
        self.assertIn("propety_id", fatal[0])
        gone = False
        for _ in range(100):  # its process ends: it leaves the master
            publishers, subscribers, services = master.getSystemState()
            served |= {name for name, _ in services if name.startswith("/planning_server/")}
            if "/planning_server" not in {n for _, ns in publishers + subscribers for n in ns}:
                gone = True
                break
            time.sleep(0.1)
        self.assertTrue(gone, "the planning node's process did not end")
        # rospy's own logger services aside: not one of its services was served
        self.assertEqual({s for s in served if not s.endswith(("/get_loggers", "/set_logger_level"))}, set())


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "bad_config", BadConfigTest)
