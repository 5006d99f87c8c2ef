#!/usr/bin/env python3
"""rostest: every service of planning_server and kinematics_server, each field of a valid request
broken in turn (NaN, inf, 1e300, -1, empty, 10k characters, a control character, a wrong length):
no request raises through rospy, a refused one changes nothing, and the node answers a valid
request afterwards (issue 11)."""

import copy
import math
import time
import unittest
from pathlib import Path

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Pose, PoseStamped
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from std_srvs.srv import Trigger, TriggerRequest

from manipulation_framework.model.geometry import matrix_to_pose
from manipulation_framework.msg import CollisionObject, ErrorCodes, Location
from manipulation_framework.robot.config import load_robot
from manipulation_framework.srv import (
    AddCollisionObjects,
    AddCollisionObjectsRequest,
    AddLocations,
    AddLocationsRequest,
    AttachObject,
    AttachObjectRequest,
    DetachObject,
    DetachObjectRequest,
    GetLocationIk,
    GetLocationIkRequest,
    GetPositionFK,
    GetPositionFKRequest,
    GetPositionIK,
    GetPositionIKRequest,
    GetScene,
    GetSceneRequest,
    ListCollisionObjects,
    ListCollisionObjectsRequest,
    ListLocations,
    ListLocationsRequest,
    MoveCollisionObject,
    MoveCollisionObjectRequest,
    Plan,
    PlanRequest,
    RemoveCollisionObjects,
    RemoveCollisionObjectsRequest,
    RemoveLocations,
    RemoveLocationsRequest,
)

NS = "/planning_server/"
GROUP = "manipulator"
HOME = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
CELL = Path(__file__).resolve().parents[2] / "config" / "cells" / "ur10" / "cell.yaml"
FLOATS = [math.nan, math.inf, 1e300, -1.0]
STRINGS = ["", "x" * 10_000, "a\x00b", "a\nb", "/"]
INTEGERS = {"int32": [-1, 2**31 - 1, -(2**31)], "uint32": [2**32 - 1], "uint8": [0, 4, 255]}
SKIP = {"seq", "stamp"}  # header fields a service does not read


def pose_msg(position=(0.0, 0.0, 0.0), quat=(0.0, 0.0, 0.0, 1.0)):
    p = Pose()
    p.position.x, p.position.y, p.position.z = position
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = quat
    return p


def leaves(msg, path=()):
    """(path, type) of every field of a genpy message, into the first element of message arrays."""
    for name, kind in zip(msg.__slots__, msg._slot_types):
        if name in SKIP:
            continue
        value = getattr(msg, name)
        here = (*path, name)
        if kind.endswith("[]") and "/" in kind:
            yield here, "messages"
            if value:
                yield from leaves(value[0], (*here, 0))
        elif hasattr(value, "__slots__"):
            yield from leaves(value, here)
        else:
            yield here, kind


def broken_values(kind, value):
    """The broken values to try for a field of `kind` whose valid value is `value`."""
    if kind in ("float64", "float32"):
        return FLOATS
    if kind in INTEGERS:
        return INTEGERS[kind]
    if kind == "bool":
        return [not value]
    if kind == "string":
        return STRINGS
    if kind in ("float64[]", "float32[]"):
        n = max(len(value), 1)
        return [[], [math.nan] * n, [math.inf] * n, [1e300] * n, [-1.0] * n, list(value) + [0.0]]
    if kind == "string[]":
        return [[], ["x" * 10_000], ["a\x00b"], list(value[:1]) * 2 if value else ["a", "a"]]
    if kind == "messages":
        return [[], list(value[:1]) * 2] if value else [[]]
    return []


def get(msg, path):
    for step in path:
        msg = msg[step] if isinstance(step, int) else getattr(msg, step)
    return msg


def with_value(request, path, value):
    out = copy.deepcopy(request)
    target = get(out, path[:-1])
    setattr(target, path[-1], copy.deepcopy(value))
    return out


class FuzzServicesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("fuzz_services_test")
        rospy.wait_for_service(NS + "plan", timeout=120.0)
        rospy.wait_for_service("/kinematics_server/compute_ik", timeout=60.0)
        cls.robot = load_robot(CELL)
        cls.group = cls.robot.group(GROUP)
        cls.states = rospy.Publisher("/joint_states", JointState, queue_size=1, latch=True)
        cls.states.publish(JointState(name=cls.group.joint_names, position=HOME))
        cls.list_locations = rospy.ServiceProxy(NS + "list_locations", ListLocations)
        cls.get_scene = rospy.ServiceProxy(NS + "get_scene", GetScene)
        cls.add_locations = rospy.ServiceProxy(NS + "add_locations", AddLocations)
        cls.remove_locations = rospy.ServiceProxy(NS + "remove_locations", RemoveLocations)
        cls.add_objects = rospy.ServiceProxy(NS + "add_collision_objects", AddCollisionObjects)
        cls.remove_objects = rospy.ServiceProxy(NS + "remove_collision_objects", RemoveCollisionObjects)
        cls.detach = rospy.ServiceProxy(NS + "detach_object", DetachObject)
        time.sleep(0.5)
        cls.baseline_locations = {m.name: m for m in cls.list_locations().locations}
        cls.baseline_objects = {o.id: o for o in cls.get_scene().objects}

    def location(self, name, delta):
        q = np.array(HOME)
        q[0] += delta
        world = self.robot.model.rigid_transform("world", "base_link") @ self.group.fk(q)
        position, quat = matrix_to_pose(world)
        return Location(
            name=name,
            frame="world",
            pose=pose_msg(position, quat),
            approach_pose=pose_msg((0, 0, -0.1)),
            leave_pose=pose_msg((0, 0, -0.15)),
        )

    def state(self):
        """Locations and scene objects as the services report them (serialised, so any change shows)."""
        scene = self.get_scene()
        locations = sorted((m.name, str(m)) for m in self.list_locations().locations)
        objects = sorted((o.id, str(o)) for o in scene.objects)
        return scene.version, locations, objects, list(scene.attached_ids)

    def restore(self):
        """Back to the world the test started with, after a request that succeeded."""
        scene = self.get_scene()
        for oid in scene.attached_ids:
            self.detach(oid)
        current = {o.id: o for o in self.get_scene().objects}
        changed = [oid for oid, o in current.items() if str(o) != str(self.baseline_objects.get(oid))]
        if changed:
            self.assertEqual(self.remove_objects(changed).code.val, ErrorCodes.SUCCESS)
        missing = [o for oid, o in self.baseline_objects.items() if oid not in current or oid in changed]
        if missing:
            self.assertEqual(self.add_objects(missing).code.val, ErrorCodes.SUCCESS)
        names = {m.name for m in self.list_locations().locations}
        extra = sorted(names - set(self.baseline_locations))
        if extra:
            self.assertEqual(self.remove_locations(extra).code.val, ErrorCodes.SUCCESS)
        gone = [m for n, m in self.baseline_locations.items() if n not in names]
        if gone:
            self.assertEqual(self.add_locations(gone, []).code.val, ErrorCodes.SUCCESS)

    def valid_requests(self):
        box = CollisionObject(id="fz_box", frame_id="world", pose=pose_msg((0.6, 0.3, 1.0)))
        box.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.1, 0.1, 0.1])]
        box.primitive_poses = [pose_msg()]
        crate_pose = PoseStamped(pose=pose_msg((0.7, 0.0, 0.95)))
        crate_pose.header.frame_id = "world"
        target = PoseStamped(pose=self.location("t", -0.6).pose)
        target.header.frame_id = "world"
        return [
            (NS + "add_locations", AddLocations, AddLocationsRequest([self.location("fz_loc", 0.4)], [])),
            (NS + "remove_locations", RemoveLocations, RemoveLocationsRequest(["bin_left"])),
            (NS + "get_location_ik", GetLocationIk, GetLocationIkRequest("bin_left", GROUP)),
            (NS + "add_collision_objects", AddCollisionObjects, AddCollisionObjectsRequest([box])),
            (NS + "remove_collision_objects", RemoveCollisionObjects, RemoveCollisionObjectsRequest(["crate"])),
            (NS + "move_collision_object", MoveCollisionObject, MoveCollisionObjectRequest("crate", crate_pose)),
            (NS + "attach_object", AttachObject, AttachObjectRequest("crate", "tool0", ["gripper_left_finger"])),
            (NS + "detach_object", DetachObject, DetachObjectRequest("crate")),
            (NS + "clear_octomap", Trigger, TriggerRequest()),
            (NS + "list_collision_objects", ListCollisionObjects, ListCollisionObjectsRequest()),
            (NS + "list_locations", ListLocations, ListLocationsRequest()),
            (NS + "get_scene", GetScene, GetSceneRequest()),
            (NS + "plan", Plan, PlanRequest(group=GROUP, joint_goal=self.location_q(0.3), solution=-1, start=HOME)),
            (
                NS + "plan",
                Plan,
                PlanRequest(group=GROUP, locations=["bin_left"], phase="approach", solution=-1, start=HOME),
            ),
            (NS + "plan", Plan, PlanRequest(group=GROUP, pose_goal=target, solution=-1, start=HOME)),
            (
                "/kinematics_server/compute_fk",
                GetPositionFK,
                GetPositionFKRequest(group=GROUP, positions=HOME, frame_id="world"),
            ),
            (
                "/kinematics_server/compute_ik",
                GetPositionIK,
                GetPositionIKRequest(group=GROUP, pose=target, max_solutions=0, seed=HOME, timeout=0.0),
            ),
        ]

    def location_q(self, delta):
        q = list(HOME)
        q[0] += delta
        return q

    def test_every_field_broken_gets_an_answer_and_a_refusal_changes_nothing(self):
        started = time.monotonic()
        calls, refusals, slowest = 0, 0, 0.0
        codes = {}
        for name, kind, valid in self.valid_requests():
            proxy = rospy.ServiceProxy(name, kind)
            cases = [(("<valid>",), valid)]
            for path, field_kind in leaves(valid):
                for value in broken_values(field_kind, get(valid, path)):
                    cases.append((path, with_value(valid, path, value)))
            for path, request in cases:
                before = self.state()
                t0 = time.monotonic()
                try:
                    response = proxy(request)
                except rospy.ServiceException as exc:
                    self.fail(f"{name} {'.'.join(map(str, path))}: raised through rospy: {exc}")
                slowest = max(slowest, time.monotonic() - t0)
                calls += 1
                if hasattr(response, "code"):
                    code = response.code.val
                elif hasattr(response, "success"):
                    code = ErrorCodes.SUCCESS if response.success else ErrorCodes.FAILURE
                else:
                    code = ErrorCodes.SUCCESS  # a listing: it has no way to refuse
                codes[code] = codes.get(code, 0) + 1
                message = getattr(response, "message", "")
                where = f"{name} {'.'.join(map(str, path))}"
                self.assertLess(len(message), 2000, f"{where}: {message[:300]}")
                if code != ErrorCodes.SUCCESS:
                    refusals += 1
                    self.assertTrue(message, f"{where}: refused without a message")
                    self.assertEqual(self.state(), before, f"{where}: refused ({code}: {message}) but changed")
                else:
                    self.restore()
            self.restore()
        elapsed = time.monotonic() - started
        rospy.loginfo(
            "fuzz: %d calls, %d refused, codes %s, slowest %.2f s, %.1f s", calls, refusals, codes, slowest, elapsed
        )
        self.assertGreaterEqual(calls, 300)
        self.assertGreater(refusals, calls // 2)
        self.assertLess(slowest, 15.0)
        # the node still serves a valid request
        plan = rospy.ServiceProxy(NS + "plan", Plan)
        res = plan(group=GROUP, joint_goal=self.location_q(0.5), solution=-1, start=HOME)
        self.assertEqual(res.code.val, ErrorCodes.SUCCESS, res.message)
        self.assertEqual(sorted(m.name for m in self.list_locations().locations), sorted(self.baseline_locations))


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "fuzz_services", FuzzServicesTest)
