#!/usr/bin/env python3
"""rostest: the Action Manager and the world model through a real master on the simulated UR10 cell:
the whole mission, pick by name and by type, slot capacities and FULL, preemption mid-pick and
mid-place, SIGKILL and restart with nothing lost, bad input, an action added by YAML alone (issue 13)."""

import os
import signal
import threading
import time
import unittest
import xmlrpc.client
from pathlib import Path

import actionlib
import rosgraph
import rospy
import rostest
from geometry_msgs.msg import Pose as PoseMsg
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from std_srvs.srv import Trigger

from manipulation_framework.actions.mission import parse_mission, run_mission
from manipulation_framework.model.codes import Code
from manipulation_framework.model.yaml_file import read_yaml
from manipulation_framework.msg import (
    Box,
    CollisionObject,
    Location,
    Object,
    PickObjectsAction,
    PickObjectsGoal,
    PlaceObjectsAction,
    PlaceObjectsGoal,
    Slot,
    SlotsGroup,
)
from manipulation_framework.ros.mission_client import ActionsClient, result_of
from manipulation_framework.srv import (
    AddBoxes,
    AddCollisionObjects,
    AddLocations,
    AddObjects,
    AddSlotsGroups,
    GetScene,
    ListCollisionObjects,
    ListLocations,
    ListObjects,
    ListSlotsGroups,
    RemoveNames,
)

ROOT = Path(__file__).resolve().parents[2]
MISSION = ROOT / "config" / "cells" / "ur10" / "mission.yaml"
SERVER = "/planning_server"
GROUP = "manipulator"


def node_pid(name: str) -> int:
    """The process id of a running node (from its XML-RPC API)."""
    api = rosgraph.Master("/actions_test").lookupNode(name)
    return int(xmlrpc.client.ServerProxy(api).getPid("/actions_test")[2])


def pose(x, y, z, qx=0.0, qy=0.0, qz=0.0, qw=1.0) -> PoseMsg:
    msg = PoseMsg()
    msg.position.x, msg.position.y, msg.position.z = x, y, z
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = qx, qy, qz, qw
    return msg


class ActionsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("actions_test")
        cls.actions = ActionsClient(SERVER, GROUP, wait=240.0)
        cls.velocities = {}
        cls.lock = threading.Lock()
        rospy.Subscriber("/joint_states", JointState, cls._on_joints, queue_size=1)
        cls.connect()

    @classmethod
    def connect(cls):
        for name in ("reset_world_model", "list_objects", "get_scene", "add_locations"):
            rospy.wait_for_service(f"{SERVER}/{name}", timeout=240.0)
        proxy = lambda name, kind: rospy.ServiceProxy(f"{SERVER}/{name}", kind)  # noqa: E731
        cls.reset_model = proxy("reset_world_model", Trigger)
        cls.list_objects = proxy("list_objects", ListObjects)
        cls.list_groups = proxy("list_slots_groups", ListSlotsGroups)
        cls.get_scene = proxy("get_scene", GetScene)
        cls.add_boxes = proxy("add_boxes", AddBoxes)
        cls.add_objects = proxy("add_objects", AddObjects)
        cls.add_groups = proxy("add_slots_groups", AddSlotsGroups)
        cls.remove_slots = proxy("remove_slots", RemoveNames)
        cls.remove_boxes = proxy("remove_boxes", RemoveNames)
        cls.add_locations = proxy("add_locations", AddLocations)
        cls.list_locations = proxy("list_locations", ListLocations)
        cls.add_collision = proxy("add_collision_objects", AddCollisionObjects)
        cls.list_collision = proxy("list_collision_objects", ListCollisionObjects)
        rospy.wait_for_service("/sim_cell/reset_world", timeout=240.0)
        cls.reset_sim = rospy.ServiceProxy("/sim_cell/reset_world", Trigger)

    @classmethod
    def _on_joints(cls, msg):
        with cls.lock:
            cls.velocities = dict(zip(msg.name, msg.velocity))

    def arm_speed(self) -> float:
        with self.lock:
            return max(abs(v) for n, v in self.velocities.items() if "finger" not in n)

    def fresh(self):
        """Every object back in its box, in the simulated world and in the world model; the arm home."""
        held = [o for o in self.list_objects().objects if o.place == "the gripper"]
        if held:  # let go first (the gripper opens over the slot it would have gone to)
            self.actions.run("place", {"slots_group_names": ["conveyor"]})
        self.assertTrue(self.reset_sim().success)
        answer = self.reset_model()
        self.assertTrue(answer.success, answer.message)
        self.assertTrue(self.run_action("go_to", location_names=["home"]))

    def run_action(self, name, **params):
        return self.actions.run(name, params)

    def places(self) -> dict:
        """object -> where the world model has it."""
        return {o.name: o.place for o in self.list_objects().objects}

    def assert_consistent(self):
        """Each object in one place; the held one attached in the scene, the boxed ones world objects."""
        places = self.places()
        scene = self.get_scene()
        held = sorted(n for n, p in places.items() if p == "the gripper")
        self.assertLessEqual(len(held), 1, places)
        self.assertEqual(sorted(scene.attached_ids), held)
        world = {o.id for o in scene.objects}
        for name, place in places.items():
            if place.startswith("box"):
                self.assertIn(name, world, f"{name} in {place} but not in the scene")
        return places

    def unchanged(self, call, code, *words):
        before = (self.list_objects().objects, self.list_groups().groups, self.get_scene().objects)
        result = call()
        self.assertEqual(getattr(result.code, "val", result.code), code, result.message)  # an action's or a service's
        for word in words:
            self.assertIn(word, result.message)
        after = (self.list_objects().objects, self.list_groups().groups, self.get_scene().objects)
        self.assertEqual(before, after, f"{code.name} changed the world model or the scene")
        return result

    # ---- the main job --------------------------------------------------------------------------
    def test_1_the_whole_mission_succeeds_and_every_object_ends_in_a_slot(self):
        self.fresh()
        steps = parse_mission(read_yaml(MISSION)["mission"])
        report = run_mission(steps, self.actions.run)
        self.assertTrue(report.ok, report.message + "\n" + report.table())
        actions = [r.action for r in report.records]
        self.assertEqual(actions.count("pick"), 6)
        self.assertEqual(actions.count("place"), 6)
        self.assertEqual(actions[-2:], ["screw", "go_to"])
        places = self.assert_consistent()
        self.assertTrue(all(p.startswith("slot") for p in places.values()), places)
        slots = {s.name: s for g in self.list_groups().groups for s in g.slots}
        self.assertEqual([len(slots[f"tray_{i}"].objects) for i in range(3)], [1, 1, 1])  # single slots
        self.assertEqual(slots["conveyor"].placed, 3)  # infinite: counted, not kept
        self.assertEqual(slots["conveyor"].objects, [])
        self.assertEqual(self.get_scene().attached_ids, [])

    def test_3_pick_by_name_and_type_into_single_bin_and_infinite_slots_and_FULL(self):
        self.fresh()
        tray_2 = next(s for g in self.list_groups().groups for s in g.slots if s.name == "tray_2")
        bin_slot = Slot(name="bin", slot_size=2, location=tray_2.location)
        answer = self.add_groups([SlotsGroup("bin", [bin_slot])])
        self.assertEqual(answer.code.val, Code.SUCCESS, answer.message)
        self.assertTrue(self.remove_slots(["tray_2"]).code.val == Code.SUCCESS)  # the bin stands where it was
        by_name = self.run_action("pick", object_names=["cube_1"])
        self.assertTrue(by_name, by_name.message)
        self.assertEqual((by_name.object, by_name.box), ("cube_1", "box_a"))
        self.assertTrue(by_name.grasp.startswith("cube_1/grasp"))
        self.assertGreater(by_name.planning_time, 0.0)
        self.assertGreater(by_name.path_length, 0.0)
        self.assertEqual(self.assert_consistent()["cube_1"], "the gripper")
        placed = self.run_action("place", slot_names=["tray_0"])
        self.assertTrue(placed, placed.message)
        self.assertEqual(placed.slot, "tray_0")
        by_type = self.run_action("pick", object_types=["cube"], box_names=["box_a"])  # cube_2: box_a's last
        self.assertTrue(by_type, by_type.message)
        self.assertEqual((by_type.object, by_type.object_type, by_type.box), ("cube_2", "cube", "box_a"))
        self.unchanged(lambda: self.run_action("place", slot_names=["tray_0"]), Code.FULL, "tray_0")  # single: 1
        self.assertTrue(self.run_action("place", slots_group_names=["bin"]))
        self.assertTrue(self.run_action("pick", object_names=["bolt_1"]))
        self.assertTrue(self.run_action("place", slots_group_names=["bin"]))
        self.assertTrue(self.run_action("pick", object_names=["bolt_2"]))
        self.unchanged(lambda: self.run_action("place", slots_group_names=["bin"]), Code.FULL, "bin")  # N: 2
        self.assertTrue(self.run_action("place", slots_group_names=["conveyor"]))  # infinite
        slots = {s.name: s for g in self.list_groups().groups for s in g.slots}
        self.assertEqual(slots["bin"].objects, ["cube_2", "bolt_1"])
        self.assertEqual((slots["tray_0"].objects, slots["conveyor"].placed), (["cube_1"], 1))
        self.assert_consistent()

    def _send_until(self, kind, goal, phase):
        """Send a goal and wait for the feedback that names its phase; the goal's handle.

        actionlib's low-level client: SimpleActionClient drops feedback that arrives before
        send_goal has stored the goal handle, and the first phase's feedback can."""
        client = actionlib.ActionClient(f"{SERVER}/{GROUP}/{kind}", self.goals[kind])
        self.assertTrue(client.wait_for_server(rospy.Duration(30.0)), f"no {kind} server")
        seen = threading.Event()
        handle = client.send_goal(goal, feedback_cb=lambda _, fb: seen.set() if fb.phase == phase else None)
        self.assertTrue(seen.wait(60.0), f"no feedback {phase!r}")
        self._clients.append((client, handle))  # the handle lives as long as its client
        return handle

    def _cancel_during(self, kind, goal, phase):
        handle = self._send_until(kind, goal, phase)
        time.sleep(0.4)  # moving now
        handle.cancel()
        deadline = time.monotonic() + 30.0
        while handle.get_comm_state() != actionlib.CommState.DONE and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertEqual(handle.get_comm_state(), actionlib.CommState.DONE, "no result after the cancel")
        result = result_of(kind, handle.get_result().outcome)
        time.sleep(0.3)
        self.assertLess(self.arm_speed(), 0.02, "the arm still moves after the cancel")
        return result

    goals = {"pick": PickObjectsAction, "place": PlaceObjectsAction}
    _clients: list = []

    def test_4_preemption_mid_pick_and_mid_place_leaves_the_world_model_consistent(self):
        self.fresh()
        result = self._cancel_during("pick", PickObjectsGoal(object_types=["cube"]), "going to the approach")
        self.assertEqual(result.code, Code.PREEMPTED, result.message)
        places = self.assert_consistent()
        self.assertNotIn("the gripper", places.values())  # canceled before the gripper closed: still in its box
        self.assertTrue(self.run_action("pick", object_names=["cube_3"]))
        result = self._cancel_during("place", PlaceObjectsGoal(slots_group_names=["tray"]), "going to the approach")
        self.assertEqual(result.code, Code.PREEMPTED, result.message)
        self.assertEqual(self.assert_consistent()["cube_3"], "the gripper")  # still held
        self.assertTrue(self.run_action("place", slots_group_names=["tray"]))  # and placed after all
        self.assertTrue(self.assert_consistent()["cube_3"].startswith("slot"))

    # ---- restart -------------------------------------------------------------------------------
    def test_5_sigkill_mid_action_and_restart_keep_the_world_model_and_what_users_added(self):
        self.fresh()
        spot = Location(name="user_spot", frame="world", pose=pose(0.5, 0.0, 1.2, 1, 0, 0, 0))
        self.assertEqual(self.add_locations([spot], []).code.val, Code.SUCCESS)
        post = CollisionObject(id="user_post", frame_id="world", pose=pose(-0.5, -0.6, 1.0))
        post.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.05, 0.05, 0.3])]
        post.primitive_poses = [pose(0, 0, 0)]
        self.assertEqual(self.add_collision([post]).code.val, Code.SUCCESS)
        self.assertTrue(self.run_action("pick", object_names=["cube_1"]))
        self.assertTrue(self.run_action("place", slots_group_names=["tray"]))
        self.assertTrue(self.run_action("pick", object_names=["bolt_1"]))
        before = self.places()
        self._send_until("place", PlaceObjectsGoal(slots_group_names=["conveyor"]), "going to the approach")
        time.sleep(0.3)
        pid = node_pid(SERVER)
        os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 240.0
        while time.monotonic() < deadline:  # respawned: a new process answers
            try:
                if node_pid(SERVER) != pid:
                    break
            except (OSError, rosgraph.MasterError):
                pass
            time.sleep(0.5)
        self.connect()
        self.actions = ActionsClient(SERVER, GROUP, wait=240.0)
        type(self).actions = self.actions
        self.assertEqual(self.places(), before)  # killed mid-place: the bolt is still held, the cube in the tray
        self.assert_consistent()
        self.assertIn("user_spot", [loc.name for loc in self.list_locations().locations])
        self.assertIn("user_post", self.list_collision().ids)
        self.assertTrue(self.run_action("place", slots_group_names=["conveyor"]))  # the job goes on
        self.assert_consistent()

    # ---- bad input -----------------------------------------------------------------------------
    def test_6_bad_input_gets_its_own_code_and_changes_nothing(self):
        self.fresh()
        run = self.run_action
        self.unchanged(lambda: run("pick", object_names=["cube_9"]), Code.INVALID_OBJECT_NAME, "cube_9")
        self.unchanged(lambda: run("pick", object_types=["sphere"]), Code.NO_OBJECTS_FOUND, "sphere")
        self.unchanged(lambda: run("pick", box_names=["box_z"]), Code.UNKNOWN_BOX, "box_z")
        self.unchanged(lambda: run("pick", object_names=["cube_1"], box_names=["box_b"]), Code.NO_OBJECTS_FOUND)
        self.unchanged(lambda: run("place", slots_group_names=["tray"]), Code.NOTHING_HELD)
        self.unchanged(lambda: run("fly"), Code.UNKNOWN_ACTION, "fly")
        self.unchanged(lambda: run("screw", torque=3, location="screw_spot"), Code.INVALID_REQUEST, "torque")
        # world-model services: refused whole, with what was wrong
        empty = Box(name="empty", location=Location(name="empty", frame="world", pose=pose(0.5, 0.0, 0.8)))
        far = Box(name="far", location=Location(name="far", frame="world", pose=pose(3.0, 0.0, 0.8)))
        self.assertEqual(self.add_boxes([empty, far]).code.val, Code.SUCCESS)
        far_cube = Object(name="far_cube", type="cube", frame_id="world", pose=pose(3.0, 0.0, 0.82))
        answer = self.add_objects("far", [far_cube])  # shapes and grasps from its type
        self.assertEqual(answer.code.val, Code.SUCCESS, answer.message)
        self.unchanged(lambda: run("pick", box_names=["empty"]), Code.NO_OBJECTS_FOUND, "empty")
        self.unchanged(lambda: run("pick", box_names=["far"]), Code.NO_REACHABLE_GRASP, "far_cube")
        before = self.list_objects().objects
        bad = Object(name="bad", type="cube", frame_id="world", pose=pose(0.5, 0, 0.8, 0, 0, 0, 0))
        self.assertNotEqual(self.add_objects("far", [bad]).code.val, Code.SUCCESS)  # a zero quaternion
        answer = self.add_objects("nowhere", [Object(name="x", type="cube", frame_id="world", pose=pose(0, 0, 1))])
        self.assertEqual(answer.code.val, Code.UNKNOWN_BOX, answer.message)
        self.assertIn("nowhere", answer.message)
        self.assertEqual(self.add_boxes([empty]).code.val, Code.DUPLICATE_NAME)
        self.assertEqual(self.list_objects().objects, before)
        # refused at the door with their own codes, nothing changed: an object that could never be picked
        # (no grasps of its own, and a type without any), a slot of size 0
        flat = Object(name="flat", type="washer", frame_id="world", pose=pose(0.5, 0.0, 0.82))
        flat.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.03, 0.03, 0.005])]
        flat.primitive_poses = [pose(0, 0, 0)]
        self.unchanged(lambda: self.add_objects("empty", [flat]), Code.INVALID_OBJECT, "no grasps", "flat")
        zero = Slot(name="zero", slot_size=0, location=Location(name="zero", frame="world", pose=pose(0.3, 0.4, 0.84)))
        self.unchanged(lambda: self.add_groups([SlotsGroup("shelf", [zero])]), Code.INVALID_REQUEST, "size")
        self.assertEqual(self.remove_boxes(["empty", "far"]).code.val, Code.BOX_NOT_EMPTY)  # far holds far_cube
        # holding: a second pick is refused, an unknown slot or group named
        self.assertTrue(run("pick", object_names=["cube_1"]))
        self.unchanged(lambda: run("pick", object_types=["cube"]), Code.ALREADY_HOLDING, "cube_1")
        self.unchanged(lambda: run("place", slot_names=["tray_9"]), Code.UNKNOWN_SLOT, "tray_9")
        self.unchanged(lambda: run("place", slots_group_names=["shelf"]), Code.UNKNOWN_SLOT, "shelf")
        self.assertTrue(run("place", slots_group_names=["tray"]))

    def test_7_an_action_added_by_yaml_alone_runs(self):
        self.fresh()
        before = self.places()
        tap = self.run_action("tap", location="screw_spot")  # declared in actions.test's parameters only
        self.assertTrue(tap, tap.message)
        self.assertGreater(tap.path_length, 0.0)
        screw = self.run_action("screw", location="screw_spot")  # declared in config/cells/ur10/actions.yaml
        self.assertTrue(screw, screw.message)
        self.assertEqual(self.assert_consistent(), before)  # neither touches the world model
        self.unchanged(lambda: self.run_action("tap"), Code.INVALID_REQUEST, "location")


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "actions", ActionsTest)
