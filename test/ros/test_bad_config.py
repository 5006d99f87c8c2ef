#!/usr/bin/env python3
"""rostest: a planning node with a bad actions file says FATAL naming the file, its line and column, the key
path and the reason, serves none of its services or actions, and its process ends (so that roslaunch's
`required` stops a launch)."""

import threading
import time
import unittest
from pathlib import Path

import rosgraph
import rospy
import rostest
from rosgraph_msgs.msg import Log

BAD = Path(__file__).resolve().parents[1] / "data" / "bad_actions.yaml"


class BadConfigTest(unittest.TestCase):
    def test_a_bad_actions_file_stops_the_node_naming_where(self):
        rospy.init_node("bad_config_test")
        fatal, lock = [], threading.Lock()

        def on_log(msg):
            if msg.name == "/planning_server" and msg.level == Log.FATAL:
                with lock:
                    fatal.append(msg.msg)

        rospy.Subscriber("/rosout_agg", Log, on_log, queue_size=100)
        master = rosgraph.Master("/bad_config_test")
        registered, served = False, set()
        deadline = time.monotonic() + 120.0
        gone = False
        while time.monotonic() < deadline:
            publishers, subscribers, services = master.getSystemState()
            nodes = {n for _, ns in publishers + subscribers for n in ns}
            registered |= "/planning_server" in nodes
            served |= {name for name, _ in services if name.startswith("/planning_server/")}
            with lock:
                said = list(fatal)
            if said and registered and "/planning_server" not in nodes:
                gone = True
                break
            time.sleep(0.2)
        self.assertTrue(said, "no FATAL from the planning node")
        text = said[0]
        line = next(i for i, t in enumerate(BAD.read_text().splitlines(), 1) if "propety_id" in t)
        self.assertIn(f"{BAD.name}:{line}:", text)
        self.assertIn("actions.custom.screw.steps[2].params", text)
        self.assertIn("propety_id", text)
        # rospy's own logger services aside: not one of its services was served
        self.assertEqual({s for s in served if not s.endswith(("/get_loggers", "/set_logger_level"))}, set())
        self.assertTrue(gone, "the planning node's process did not end")


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "bad_config", BadConfigTest)
