"""Node `sim_cell`: the simulated cell behind the interfaces a real robot driver offers.

- `/joint_states` (sensor_msgs/JointState) while its joint_state_controller runs;
- `/controller_manager/{load,unload,switch,list}_controller(s)`, `list_controller_types`
  (controller_manager_msgs, ros_control semantics);
- `/<controller>/follow_joint_trajectory` (control_msgs/FollowJointTrajectory) per trajectory
  controller, `/<controller>/gripper_cmd` (control_msgs/GripperCommand) per gripper controller;
- `~tool_command` (ToolCommand), `~set_fault` (SetFault, for tests), `~world` (MarkerArray of the
  simulated world, the ground truth, held objects in orange), `~get_world` (GetSimWorld: the same as
  data, for tests), `~reset_world` (Trigger).

Parameters (private): `cell`, `move_groups` (the cell YAML), `sim` (config/cells/*/sim.yaml), `sim_file`.
"""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

import actionlib
import numpy as np
import rospy
import tf2_ros
from control_msgs.msg import (
    FollowJointTrajectoryAction,
    FollowJointTrajectoryFeedback,
    FollowJointTrajectoryResult,
    GripperCommandAction,
    GripperCommandFeedback,
    GripperCommandResult,
)
from controller_manager_msgs.msg import ControllerState, HardwareInterfaceResources
from controller_manager_msgs.srv import (
    ListControllers,
    ListControllersResponse,
    ListControllerTypes,
    ListControllerTypesResponse,
    LoadController,
    LoadControllerResponse,
    SwitchController,
    SwitchControllerResponse,
    UnloadController,
    UnloadControllerResponse,
)
from sensor_msgs.msg import JointState, PointCloud2
from std_srvs.srv import Trigger, TriggerResponse
from visualization_msgs.msg import Marker, MarkerArray

from manipulation_framework.srv import (
    GetSimWorld,
    GetSimWorldResponse,
    SetFault,
    SetFaultResponse,
    ToolCommand,
    ToolCommandResponse,
)

from ..model.errors import ConfigError, ManipulationError
from ..model.shapes import Box, Cylinder
from ..model.yaml_file import load_yaml
from ..robot.config import build_robot
from ..runtime.memory import return_large_blocks
from ..sim.cell import SimCell, SimConfig
from ..sim.controllers import (
    Execution,
    GoalStatus,
    GripperActionController,
    JointStateController,
    JointTrajectoryController,
)
from ..sim.trajectory import TrajectoryGoal, TrajectoryPoint
from .conversions import pose_msg_from_matrix, transform_stamped
from .handlers import guarded
from .logging_bridge import forward_core_logging
from .moveit_params import moveit_robot, sim_section
from .point_cloud import cloud_msg

#: Hz at which goals' feedback is published and their ends are reported
MONITOR_RATE = 50.0


def trajectory_goal(goal, cell: SimCell) -> TrajectoryGoal:
    """A control_msgs/FollowJointTrajectoryGoal in the simulation's terms (its stamp on the sim's clock)."""
    msg = goal.trajectory
    points = tuple(
        TrajectoryPoint(
            np.array(p.positions, dtype=float),
            np.array(p.velocities, dtype=float) if len(p.velocities) else None,
            np.array(p.accelerations, dtype=float) if len(p.accelerations) else None,
            p.time_from_start.to_sec(),
        )
        for p in msg.points
    )
    stamp = msg.header.stamp
    start = None if stamp.is_zero() else cell.clock() + (stamp - rospy.Time.now()).to_sec()
    return TrajectoryGoal(
        tuple(msg.joint_names),
        points,
        start,
        {t.name: t.position for t in goal.path_tolerance},
        {t.name: t.position for t in goal.goal_tolerance},
        goal.goal_time_tolerance.to_sec() or None,
    )


class SimCellNode:
    """The ROS side of a SimCell: services, action servers, topics."""

    def __init__(self, cell: SimCell) -> None:
        self.cell = cell
        self._active: list[tuple[object, Execution, str]] = []  # (goal handle, execution, kind)
        self._shown_held: str | None = None  # the held object the last published markers show
        self._lock = threading.Lock()
        self.joint_states = rospy.Publisher("/joint_states", JointState, queue_size=10)
        self.world = rospy.Publisher("~world", MarkerArray, queue_size=1, latch=True)
        cm = "/controller_manager/"
        services = [
            (cm + "load_controller", LoadController, self.load),
            (cm + "unload_controller", UnloadController, self.unload),
            (cm + "switch_controller", SwitchController, self.switch),
            (cm + "list_controllers", ListControllers, self.list_controllers),
            (cm + "list_controller_types", ListControllerTypes, self.list_types),
            ("~tool_command", ToolCommand, self.tool_command),
            ("~set_fault", SetFault, self.set_fault),
            ("~reset_world", Trigger, self.reset_world),
            ("~get_world", GetSimWorld, self.get_world),
        ]
        self._services = [rospy.Service(n, k, guarded(n, h, k._response_class)) for n, k, h in services]
        self._servers = []
        for name, params in cell.config.controllers.items():
            kind = params.get("type", "")
            if kind.endswith("TrajectoryController"):
                action, spec = f"/{name}/follow_joint_trajectory", FollowJointTrajectoryAction
            elif kind.endswith("GripperActionController"):
                action, spec = f"/{name}/gripper_cmd", GripperCommandAction
            else:
                continue
            server = actionlib.ActionServer(
                action, spec, lambda gh, n=name: self._on_goal(n, gh), lambda gh: self._on_cancel(gh), auto_start=False
            )
            server.start()
            self._servers.append(server)
        self._threads = [
            threading.Thread(target=self._monitor, name="sim_goals", daemon=True),
            threading.Thread(target=self._publish, name="sim_joint_states", daemon=True),
        ]
        if cell.camera is not None:
            camera = cell.camera.config
            self.cloud = rospy.Publisher(camera.topic, PointCloud2, queue_size=1)
            self._static_tf = tf2_ros.StaticTransformBroadcaster()
            self._static_tf.sendTransform(transform_stamped(camera.pose, camera.parent_frame, camera.frame))
            self._threads.append(threading.Thread(target=self._publish_clouds, name="sim_camera", daemon=True))
        for thread in self._threads:
            thread.start()
        self.publish_world()

    # ---- controller manager ---------------------------------------------------------------
    def load(self, req) -> LoadControllerResponse:
        ok, message = self.cell.controllers.load(req.name)
        (rospy.loginfo if ok else rospy.logwarn)("load_controller: %s", message)
        return LoadControllerResponse(ok)

    def unload(self, req) -> UnloadControllerResponse:
        ok, message = self.cell.controllers.unload(req.name)
        (rospy.loginfo if ok else rospy.logwarn)("unload_controller: %s", message)
        return UnloadControllerResponse(ok)

    def switch(self, req) -> SwitchControllerResponse:
        ok, message = self.cell.controllers.switch(req.start_controllers, req.stop_controllers, req.strictness)
        (rospy.loginfo if ok else rospy.logwarn)("switch_controller: %s", message)
        return SwitchControllerResponse(ok)

    def list_controllers(self, req) -> ListControllersResponse:
        states = []
        for c in self.cell.controllers.list():
            claimed = [HardwareInterfaceResources(c.hardware_interface, list(c.resources))] if c.resources else []
            states.append(ControllerState(name=c.name, state=c.state, type=c.type, claimed_resources=claimed))
        return ListControllersResponse(states)

    def list_types(self, req) -> ListControllerTypesResponse:
        types = self.cell.controllers.types()
        return ListControllerTypesResponse(types, ["controller_interface::ControllerBase"] * len(types))

    # ---- tools and faults ----------------------------------------------------------------------
    def tool_command(self, req) -> ToolCommandResponse:
        answer = self.cell.tools.command(req.tool_id, req.action, req.property_id, req.torque, req.rpm)
        (rospy.loginfo if answer.code == 0 else rospy.logwarn)("tool_command: %s", answer.message)
        return ToolCommandResponse(answer.code, answer.message, answer.running)

    def set_fault(self, req) -> SetFaultResponse:
        try:
            self.cell.faults.set(req.target, req.kind, req.value)
        except ConfigError as exc:
            return SetFaultResponse(False, str(exc))
        rospy.logwarn("fault injected: %s %s %g", req.target, req.kind, req.value)
        return SetFaultResponse(True, f"{req.kind} on {req.target!r}")

    def reset_world(self, req) -> TriggerResponse:
        """Every simulated object back where it started (an operator refilling the cell)."""
        self.cell.world.reset()
        self.publish_world()
        rospy.loginfo("simulated world reset: %d objects where they started", len(self.cell.world.objects()))
        return TriggerResponse(True, f"{len(self.cell.world.objects())} objects where they started")

    def get_world(self, req) -> GetSimWorldResponse:
        """The simulated world as it is (the ground truth tests compare the world model with)."""
        objects = self.cell.world.objects()
        grippers = list(self.cell.config.grippers)
        holding = [getattr(self.cell.world.held(g), "name", "") for g in grippers]
        first = grippers[0] if grippers else None
        response = GetSimWorldResponse(
            frame_id=self.cell.world.frame,
            names=[o.name for o in objects],
            poses=[pose_msg_from_matrix(o.pose) for o in objects],
            held=holding[0] if holding else "",
            opening=self.cell.gripper_opening(first),
            grippers=grippers,
            holding=holding,
            arms_closest=float("nan"),
        )
        arms = self.cell.arms_clearance(settle=2.0)  # the cycles recorded so far, checked
        if arms is not None:
            response.arms_ticks, response.arms_contacts = arms.ticks, arms.contacts
            response.arms_closest, response.arms_closest_links = arms.closest, list(arms.links)
        return response

    # ---- action servers ---------------------------------------------------------------------
    def _on_goal(self, name: str, gh) -> None:
        controller = self.cell.controllers.controller(name)
        goal = gh.get_goal()
        trajectory = hasattr(goal, "trajectory")  # else a GripperCommand
        if controller is None:
            text = f"controller {name!r} is not loaded"
            gh.set_rejected(self._result(trajectory, -1, text), text)
            return
        try:
            if trajectory:
                execution = controller.submit(trajectory_goal(goal, self.cell), self.cell.clock())
            else:
                execution = controller.submit(goal.command.position, goal.command.max_effort, self.cell.clock())
        except (ManipulationError, AttributeError) as exc:
            text = f"controller {name!r} cannot take this goal: {exc}"
            gh.set_rejected(self._result(trajectory, -1, text), text)
            return
        if execution.status is GoalStatus.REJECTED:
            gh.set_rejected(self._result(trajectory, execution.error_code, execution.message), execution.message)
            rospy.logwarn("%s", execution.message)
            return
        gh.set_accepted()
        with self._lock:
            self._active.append((gh, execution, "trajectory" if trajectory else "gripper"))

    def _on_cancel(self, gh) -> None:
        with self._lock:
            for handle, execution, _ in self._active:
                if handle == gh:
                    execution.cancel()

    @staticmethod
    def _result(trajectory: bool, code: int, text: str, values: dict | None = None):
        if trajectory:
            return FollowJointTrajectoryResult(error_code=code, error_string=text)
        v = values or {}
        return GripperCommandResult(
            position=float(v.get("position", 0.0)),
            effort=float(v.get("effort", 0.0)),
            stalled=bool(v.get("stalled", False)),
            reached_goal=bool(v.get("reached_goal", False)),
        )

    def _monitor(self) -> None:
        """Feedback of running goals, and each goal's one terminal state when its execution ends."""
        while not rospy.is_shutdown():
            with self._lock:
                active = list(self._active)
            for gh, execution, kind in active:
                trajectory = kind == "trajectory"
                if execution.done.is_set():
                    result = self._result(trajectory, execution.error_code, execution.message, execution.result)
                    if execution.status is GoalStatus.SUCCEEDED:
                        gh.set_succeeded(result, execution.message)
                    elif execution.status is GoalStatus.PREEMPTED:
                        gh.set_canceled(result, execution.message)
                    else:
                        gh.set_aborted(result, execution.message)
                    with self._lock:
                        self._active = [a for a in self._active if a[0] != gh]
                elif execution.feedback:
                    gh.publish_feedback(self._feedback(trajectory, execution))
            held = self.cell.world.held()
            if held is not None or self._shown_held is not None:  # moving with the gripper, or just let go
                self.publish_world()
                self._shown_held = held.name if held is not None else None
            time.sleep(1.0 / MONITOR_RATE)

    def _feedback(self, trajectory: bool, execution: Execution):
        fb = execution.feedback
        if not trajectory:
            return GripperCommandFeedback(position=float(fb.get("position", 0.0)), effort=float(fb.get("effort", 0.0)))
        msg = FollowJointTrajectoryFeedback()
        msg.header.stamp = rospy.Time.now()
        msg.desired.positions = list(map(float, fb["desired"]))
        msg.actual.positions = list(map(float, fb["actual"]))
        msg.error.positions = list(map(float, fb["error"]))
        return msg

    # ---- topics -----------------------------------------------------------------------------
    def _publish(self) -> None:
        """/joint_states at the joint state controller's rate, while one runs."""
        while not rospy.is_shutdown():
            publisher = next(
                (
                    self.cell.controllers.controller(c.name)
                    for c in self.cell.controllers.list()
                    if c.state == "running" and c.type == JointStateController.type_name
                ),
                None,
            )
            rate = publisher.publish_rate if publisher is not None else 10.0
            if publisher is not None:
                names, q, v = self.cell.joint_state()
                msg = JointState(name=names, position=q.tolist(), velocity=v.tolist(), effort=[0.0] * len(names))
                msg.header.stamp = rospy.Time.now()
                try:
                    self.joint_states.publish(msg)
                except rospy.ROSException:  # shutting down
                    return
            time.sleep(1.0 / rate)

    def _publish_clouds(self) -> None:
        """The depth camera's cloud of the simulated world at its rate."""
        camera = self.cell.camera
        while not rospy.is_shutdown():
            started = time.monotonic()
            cloud = camera.capture()
            try:
                self.cloud.publish(cloud_msg(cloud.points, cloud.frame, rospy.Time.now()))
            except rospy.ROSException:  # shutting down
                return
            time.sleep(max(0.0, 1.0 / camera.config.rate - (time.monotonic() - started)))

    def publish_world(self) -> None:
        """The simulated world as markers (namespace sim_world), held objects where they are now."""
        markers = MarkerArray()
        for i, obj in enumerate(self.cell.world.objects()):
            m = Marker(ns="sim_world", id=i, action=Marker.ADD)
            m.header.frame_id = self.cell.world.frame
            m.pose = pose_msg_from_matrix(obj.pose)
            if isinstance(obj.shape, Box):
                m.type = Marker.CUBE
                m.scale.x, m.scale.y, m.scale.z = obj.shape.size
            elif isinstance(obj.shape, Cylinder):
                m.type = Marker.CYLINDER
                m.scale.x = m.scale.y = 2 * obj.shape.radius
                m.scale.z = obj.shape.length
            else:
                m.type = Marker.SPHERE
                m.scale.x = m.scale.y = m.scale.z = 2 * obj.shape.radius
            m.color.r, m.color.g, m.color.b, m.color.a = (0.9, 0.6, 0.1, 0.9) if obj.held else (0.2, 0.7, 0.3, 0.8)
            markers.markers.append(m)
        self.world.publish(markers)


def main() -> int:
    """Run the simulated cell until shutdown; exit 1 on an invalid configuration."""
    rospy.init_node("sim_cell")
    return_large_blocks()  # a long-running process: checker arrays go back to the system
    forward_core_logging()
    try:
        moveit = moveit_robot("~")  # a MoveIt config package's robot and controllers instead of a cell YAML
        if moveit is not None:
            robot = moveit[0]
        else:
            data = {key: rospy.get_param("~" + key, None) for key in ("cell", "move_groups")}
            cell_file = rospy.get_param("~cell_file", "")
            robot = build_robot(data, Path(cell_file).parent if cell_file else None, f"rosparam {rospy.get_name()}")
        sim_file = rospy.get_param("~sim_file", "")
        base = Path(sim_file).parent if sim_file else None
        sim = rospy.get_param("~sim", None) or (sim_section(moveit[1], robot) if moveit is not None else {})
        world_model_file = rospy.get_param("~world_model_file", "")
        if world_model_file:  # the world model's file (the mission's) gives the simulated objects
            sim = dict(sim, world_model=str(Path(world_model_file).expanduser().resolve()))
        if sim_file:  # read strictly too: its errors name their line and column
            document = load_yaml(sim_file, "sim file")
            config = document.parse(lambda: SimConfig.from_dict(sim, "sim", base))
        else:
            config = SimConfig.from_dict(sim, f"{rospy.get_name()}/sim", base)
        cell = SimCell(robot, config)
    except ManipulationError as exc:
        rospy.logfatal("sim_cell: invalid configuration: %s", exc)
        return 1
    SimCellNode(cell)
    cell.start()
    controllers = [c.name for c in cell.controllers.list() if c.state == "running"]
    trajectory = [
        n
        for n, c in ((c.name, cell.controllers.controller(c.name)) for c in cell.controllers.list())
        if isinstance(c, JointTrajectoryController | GripperActionController)
    ]
    rospy.loginfo(
        "sim_cell ready: %d joints at %g Hz, running %s, action servers for %s, %d world objects, tools %s",
        len(cell.hardware.names),
        config.rate,
        controllers,
        trajectory,
        len(cell.world.objects()),
        sorted(cell.tools.tools),
    )
    rospy.spin()
    cell.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
