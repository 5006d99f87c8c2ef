#!/usr/bin/env python3
"""rostest on make demo's launch file (issue 34): a cancel in every phase of a pick and of a place, each
followed by the next action, the world model compared with the simulated world after each; busy servers
refuse at once, or queue when asked; SIGKILL of the planning node while it holds an object: the cell stays
up, the node comes back with the world as it was, and the place that follows releases the object;
reset_world_model resets the simulated world too (issue 35: one world)."""

import os
import signal
import threading
import time
import unittest
import xmlrpc.client

import actionlib
import rosgraph
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from manipulation_framework.model.codes import Code
from manipulation_framework.msg import (
    PickObjectsAction,
    PickObjectsGoal,
    PlaceObjectsAction,
    PlaceObjectsGoal,
    RunSkillAction,
    RunSkillGoal,
)
from manipulation_framework.ros.mission_client import ActionsClient, result_of
from manipulation_framework.srv import GetSimWorld, ListObjects
from manipulation_framework.testing import CANCELS, answer_disagreements

SERVER = "/planning_server"
GROUP = "manipulator"
KINDS = {"pick": (PickObjectsAction, PickObjectsGoal), "place": (PlaceObjectsAction, PlaceObjectsGoal)}


def node_pid(name: str) -> int:
    api = rosgraph.Master("/demo_cell_test").lookupNode(name)
    return int(xmlrpc.client.ServerProxy(api).getPid("/demo_cell_test")[2])


class DemoCellTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("demo_cell_test")
        cls.actions = ActionsClient(SERVER, GROUP, wait=240.0)
        cls.lock = threading.Lock()
        cls.velocities = {}
        rospy.Subscriber("/joint_states", JointState, cls._on_joints, queue_size=1)
        cls.connect()
        cls.clients = []  # low-level clients (and their goal handles) live as long as the test
        # made long before its goal: a client's result subscription made just before a goal that is refused at
        # once may connect after the result is published (actionlib), leaving the goal LOST
        cls.skill = actionlib.SimpleActionClient(f"{SERVER}/run_skill", RunSkillAction)

    @classmethod
    def connect(cls):
        for name in ("reset_world_model", "list_objects"):
            rospy.wait_for_service(f"{SERVER}/{name}", timeout=240.0)
        cls.reset_model = rospy.ServiceProxy(f"{SERVER}/reset_world_model", Trigger)
        cls.list_objects = rospy.ServiceProxy(f"{SERVER}/list_objects", ListObjects)
        rospy.wait_for_service("/sim_cell/get_world", timeout=60.0)
        cls.sim_world = rospy.ServiceProxy("/sim_cell/get_world", GetSimWorld)

    @classmethod
    def _on_joints(cls, msg):
        with cls.lock:
            cls.velocities = dict(zip(msg.name, msg.velocity))

    def arm_speed(self) -> float:
        with self.lock:
            return max(abs(v) for n, v in self.velocities.items() if "finger" not in n)

    def fresh(self):
        """The simulated world and the world model as configured, nothing held, the arm home."""
        if any(o.place == "the gripper" for o in self.list_objects().objects):
            self.actions.run("place", {"slot_names": ["conveyor"]})
        self.assertTrue(self.reset_model().success)  # demo.launch: it resets the simulated world first
        self.assertTrue(self.actions.run("go_to", {"location_names": ["home"]}))

    def agrees(self, when: str):
        """The world model (list_objects) is the simulated world's ground truth (get_world)."""
        problems = answer_disagreements(self.list_objects().objects, self.sim_world())
        self.assertEqual(problems, [], f"{when}: the world model and the simulated world disagree")

    def send(self, kind, params, phase=None):
        """A goal through actionlib's low-level client (SimpleActionClient drops early feedback); the goal's
        handle and an event set when its feedback names `phase`."""
        spec, goal_type = KINDS[kind]
        client = actionlib.ActionClient(f"{SERVER}/{GROUP}/{kind}", spec)
        self.assertTrue(client.wait_for_server(rospy.Duration(30.0)))
        seen = threading.Event()
        handle = client.send_goal(
            goal_type(**params), feedback_cb=lambda _, fb: seen.set() if phase and fb.phase == phase else None
        )
        self.clients.append((client, handle))
        return handle, seen

    def done(self, handle, timeout=60.0):
        deadline = time.monotonic() + timeout
        while handle.get_comm_state() != actionlib.CommState.DONE and time.monotonic() < deadline:
            time.sleep(0.02)
        self.assertEqual(handle.get_comm_state(), actionlib.CommState.DONE, "no result")
        return handle.get_goal_status(), handle.get_result()

    # ---- a cancel in every phase ---------------------------------------------------------------
    def test_1_a_cancel_in_any_phase_of_pick_and_place_leaves_a_cell_the_next_action_starts_from(self):
        self.fresh()
        for step in CANCELS:
            kind, phase, held = step.action, step.phase, step.holding
            if step.first is not None:
                self.assertTrue(self.actions.run(*step.first))
            handle, seen = self.send(kind, step.params, phase)
            self.assertTrue(seen.wait(60.0), f"{kind} never reported {phase!r}")
            time.sleep(step.delay)
            handle.cancel()
            _, result = self.done(handle)
            result = result_of(kind, result.outcome)
            self.assertEqual(result.code, Code.PREEMPTED, f"{kind} {phase}: {result.message}")
            time.sleep(0.3)
            self.assertLess(self.arm_speed(), 0.02, f"{kind} {phase}: the arm still moves")
            self.assertEqual(result.holding, held, f"{kind} {phase}: {result.message}")
            self.agrees(f"after a cancel of {kind} while {phase}")
            after = self.actions.run(step.next_action, step.next_params)
            self.assertTrue(after, f"after a cancel of {kind} while {phase}: {after.message}")
            self.agrees(f"after the {step.next_action} that followed a cancel of {kind} while {phase}")

    # ---- busy --------------------------------------------------------------------------------
    def test_2_a_goal_for_a_busy_arm_is_refused_at_once_naming_what_runs(self):
        self.fresh()
        handle, seen = self.send("pick", {"object_names": ["cube_1"]}, "going to the approach")
        self.assertTrue(seen.wait(60.0))
        started = time.monotonic()
        second = self.actions.run("pick", {"object_names": ["cube_2"]})
        go_to = self.actions.run("go_to", {"location_names": ["home"]})
        skill = self.skill
        self.assertTrue(skill.wait_for_server(rospy.Duration(10.0)))
        skill.send_goal_and_wait(RunSkillGoal(skill="wait", parameters="{duration: 0.1}"), rospy.Duration(10.0))
        waited = time.monotonic() - started
        self.assertEqual(skill.get_state(), GoalStatus.REJECTED)
        self.assertEqual(skill.get_result().code.val, Code.BUSY, skill.get_result().message)
        self.assertLess(waited, 3.0, "the refusals waited")
        for refused in (second, go_to):
            self.assertEqual(refused.code, Code.BUSY, refused.message)
            self.assertIn("busy with pick (", refused.message)
        status, result = self.done(handle)
        self.assertTrue(result_of("pick", result.outcome), "the running pick went on")
        self.assertTrue(self.actions.run("place", {"slot_names": ["tray_0"]}))  # free again at once

    # ---- SIGKILL under demo.launch -----------------------------------------------------------
    def test_3_sigkill_of_the_planning_node_holding_an_object_keeps_the_cell_and_the_world(self):
        self.fresh()
        picked = self.actions.run("pick", {"object_names": ["bolt_1"]})
        self.assertTrue(picked, picked.message)
        before = {o.name: o.place for o in self.list_objects().objects}
        cell_pid, pid = node_pid("/sim_cell"), node_pid(SERVER)
        os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 240.0
        while time.monotonic() < deadline:  # respawned by demo.launch: a new process answers
            try:
                if node_pid(SERVER) != pid:
                    break
            except (OSError, rosgraph.MasterError):
                pass
            time.sleep(0.5)
        type(self).actions = ActionsClient(SERVER, GROUP, wait=240.0)
        self.connect()
        self.assertEqual(node_pid("/sim_cell"), cell_pid, "the cell went down with the planning node")
        self.assertEqual({o.name: o.place for o in self.list_objects().objects}, before)
        self.assertEqual(self.sim_world().held, "bolt_1")  # the gripper still holds it, as the model says
        self.agrees("after the respawn")
        placed = self.actions.run("place", {"slot_names": ["conveyor"]})
        self.assertTrue(placed, placed.message)
        self.assertEqual(self.sim_world().held, "")  # released for real
        self.agrees("after the place that followed the respawn")

    # ---- one world ---------------------------------------------------------------------------
    def test_4_reset_world_model_resets_the_simulated_world_so_the_mission_runs_again(self):
        self.fresh()
        start = {n: p.position for n, p in zip(self.sim_world().names, self.sim_world().poses)}
        for _ in range(2):  # the second run: GRASP_FAILED ... not where the world model has it
            self.assertTrue(self.actions.run("pick", {"object_names": ["cube_1"]}))
            self.assertTrue(self.actions.run("place", {"slot_names": ["tray_0"]}))
            moved = dict(zip(self.sim_world().names, self.sim_world().poses))["cube_1"].position
            self.assertGreater(abs(moved.y - start["cube_1"].y), 0.3, "cube_1 did not move in the simulation")
            answer = self.reset_model()
            self.assertTrue(answer.success, answer.message)
            back = dict(zip(self.sim_world().names, self.sim_world().poses))["cube_1"].position
            self.assertAlmostEqual(back.y, start["cube_1"].y, places=6)
            self.agrees("after reset_world_model")


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "demo_cell", DemoCellTest)
