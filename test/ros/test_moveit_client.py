#!/usr/bin/env python3
"""rostest: a MoveIt client written only from the moveit_msgs definitions (it imports nothing of
manipulation_framework) against move_group's interfaces on the simulated cell (issue 36): joint and pose
goals, plan-only then execute_trajectory, a Cartesian path, IK with and without collisions, a box and an
inline mesh through apply_planning_scene and the topics, an attached object carried through a plan,
get_planning_scene read-backs, a preempted execution, and bad inputs answered with MoveIt's codes.

Private parameters: `group`, `joints`, `link` (the group's end link), `tcp` (a link rigidly on it, where
a carried object is held), `frame` (the planning frame), `full` (false: the joint and pose goals only,
for a robot brought by a MoveIt config package), `home` (joint values the run starts from), `pick` (an
object the cell's gripper can take: {id, size, at, to, support}: pickup and place run)."""

import math
import threading
import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Point, Pose, PoseStamped
from moveit_msgs.msg import (
    AttachedCollisionObject,
    CollisionObject,
    Constraints,
    DisplayTrajectory,
    ExecuteTrajectoryAction,
    ExecuteTrajectoryGoal,
    Grasp,
    JointConstraint,
    MoveGroupAction,
    MoveGroupGoal,
    MoveItErrorCodes,
    ObjectColor,
    OrientationConstraint,
    PickupAction,
    PickupGoal,
    PlaceAction,
    PlaceGoal,
    PlaceLocation,
    PlanningScene,
    PlanningSceneComponents,
    PositionConstraint,
    RobotState,
)
from moveit_msgs.srv import (
    ApplyPlanningScene,
    GetCartesianPath,
    GetCartesianPathRequest,
    GetMotionPlan,
    GetPlanningScene,
    GetPositionFK,
    GetPositionIK,
    GetPositionIKRequest,
    GetStateValidity,
    QueryPlannerInterfaces,
)
from sensor_msgs.msg import JointState
from shape_msgs.msg import Mesh, MeshTriangle, SolidPrimitive

UR_JOINTS = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
]
UR_HOME = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
TIMEOUT = 120.0  # s for one goal (a plan and a motion of the simulated cell in real time)
HELD_AHEAD = 0.1  # m along the TCP's z where a carried sphere is held (clear of the tool on any robot)


def pose(x=0.0, y=0.0, z=0.0, q=(0.0, 0.0, 0.0, 1.0)) -> Pose:
    p = Pose()
    p.position.x, p.position.y, p.position.z = x, y, z
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = q
    return p


def ahead(p: Pose, distance: float):
    """The point `distance` along a pose's z axis."""
    x, y, z, w = p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w
    axis = (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y))
    return tuple(c + distance * a for c, a in zip((p.position.x, p.position.y, p.position.z), axis))


def box_object(oid: str, frame: str, at: Pose, size=(0.1, 0.1, 0.1)) -> CollisionObject:
    obj = CollisionObject(id=oid, operation=CollisionObject.ADD, pose=at)
    obj.header.frame_id = frame
    obj.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=list(size))]
    obj.primitive_poses = [pose()]
    return obj


def mesh_object(oid: str, frame: str, at: Pose, bad_index: bool = False) -> CollisionObject:
    """A tetrahedron 10 cm on a side, sent inline (vertices and triangles)."""
    corners = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0, 0.1)]
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 9 if bad_index else 3)]
    obj = CollisionObject(id=oid, operation=CollisionObject.ADD, pose=at)
    obj.header.frame_id = frame
    obj.meshes = [
        Mesh(triangles=[MeshTriangle(vertex_indices=list(f)) for f in faces], vertices=[Point(*c) for c in corners])
    ]
    obj.mesh_poses = [pose()]
    return obj


def matrix_of(p: Pose) -> np.ndarray:
    x, y, z, w = p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = p.position.x, p.position.y, p.position.z
    return m


def pose_of(m: np.ndarray) -> Pose:
    r = m[:3, :3]
    w = math.sqrt(max(0.0, 1 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + r[0, 0] - r[1, 1] - r[2, 2])) / 2, r[2, 1] - r[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] + r[1, 1] - r[2, 2])) / 2, r[0, 2] - r[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] - r[1, 1] + r[2, 2])) / 2, r[1, 0] - r[0, 1])
    return pose(*m[:3, 3], (x, y, z, w))


def diff(objects=(), attached=()) -> PlanningScene:
    scene = PlanningScene(is_diff=True)
    scene.world.collision_objects = list(objects)
    scene.robot_state.is_diff = True
    scene.robot_state.attached_collision_objects = list(attached)
    return scene


class MoveItClient(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("moveit_client", anonymous=True)
        cls.group = rospy.get_param("~group", "manipulator")
        cls.names = list(rospy.get_param("~joints", UR_JOINTS))
        cls.home = [float(v) for v in rospy.get_param("~home", UR_HOME)]
        cls.link = rospy.get_param("~link", "tool0")
        cls.tcp = rospy.get_param("~tcp", "gripper_tcp")
        cls.frame = rospy.get_param("~frame", "world")
        cls.full = bool(rospy.get_param("~full", True))
        cls.move = actionlib.SimpleActionClient("move_group", MoveGroupAction)
        cls.execute = actionlib.SimpleActionClient("execute_trajectory", ExecuteTrajectoryAction)
        deadline = rospy.Duration(600.0)  # a first start builds the collision caches
        assert cls.move.wait_for_server(deadline), "no move_group action server"
        assert cls.execute.wait_for_server(rospy.Duration(60.0)), "no execute_trajectory action server"
        for name in ("compute_fk", "compute_ik", "compute_cartesian_path", "get_planning_scene"):
            rospy.wait_for_service(name, timeout=60.0)
        cls.fk = rospy.ServiceProxy("compute_fk", GetPositionFK)
        cls.ik = rospy.ServiceProxy("compute_ik", GetPositionIK)
        cls.cartesian = rospy.ServiceProxy("compute_cartesian_path", GetCartesianPath)
        cls.get_scene = rospy.ServiceProxy("get_planning_scene", GetPlanningScene)
        cls.apply_scene = rospy.ServiceProxy("apply_planning_scene", ApplyPlanningScene)
        cls.scene_topic = rospy.Publisher("planning_scene", PlanningScene, queue_size=4)
        cls.object_topic = rospy.Publisher("collision_object", CollisionObject, queue_size=4)
        cls.attached_topic = rospy.Publisher("attached_collision_object", AttachedCollisionObject, queue_size=4)
        cls.plan = rospy.ServiceProxy("plan_kinematic_path", GetMotionPlan)
        cls.validity = rospy.ServiceProxy("check_state_validity", GetStateValidity)
        cls.planners = rospy.ServiceProxy("query_planner_interface", QueryPlannerInterfaces)
        cls.shown, cls.monitored = [], []
        rospy.Subscriber("move_group/display_planned_path", DisplayTrajectory, cls.shown.append, queue_size=10)
        rospy.Subscriber("move_group/monitored_planning_scene", PlanningScene, cls.monitored.append, queue_size=10)
        cls._joints = {}
        cls._lock = threading.Lock()
        cls._sub = rospy.Subscriber("joint_states", JointState, cls._on_joints, queue_size=10)
        end = time.monotonic() + 60.0
        while cls.current() is None and time.monotonic() < end:
            time.sleep(0.05)
        assert cls.current() is not None, "no joint_states"
        cls.go_home()

    @classmethod
    def _on_joints(cls, msg):
        with cls._lock:
            for name, position, velocity in zip(msg.name, msg.position, msg.velocity or [0.0] * len(msg.name)):
                cls._joints[name] = (position, velocity)

    @classmethod
    def current(cls, velocity=False):
        with cls._lock:
            if any(n not in cls._joints for n in cls.names):
                return None
            return np.array([cls._joints[n][1 if velocity else 0] for n in cls.names])

    # ---- goals -----------------------------------------------------------------------------
    @classmethod
    def joint_goal(cls, values, plan_only=False, scaling=0.0) -> MoveGroupGoal:
        goal = MoveGroupGoal()
        goal.request.group_name = cls.group
        goal.request.allowed_planning_time = 5.0
        goal.request.num_planning_attempts = 1
        goal.request.max_velocity_scaling_factor = scaling
        goal.request.goal_constraints = [
            Constraints(
                joint_constraints=[
                    JointConstraint(
                        joint_name=n, position=float(v), tolerance_above=1e-3, tolerance_below=1e-3, weight=1
                    )
                    for n, v in zip(cls.names, values)
                ]
            )
        ]
        goal.planning_options.plan_only = plan_only
        goal.planning_options.planning_scene_diff.is_diff = True
        goal.planning_options.planning_scene_diff.robot_state.is_diff = True
        return goal

    def pose_goal(self, target: PoseStamped, link=None) -> MoveGroupGoal:
        goal = self.joint_goal(self.home)
        goal.request.goal_constraints = [Constraints()]
        position = PositionConstraint(link_name=link or self.link, weight=1.0)
        position.header = target.header
        position.constraint_region.primitives = [SolidPrimitive(type=SolidPrimitive.SPHERE, dimensions=[1e-3])]
        position.constraint_region.primitive_poses = [
            pose(target.pose.position.x, target.pose.position.y, target.pose.position.z)
        ]
        orientation = OrientationConstraint(link_name=link or self.link, orientation=target.pose.orientation, weight=1)
        orientation.header = target.header
        orientation.absolute_x_axis_tolerance = orientation.absolute_y_axis_tolerance = 1e-3
        orientation.absolute_z_axis_tolerance = 1e-3
        goal.request.goal_constraints[0].position_constraints = [position]
        goal.request.goal_constraints[0].orientation_constraints = [orientation]
        return goal

    def send(self, goal, client=None, timeout=TIMEOUT):
        """(actionlib state, result, status text) of a goal run to its end."""
        client = client or self.move
        client.send_goal(goal)
        self.assertTrue(client.wait_for_result(rospy.Duration(timeout)), "the goal did not end")
        return client.get_state(), client.get_result(), client.get_goal_status_text()

    @classmethod
    def go_home(cls):
        cls.move.send_goal(cls.joint_goal(cls.home))
        cls.move.wait_for_result(rospy.Duration(TIMEOUT))
        assert cls.move.get_result().error_code.val == MoveItErrorCodes.SUCCESS, cls.move.get_goal_status_text()

    def state_of(self, values) -> RobotState:
        state = RobotState()
        state.joint_state.name, state.joint_state.position = self.names, [float(v) for v in values]
        return state

    def fk_of(self, values, link=None) -> PoseStamped:
        answer = self.fk(
            fk_link_names=[link or self.link],
            robot_state=self.state_of(values),
            header=rospy.Header(frame_id=self.frame),
        )
        self.assertEqual(answer.error_code.val, MoveItErrorCodes.SUCCESS)
        return answer.pose_stamped[0]

    def assert_at(self, values, atol=2e-3):
        end = time.monotonic() + 5.0
        while time.monotonic() < end and not np.allclose(self.current(), values, atol=atol):
            time.sleep(0.05)
        self.assertTrue(np.allclose(self.current(), values, atol=atol), f"at {self.current()}, not {values}")

    def scene_now(self, components: int) -> PlanningScene:
        return self.get_scene(components=PlanningSceneComponents(components=components)).scene

    def world_names(self):
        scene = self.scene_now(PlanningSceneComponents.WORLD_OBJECT_NAMES)
        return sorted(o.id for o in scene.world.collision_objects)

    def wait_for(self, condition, what, timeout=10.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if condition():
                return
            time.sleep(0.05)
        self.fail(f"{what} within {timeout} s")

    def turned(self, pan=0.0, lift=0.0, elbow=0.0):
        values = list(self.home)
        values[0] += pan
        values[1] += lift
        values[2] += elbow
        return values

    # ---- goals that move the robot ---------------------------------------------------------
    def test_01_a_joint_goal_plans_and_executes(self):
        target = self.turned(pan=0.4, lift=0.2)
        state, result, text = self.send(self.joint_goal(target))
        self.assertEqual((state, result.error_code.val), (GoalStatus.SUCCEEDED, MoveItErrorCodes.SUCCESS), text)
        planned = result.planned_trajectory.joint_trajectory
        self.assertEqual(sorted(planned.joint_names), sorted(self.names))
        self.assertGreater(len(planned.points), 1)
        self.assertGreater(result.planning_time, 0.0)
        self.assert_at(target)

    def test_02_a_pose_goal_of_the_end_link_is_reached(self):
        target = self.fk_of(self.turned(pan=-0.3, lift=0.15, elbow=-0.2))
        state, result, text = self.send(self.pose_goal(target))
        self.assertEqual(result.error_code.val, MoveItErrorCodes.SUCCESS, text)
        self.assertEqual(state, GoalStatus.SUCCEEDED)
        time.sleep(0.3)
        reached = self.fk_of(self.current()).pose.position
        wanted = target.pose.position
        self.assertLess(math.dist((reached.x, reached.y, reached.z), (wanted.x, wanted.y, wanted.z)), 3e-3)

    def test_03_plan_only_then_execute_trajectory(self):
        if not self.full:
            self.skipTest("joint and pose goals only")
        before = self.current()
        target = self.turned(pan=0.25, elbow=-0.25)
        state, result, text = self.send(self.joint_goal(target, plan_only=True))
        self.assertEqual((state, result.error_code.val), (GoalStatus.SUCCEEDED, MoveItErrorCodes.SUCCESS), text)
        time.sleep(0.3)
        self.assertTrue(np.allclose(self.current(), before, atol=1e-3), "plan_only moved the robot")
        state, done, text = self.send(ExecuteTrajectoryGoal(trajectory=result.planned_trajectory), self.execute)
        self.assertEqual((state, done.error_code.val), (GoalStatus.SUCCEEDED, MoveItErrorCodes.SUCCESS), text)
        self.assert_at(target)

    def test_04_a_cartesian_path_moves_the_end_link_on_a_line(self):
        if not self.full:
            self.skipTest("joint and pose goals only")
        self.go_home()
        start = self.fk_of(self.current())
        waypoints = []
        for dz, dy in ((-0.1, 0.0), (-0.1, 0.1)):
            p = pose(start.pose.position.x, start.pose.position.y + dy, start.pose.position.z + dz)
            p.orientation = start.pose.orientation
            waypoints.append(p)
        request = GetCartesianPathRequest(
            group_name=self.group, link_name=self.link, waypoints=waypoints, max_step=0.01, avoid_collisions=True
        )
        request.header.frame_id = self.frame
        answer = self.cartesian(request)
        self.assertEqual(answer.error_code.val, MoveItErrorCodes.SUCCESS)
        self.assertAlmostEqual(answer.fraction, 1.0, places=6)
        points = answer.solution.joint_trajectory.points
        self.assertGreater(len(points), 10)
        ends = [self.fk_of(p.positions).pose.position for p in points[:: max(1, len(points) // 8)]]
        for e in ends:  # on the two lines: x stays
            self.assertAlmostEqual(e.x, start.pose.position.x, delta=2e-3)
        state, done, text = self.send(ExecuteTrajectoryGoal(trajectory=answer.solution), self.execute)
        self.assertEqual(done.error_code.val, MoveItErrorCodes.SUCCESS, text)
        time.sleep(0.3)
        reached = self.fk_of(self.current()).pose.position
        self.assertAlmostEqual(reached.y, waypoints[-1].position.y, delta=3e-3)
        self.assertAlmostEqual(reached.z, waypoints[-1].position.z, delta=3e-3)
        request.waypoints = [pose(9.0, 0.0, 1.0, (0, 0, 0, 1))]  # out of reach: the part up to where IK ends
        partial = self.cartesian(request)
        self.assertEqual(partial.error_code.val, MoveItErrorCodes.SUCCESS)
        self.assertTrue(0.0 <= partial.fraction < 0.5, partial.fraction)
        request.group_name = "no_group"
        self.assertEqual(self.cartesian(request).error_code.val, MoveItErrorCodes.INVALID_GROUP_NAME)
        self.go_home()

    def test_05_ik_with_and_without_collisions(self):
        if not self.full:
            self.skipTest("joint and pose goals only")
        seed = self.turned(pan=0.3, lift=0.2)
        target = self.fk_of(seed)

        request = GetPositionIKRequest()
        request.ik_request.group_name, request.ik_request.pose_stamped = self.group, target
        request.ik_request.robot_state, request.ik_request.avoid_collisions = self.state_of(seed), True
        self.assertEqual(self.ik(request).error_code.val, MoveItErrorCodes.SUCCESS)
        blocker = box_object("ik_blocker", self.frame, target.pose, (0.15, 0.15, 0.15))  # around the flange
        self.assertTrue(self.apply_scene(scene=diff([blocker])).success)
        try:
            self.assertEqual(self.ik(request).error_code.val, MoveItErrorCodes.NO_IK_SOLUTION)
            request.ik_request.avoid_collisions = False
            answer = self.ik(request)
            self.assertEqual(answer.error_code.val, MoveItErrorCodes.SUCCESS)
            q = dict(zip(answer.solution.joint_state.name, answer.solution.joint_state.position))
            got = [q[n] for n in self.names]
            self.assertTrue(np.allclose(got, seed, atol=1e-4), f"{got} is not the seed {seed}")
        finally:
            self.assertTrue(
                self.apply_scene(
                    scene=diff([CollisionObject(id="ik_blocker", operation=CollisionObject.REMOVE)])
                ).success
            )

    # ---- the planning scene ------------------------------------------------------------------
    def test_06_objects_through_the_service_and_the_topics_read_back(self):
        if not self.full:
            self.skipTest("joint and pose goals only")
        before = self.world_names()
        added = [
            box_object("svc_box", self.frame, pose(-0.6, 0.5, 1.0)),
            mesh_object("svc_mesh", self.frame, pose(-0.6, -0.5, 1.0)),
        ]
        self.assertTrue(self.apply_scene(scene=diff(added)).success)
        on_topic = diff(
            [
                box_object("topic_box", self.frame, pose(-0.7, 0.3, 1.1)),
                mesh_object("topic_mesh", self.frame, pose(-0.7, -0.3, 1.1)),
            ]
        )
        color = ObjectColor(id="topic_box")
        color.color.r, color.color.a = 1.0, 0.8
        on_topic.object_colors = [color]
        self.scene_topic.publish(on_topic)
        self.object_topic.publish(box_object("co_box", self.frame, pose(-0.8, 0.0, 1.2)))
        mine = {"svc_box", "svc_mesh", "topic_box", "topic_mesh", "co_box"}
        self.wait_for(lambda: mine <= set(self.world_names()), "the topics' objects in the scene")
        everything = PlanningSceneComponents.WORLD_OBJECT_GEOMETRY | PlanningSceneComponents.OBJECT_COLORS
        scene = self.scene_now(everything)
        objects = {o.id: o for o in scene.world.collision_objects}
        mesh = objects["svc_mesh"].meshes[0]
        self.assertEqual((len(mesh.vertices), len(mesh.triangles)), (4, 4))
        position = objects["svc_mesh"].pose.position
        self.assertAlmostEqual(position.x, -0.6, places=6)
        self.assertEqual(list(objects["svc_box"].primitives[0].dimensions), [0.1, 0.1, 0.1])
        colors = {c.id: c.color for c in scene.object_colors}
        self.assertAlmostEqual(colors["topic_box"].r, 1.0)
        names_only = self.scene_now(PlanningSceneComponents.WORLD_OBJECT_NAMES).world.collision_objects
        self.assertFalse(any(o.primitives or o.meshes for o in names_only))
        self.assertTrue(
            self.apply_scene(
                scene=diff([CollisionObject(id=i, operation=CollisionObject.REMOVE) for i in sorted(mine)])
            ).success
        )
        self.assertEqual(self.world_names(), before)

    def test_07_an_attached_object_is_carried_through_a_plan(self):
        if not self.full:
            self.skipTest("joint and pose goals only")
        self.go_home()
        carried = AttachedCollisionObject(link_name=self.link)
        carried.object = CollisionObject(id="carried", operation=CollisionObject.ADD, pose=pose(z=HELD_AHEAD))
        carried.object.header.frame_id = self.tcp
        carried.object.primitives = [SolidPrimitive(type=SolidPrimitive.SPHERE, dimensions=[0.02])]
        carried.object.primitive_poses = [pose()]
        carried.object.subframe_names, carried.object.subframe_poses = ["tip"], [pose(z=0.02)]
        self.attached_topic.publish(carried)

        def attached():
            scene = self.scene_now(PlanningSceneComponents.ROBOT_STATE_ATTACHED_OBJECTS)
            return {a.object.id: a for a in scene.robot_state.attached_collision_objects}

        self.wait_for(lambda: "carried" in attached(), "the attached object")
        self.assertEqual(attached()["carried"].link_name, self.link)
        self.assertEqual(list(attached()["carried"].object.subframe_names), ["tip"])
        here = self.current()
        tip = self.fk_of(here, self.tcp).pose
        request = GetPositionIKRequest()
        request.ik_request.group_name, request.ik_request.ik_link_name = self.group, "carried/tip"
        request.ik_request.pose_stamped = PoseStamped(header=rospy.Header(frame_id=self.frame), pose=tip)
        x, y, z = ahead(tip, HELD_AHEAD + 0.02)  # where the subframe is now
        request.ik_request.pose_stamped.pose.position.x = x
        request.ik_request.pose_stamped.pose.position.y = y
        request.ik_request.pose_stamped.pose.position.z = z
        request.ik_request.robot_state = self.state_of(here)
        solved = self.ik(request)  # a pose of the carried object's subframe: where the arm is
        self.assertEqual(solved.error_code.val, MoveItErrorCodes.SUCCESS)
        q = dict(zip(solved.solution.joint_state.name, solved.solution.joint_state.position))
        self.assertTrue(np.allclose([q[n] for n in self.names], here, atol=1e-3))
        target = self.turned(pan=0.5, lift=0.1)
        state, result, text = self.send(self.joint_goal(target))
        self.assertEqual(result.error_code.val, MoveItErrorCodes.SUCCESS, text)
        self.assert_at(target)
        drop = AttachedCollisionObject(link_name=self.link)
        drop.object = CollisionObject(id="carried", operation=CollisionObject.REMOVE)
        self.assertTrue(self.apply_scene(scene=diff(attached=[drop])).success)
        scene = self.scene_now(PlanningSceneComponents.WORLD_OBJECT_GEOMETRY)
        left = {o.id: o for o in scene.world.collision_objects}["carried"]  # back in the world, where it was carried
        tcp = self.fk_of(target, self.tcp).pose
        held = ahead(tcp, HELD_AHEAD)
        at = left.pose.position
        self.assertLess(math.dist((at.x, at.y, at.z), held), 1e-3)
        self.assertTrue(
            self.apply_scene(scene=diff([CollisionObject(id="carried", operation=CollisionObject.REMOVE)])).success
        )

    def test_08_a_preempted_execution_stops_the_arm(self):
        if not self.full:
            self.skipTest("joint and pose goals only")
        self.go_home()
        target = self.turned(pan=1.6)
        states = []
        self.move.send_goal(self.joint_goal(target, scaling=0.15), feedback_cb=lambda f: states.append(f.state))
        self.wait_for(lambda: "MONITOR" in states, "MONITOR feedback", timeout=30.0)
        time.sleep(1.0)
        self.move.cancel_goal()
        self.assertTrue(self.move.wait_for_result(rospy.Duration(30.0)))
        self.assertEqual(self.move.get_state(), GoalStatus.PREEMPTED)
        self.assertEqual(self.move.get_result().error_code.val, MoveItErrorCodes.PREEMPTED)
        self.assertEqual(states[0], "PLANNING")
        self.wait_for(lambda: states[-1] == "IDLE", "IDLE feedback (a topic apart from the result's)", timeout=3.0)
        time.sleep(1.0)
        self.assertLess(float(np.max(np.abs(self.current(velocity=True)))), 1e-3, "the arm did not stop")
        self.assertGreater(abs(self.current()[0] - target[0]), 0.2, "it ran to the goal")
        self.go_home()

    # ---- bad inputs ----------------------------------------------------------------------------
    def assert_refused(self, goal, code, words=""):
        state, result, text = self.send(goal)
        self.assertEqual(state, GoalStatus.ABORTED, text)
        self.assertEqual(result.error_code.val, code, text)
        self.assertTrue(text, "no message")
        if words:
            self.assertIn(words, text)

    def test_09_bad_inputs_get_moveits_codes_and_a_message(self):
        goal = self.joint_goal(self.home)
        goal.request.group_name = "no_group"
        self.assert_refused(goal, MoveItErrorCodes.INVALID_GROUP_NAME, "no_group")
        goal = self.joint_goal(self.home)
        goal.request.planner_id = "NoSuchPlannerkConfigDefault"
        self.assert_refused(goal, MoveItErrorCodes.INVALID_GROUP_NAME, "NoSuchPlanner")
        goal = self.joint_goal(self.home)
        goal.request.goal_constraints[0].joint_constraints[0].position = float("nan")
        self.assert_refused(goal, MoveItErrorCodes.INVALID_GOAL_CONSTRAINTS, "finite")
        target = self.fk_of(self.home)
        self.assert_refused(self.pose_goal(target, "no_link"), MoveItErrorCodes.INVALID_LINK_NAME, "no_link")
        target.pose.orientation.x = target.pose.orientation.y = target.pose.orientation.z = 0.0
        target.pose.orientation.w = 0.0
        self.assert_refused(self.pose_goal(target), MoveItErrorCodes.INVALID_GOAL_CONSTRAINTS, "zero quaternion")
        goal = self.joint_goal(self.home)
        goal.request.path_constraints.joint_constraints = list(goal.request.goal_constraints[0].joint_constraints)
        self.assert_refused(goal, MoveItErrorCodes.FAILURE, "path_constraints")
        before = self.world_names()
        bad = mesh_object("bad_mesh", self.frame, pose(-0.6, 0.0, 1.0), bad_index=True)
        self.assertFalse(
            self.apply_scene(scene=diff([box_object("good_box", self.frame, pose(-0.6, 0.4, 1.0)), bad])).success
        )
        self.assertEqual(self.world_names(), before)  # refused whole: the good box is not there either
        goal = self.joint_goal(self.home, plan_only=True)
        goal.planning_options.planning_scene_diff = diff([bad])
        self.assert_refused(goal, MoveItErrorCodes.FAILURE, "out of range")
        self.assertEqual(self.world_names(), before)
        goal = self.joint_goal(self.home)  # a refused goal's diff is not applied either
        goal.request.goal_constraints[0].joint_constraints[0].position = float("nan")
        goal.planning_options.planning_scene_diff = diff([box_object("good_box", self.frame, pose(-0.6, 0.4, 1.0))])
        self.assert_refused(goal, MoveItErrorCodes.INVALID_GOAL_CONSTRAINTS, "finite")
        self.assertEqual(self.world_names(), before)

    def test_10_pickup_and_place_a_scene_object(self):
        spec = rospy.get_param("~pick", None)
        if not spec:
            self.skipTest("no object the cell's gripper can take (~pick)")
        self.go_home()
        oid, frame = spec["id"], self.frame
        at, to = spec["at"], spec["to"]
        part = box_object(oid, frame, pose(*at), tuple(spec["size"]))
        self.assertTrue(self.apply_scene(scene=diff([part])).success)
        tip, tcp = matrix_of(self.fk_of(self.home).pose), matrix_of(self.fk_of(self.home, self.tcp).pose)
        tip_to_tcp = np.linalg.inv(tip) @ tcp
        down = matrix_of(pose(*at, (1.0, 0.0, 0.0, 0.0)))  # the TCP at the part's centre, pointing down
        pickup = actionlib.SimpleActionClient("pickup", PickupAction)
        place = actionlib.SimpleActionClient("place", PlaceAction)
        self.assertTrue(pickup.wait_for_server(rospy.Duration(30.0)) and place.wait_for_server(rospy.Duration(30.0)))
        goal = PickupGoal(target_name=oid, group_name=self.group, support_surface_name=spec.get("support", ""))
        grasp = Grasp(id="top", grasp_quality=1.0)
        grasp.grasp_pose.header.frame_id = frame
        grasp.grasp_pose.pose = pose_of(down @ np.linalg.inv(tip_to_tcp))  # of the tip link, as MoveIt's
        grasp.pre_grasp_approach.direction.header.frame_id = self.link
        grasp.pre_grasp_approach.direction.vector.z = 1.0
        grasp.pre_grasp_approach.desired_distance, grasp.pre_grasp_approach.min_distance = 0.12, 0.1
        grasp.post_grasp_retreat.direction.header.frame_id = frame
        grasp.post_grasp_retreat.direction.vector.z = 1.0
        grasp.post_grasp_retreat.desired_distance, grasp.post_grasp_retreat.min_distance = 0.15, 0.1
        side = Grasp(id="unreachable", grasp_quality=0.1, grasp_pose=PoseStamped(pose=pose(9.0, 0.0, 1.0)))
        side.grasp_pose.header.frame_id = frame
        goal.possible_grasps = [side, grasp]  # the better one is tried first
        bad = PickupGoal(target_name="ghost", group_name=self.group, possible_grasps=[grasp])
        state, result, text = self.send(bad, pickup)
        self.assertEqual((state, result.error_code.val), (GoalStatus.ABORTED, MoveItErrorCodes.INVALID_OBJECT_NAME))
        self.assertIn("ghost", text)
        goal.planning_options.plan_only = True
        state, result, text = self.send(goal, pickup)
        self.assertEqual(result.error_code.val, MoveItErrorCodes.FAILURE, text)
        self.assertIn("plan_only", text)
        goal.planning_options.plan_only = False
        state, result, text = self.send(goal, pickup)
        self.assertEqual((state, result.error_code.val), (GoalStatus.SUCCEEDED, MoveItErrorCodes.SUCCESS), text)
        self.assertEqual(result.grasp.id, "top")
        attached = self.scene_now(PlanningSceneComponents.ROBOT_STATE_ATTACHED_OBJECTS)
        self.assertIn(oid, [a.object.id for a in attached.robot_state.attached_collision_objects])
        goal = PlaceGoal(group_name=self.group, attached_object_name=oid, support_surface_name=spec.get("support", ""))
        where = PlaceLocation(id="there", quality=1.0)
        where.place_pose.header.frame_id = frame
        where.place_pose.pose = pose(*to)
        where.pre_place_approach.direction.header.frame_id = frame
        where.pre_place_approach.direction.vector.z = -1.0
        where.pre_place_approach.desired_distance = 0.12
        where.post_place_retreat.direction.header.frame_id = self.link
        where.post_place_retreat.direction.vector.z = -1.0
        where.post_place_retreat.desired_distance = 0.15
        goal.place_locations = [where]
        state, result, text = self.send(goal, place)
        self.assertEqual((state, result.error_code.val), (GoalStatus.SUCCEEDED, MoveItErrorCodes.SUCCESS), text)
        self.assertEqual(result.place_location.id, "there")
        objects = self.scene_now(PlanningSceneComponents.WORLD_OBJECT_GEOMETRY).world.collision_objects
        placed = {o.id: o for o in objects}[oid].pose.position
        self.assertLess(math.dist((placed.x, placed.y, placed.z), to), 0.01)
        self.assertTrue(
            self.apply_scene(scene=diff([CollisionObject(id=oid, operation=CollisionObject.REMOVE)])).success
        )

    def test_11_the_planning_services_and_the_published_topics(self):
        if not self.full:
            self.skipTest("joint and pose goals only")
        self.assertIn("RRTConnect", self.planners().planner_interfaces[0].planner_ids)
        start = self.turned(pan=-0.2)
        goal = self.joint_goal(self.turned(pan=0.6, lift=0.1)).request
        goal.start_state = self.state_of(start)
        far = self.pose_goal(PoseStamped(header=rospy.Header(frame_id=self.frame), pose=pose(9.0, 0.0, 1.0)))
        goal.goal_constraints = [*far.request.goal_constraints, *goal.goal_constraints]  # any may be reached
        shown_before = len(self.shown)
        durations = {}
        for scaling in (1.0, 0.25):
            goal.max_velocity_scaling_factor = goal.max_acceleration_scaling_factor = scaling
            answer = self.plan(motion_plan_request=goal).motion_plan_response
            self.assertEqual(answer.error_code.val, MoveItErrorCodes.SUCCESS)
            points = answer.trajectory.joint_trajectory.points
            order = [list(answer.trajectory.joint_trajectory.joint_names).index(n) for n in self.names]
            self.assertTrue(np.allclose([points[0].positions[i] for i in order], start, atol=1e-6))  # its start
            self.assertTrue(
                np.allclose([points[-1].positions[i] for i in order], self.turned(pan=0.6, lift=0.1), atol=1e-3)
            )
            durations[scaling] = points[-1].time_from_start.to_sec()
        self.assertGreater(durations[0.25], 2.0 * durations[1.0])  # a quarter of the speed takes far longer
        self.wait_for(lambda: len(self.shown) >= shown_before + 2, "the plans on display_planned_path")
        self.assertEqual(len(self.shown[-1].trajectory[0].joint_trajectory.points), len(points))
        self.assertTrue(self.validity(robot_state=self.state_of(self.home), group_name=self.group).valid)
        blocker = box_object("validity_blocker", self.frame, self.fk_of(self.home).pose, (0.15, 0.15, 0.15))
        self.assertTrue(self.apply_scene(scene=diff([blocker])).success)
        self.wait_for(
            lambda: any("validity_blocker" in [o.id for o in m.world.collision_objects] for m in self.monitored),
            "the object on move_group/monitored_planning_scene",
        )
        answer = self.validity(robot_state=self.state_of(self.home), group_name=self.group)
        self.assertFalse(answer.valid)
        self.assertIn(
            "validity_blocker",
            {c.contact_body_1 for c in answer.contacts} | {c.contact_body_2 for c in answer.contacts},
        )
        gone = CollisionObject(id="validity_blocker", operation=CollisionObject.REMOVE)
        self.assertTrue(self.apply_scene(scene=diff([gone])).success)


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "moveit_client", MoveItClient)
