#!/usr/bin/env python3
"""rostest: the second paper's plan_and_move server on the simulated UR10 cell (issue 14): NPC around
a known obstacle, WPC past a barrier only the camera sees (checked against the simulated world's
ground truth), the accuracy of the reached pose, a goal in a non-base frame, every bad input, and a
malformed reload that leaves the old pipeline serving."""

import math
import tempfile
import threading
import time
import unittest
from pathlib import Path

import actionlib
import numpy as np
import rospy
import rostest
import yaml
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger, TriggerResponse

from manipulation_framework.collision import CollisionChecker
from manipulation_framework.model.codes import Code
from manipulation_framework.model.geometry import Pose, pose_error, pose_to_matrix
from manipulation_framework.model.yaml_file import read_yaml
from manipulation_framework.msg import PlanAndMoveAction, PlanAndMoveGoal
from manipulation_framework.planning.paths import densify
from manipulation_framework.robot.body import RobotBody
from manipulation_framework.robot.config import load_robot
from manipulation_framework.ros.point_cloud import cloud_msg
from manipulation_framework.scene.acm import default_allowed
from manipulation_framework.scene.objects import make_object
from manipulation_framework.scene.planning_scene import PlanningScene
from manipulation_framework.sim.ground_truth import SimWorld

ROOT = Path(__file__).resolve().parents[2]
PIPELINE = ROOT / "config" / "cells" / "ur10" / "pipeline.yaml"
CAMERA = read_yaml(ROOT / "config" / "cells" / "ur10" / "camera.yaml")
SERVER = "/planning_server"


class PipelineServerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("pipeline_test")
        cls.client = actionlib.SimpleActionClient(f"{SERVER}/manipulator/plan_and_move", PlanAndMoveAction)
        assert cls.client.wait_for_server(rospy.Duration(240.0)), "plan_and_move did not come up"
        cls.robot = load_robot(ROOT / "config" / "cells" / "ur10" / "cell.yaml")
        cls.group = cls.robot.group("manipulator")
        cls.joints, cls.lock, cls.recording = None, threading.Lock(), None
        rospy.Subscriber("/joint_states", JointState, cls._on_joints, queue_size=50)
        body = RobotBody(cls.robot.model)
        allowed = default_allowed(body, cls.robot.urdf, samples=300)
        truth = PlanningScene(body, allowed)
        for obj in SimWorld.from_yaml(ROOT / "config" / "cells" / "ur10" / "barrier_world.yaml").objects():
            truth.add_object(make_object(obj.name, [(obj.shape, np.eye(4))], obj.pose))
        cls.truth = CollisionChecker(body, truth.snapshot(), cls.group.chain)  # the simulated world as it is
        cls.moves = read_yaml(PIPELINE)["moves"]
        deadline = time.monotonic() + 120.0
        while cls.joints is None and time.monotonic() < deadline:  # the simulated cell is up
            time.sleep(0.1)
        cls.publisher = rospy.Publisher("/test_cloud", type(cloud_msg(np.zeros((1, 3)), "x")), queue_size=1, latch=True)

    @classmethod
    def _on_joints(cls, msg):
        names = cls.group.joint_names
        if not all(n in msg.name for n in names):
            return
        q = np.array([msg.position[msg.name.index(n)] for n in names])
        with cls.lock:
            cls.joints = q
            if cls.recording is not None:
                cls.recording.append(q)

    def send(self, timeout=120.0, **fields):
        goal = PlanAndMoveGoal(**{"execute": True, **fields})
        self.client.send_goal(goal)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(timeout)), "no result in time")
        return self.client.get_result()

    def current(self) -> np.ndarray:
        time.sleep(0.3)
        with self.lock:
            return self.joints.copy()

    def target(self, name: str) -> np.ndarray:
        """The move's end-link goal in base_link (world-frame goals of gripper_tcp here)."""
        goal = self.moves[name]["Goal"]
        base_from_world = np.linalg.inv(self.robot.model.rigid_transform("world", "base_link"))
        return base_from_world @ pose_to_matrix(goal[:3], goal[3:])

    def clears_truth(self, positions) -> bool:
        return bool(np.all(self.truth.valid_states(densify(np.asarray(positions), 0.002))))

    def reload(self, doc) -> TriggerResponse:
        path = Path(tempfile.mkdtemp()) / "pipeline.yaml"
        path.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc))
        rospy.set_param(f"{SERVER}/pipeline_file", str(path))
        return rospy.ServiceProxy(f"{SERVER}/reload_pipeline", Trigger)()

    # ---- in order: the robot moves between them ---------------------------------------------------
    def test_1_npc_around_the_known_obstacle_to_the_scan_pose_accurately(self):
        result = self.send(mode="NPC", move_name="scan")
        self.assertEqual(result.code.val, Code.SUCCESS, result.message)
        self.assertTrue(result.executed)
        skipped = dict(zip(result.heuristics, result.skipped))
        self.assertTrue(skipped["PointCloudRetrieval"] and not skipped["Planning"])
        reached = self.group.fk(self.current())
        position, angle = pose_error(reached, self.target("scan"))
        print(f"[pipeline] scan reached within {position * 1e3:.2e} mm, {math.degrees(angle):.2e} deg")
        self.assertLess(position, 1e-4)
        self.assertLess(math.degrees(angle), 0.01)
        stored = rospy.get_param(f"{SERVER}/last_trajectory")
        self.assertEqual(stored["joint_names"], self.group.joint_names)

    def test_2_wpc_clears_the_barrier_only_the_camera_sees(self):
        blind = self.send(mode="NPC", move_name="goal", execute=False)
        self.assertEqual(blind.code.val, Code.SUCCESS, blind.message)
        planned = [p.positions for p in blind.trajectory.points]
        self.assertFalse(self.clears_truth(planned), "without the cloud the path should hit the barrier")
        cls = type(self)
        with self.lock:
            cls.recording = []
        seen = self.send(mode="WPC", move_name="goal")
        with self.lock:
            executed, cls.recording = cls.recording, None
        self.assertEqual(seen.code.val, Code.SUCCESS, seen.message)
        notes = yaml.safe_load(seen.notes)
        print(f"[pipeline] WPC notes {notes}; times {dict(zip(seen.heuristics, np.round(seen.durations, 3)))}")
        self.assertGreater(notes["octomap_voxels"], 100)
        self.assertGreater(len(executed), 50)
        self.assertTrue(self.clears_truth(executed), "the executed path touches the true barrier")
        position, angle = pose_error(self.group.fk(self.current()), self.target("goal"))
        self.assertLess(position, 1e-4)
        self.assertLess(math.degrees(angle), 0.01)

    def test_3_a_goal_in_the_cameras_frame_of_tool0(self):
        camera = pose_to_matrix(CAMERA["pose"][:3], CAMERA["pose"][3:])  # world <- optical
        world_tcp = pose_to_matrix(self.moves["scan"]["Goal"][:3], self.moves["scan"]["Goal"][3:])
        tool0 = np.linalg.inv(camera) @ world_tcp @ self.robot.model.rigid_transform("gripper_tcp", "tool0")
        goal = PoseStamped()
        goal.header.frame_id = CAMERA["frame"]
        values = Pose.from_matrix(tool0).to_list()
        p, q = goal.pose.position, goal.pose.orientation
        p.x, p.y, p.z, q.x, q.y, q.z, q.w = values
        result = self.send(mode="WPC", target=goal, tool_frame="tool0")
        self.assertEqual(result.code.val, Code.SUCCESS, result.message)
        position, angle = pose_error(self.group.fk(self.current()), self.target("scan"))
        self.assertLess(position, 1e-4)
        self.assertLess(math.degrees(angle), 0.01)

    def test_4_bad_goals_are_refused_and_the_robot_stays(self):
        before = self.current()
        nan = PoseStamped()
        nan.header.frame_id = "world"
        nan.pose.position.x = float("nan")
        nan.pose.orientation.w = 1.0
        unknown = PoseStamped()
        unknown.header.frame_id = "no_such_frame"
        unknown.pose.orientation.w = 1.0
        cases = [
            ({"mode": "WPC", "move_name": "nowhere"}, Code.UNKNOWN_MOVE),
            ({"mode": "NPC", "target": nan, "tool_frame": "gripper_tcp"}, Code.INVALID_GOAL_CONSTRAINTS),
            ({"mode": "NPC", "target": unknown, "tool_frame": "gripper_tcp"}, Code.FRAME_TRANSFORM_FAILURE),
            ({"mode": "LOOK", "move_name": "goal"}, Code.INVALID_REQUEST),
        ]
        for fields, code in cases:
            result = self.send(**fields)
            self.assertEqual(result.code.val, code, f"{fields}: {result.message}")
            self.assertEqual(self.client.get_state(), actionlib.GoalStatus.ABORTED)
        self.assertLess(np.max(np.abs(self.current() - before)), 1e-3)

    def test_5_cloud_problems_and_a_malformed_reload(self):
        doc = read_yaml(PIPELINE)
        doc["pipeline"][0] = {"PointCloudRetrieval": {"topic": "/no_cloud_here", "timeout": 0.5}}
        self.assertTrue(self.reload(doc).success)
        result = self.send(mode="WPC", move_name="goal")
        self.assertEqual(result.code.val, Code.POINT_CLOUD_TIMEOUT, result.message)
        doc["pipeline"][0] = {"PointCloudRetrieval": {"topic": "/test_cloud", "timeout": 3.0}}
        self.assertTrue(self.reload(doc).success)
        for points, frame, code in [
            (np.random.default_rng(0).uniform(0, 1, (500, 3)), "frame_nobody_knows", Code.UNKNOWN_CLOUD_FRAME),
            (np.full((500, 3), np.nan), "world", Code.EMPTY_POINT_CLOUD),
        ]:
            threading.Timer(0.5, lambda p=points, f=frame: self.publisher.publish(cloud_msg(p, f))).start()
            result = self.send(mode="WPC", move_name="goal")
            self.assertEqual(result.code.val, code, result.message)
        for text, words in [
            ("pipeline: [ {Planning: {planning_time: -1}} ]", "INVALID_PIPELINE -131"),
            ("pipeline: [ {Planning", "INVALID_PIPELINE -131"),  # not YAML
            ("pipeline: [ {Planing: {}} ]", "UNKNOWN_HEURISTIC -130"),
        ]:
            bad = self.reload(text)
            self.assertFalse(bad.success)
            self.assertIn(words, bad.message)
            self.assertIn("pipeline.yaml", bad.message)
        result = self.send(mode="NPC", move_name="goal", execute=False)  # the previous pipeline still serves
        self.assertEqual(result.code.val, Code.SUCCESS, result.message)


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "pipeline", PipelineServerTest)
