"""The execution protocols (`execution/interfaces.py`) as ROS clients: control_msgs action clients,
the controller and configuration managers' services, a tool service and /joint_states."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Mapping, Sequence

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from control_msgs.msg import (
    FollowJointTrajectoryAction,
    FollowJointTrajectoryGoal,
    GripperCommandAction,
    GripperCommandGoal,
)

from manipulation_framework.srv import ToolCommand

from ..execution.interfaces import GoalResult, GoalState, RobotInterfaces, ToolReply
from ..model.errors import ControlError, UnknownControllerError
from ..planning.result import Trajectory
from .controller_clients import ConfigurationClient, ControllerManagerClient
from .conversions import trajectory_msg

_STATES = {
    GoalStatus.SUCCEEDED: GoalState.SUCCEEDED,
    GoalStatus.ABORTED: GoalState.ABORTED,
    GoalStatus.PREEMPTED: GoalState.PREEMPTED,
    GoalStatus.RECALLED: GoalState.PREEMPTED,
    GoalStatus.REJECTED: GoalState.REJECTED,
    GoalStatus.LOST: GoalState.LOST,
}


class ActionGoalHandle:
    """A GoalHandle over one goal of an actionlib ActionClient (each goal tracked by its own handle, so
    late transitions of an earlier goal are never taken for this one's)."""

    def __init__(self, client: actionlib.ActionClient, goal, result_fields: Sequence[str]) -> None:
        self._fields = result_fields
        self._done = threading.Event()
        self._state = None
        self._result = None
        self._text = ""
        self.done_at: float | None = None
        self.sent_at = time.monotonic()
        self._handle = client.send_goal(goal, transition_cb=self._on_transition)

    def _on_transition(self, handle) -> None:
        if self._done.is_set() or handle.get_comm_state() != actionlib.CommState.DONE:
            return
        self._state, self._result = handle.get_goal_status(), handle.get_result()
        self._text = handle.get_goal_status_text()
        self.done_at = time.monotonic()
        self._done.set()

    def wait(self, timeout: float) -> bool:
        return self._done.wait(timeout)

    def cancel(self) -> None:
        self._handle.cancel()

    def result(self) -> GoalResult:
        if not self._done.is_set():
            return GoalResult(GoalState.PENDING)
        state = _STATES.get(self._state, GoalState.ABORTED)
        r = self._result
        code = int(getattr(r, "error_code", 0) or 0)
        message = str(getattr(r, "error_string", "") or self._text or "")
        values = {f: getattr(r, f) for f in self._fields if r is not None and hasattr(r, f)}
        return GoalResult(state, code, message, values)


class _ActionClients:
    """ActionClients by controller name, each made once."""

    def __init__(self, action: str, spec, wait: float, names: Mapping[str, str] | None = None) -> None:
        self.action, self.spec, self.wait = action, spec, wait
        self.names = dict(names or {})  # controller -> its action's name, where not /<controller>/<action>
        self._clients: dict[str, actionlib.ActionClient] = {}
        self._lock = threading.Lock()

    def name(self, controller: str) -> str:
        """The action's name of `controller`."""
        return self.names.get(controller) or f"/{controller}/{self.action}"

    def _client(self, controller: str) -> actionlib.ActionClient:
        with self._lock:
            if controller not in self._clients:
                self._clients[controller] = actionlib.ActionClient(self.name(controller), self.spec)
            return self._clients[controller]

    def get(self, controller: str) -> actionlib.ActionClient:
        """The client of `controller`, its server connected (UnknownControllerError after `wait` s)."""
        client = self._client(controller)
        if not client.wait_for_server(rospy.Duration(self.wait)):
            raise UnknownControllerError(f"no action server {self.name(controller)} within {self.wait:g} s")
        return client

    def reachable(self, controller: str) -> bool:
        """Does the controller's action server answer now?"""
        return self._client(controller).wait_for_server(rospy.Duration(0.05))


class RosTrajectoryExecutor:
    """TrajectoryExecutor over control_msgs/FollowJointTrajectory and the controller manager."""

    def __init__(self, controllers: ControllerManagerClient, wait: float = 5.0) -> None:
        self.manager = controllers
        self._clients = _ActionClients("follow_joint_trajectory", FollowJointTrajectoryAction, wait)

    def controllers(self) -> list[str]:
        return [c.name for c in self.manager.list() if c.type.endswith("TrajectoryController")]

    def joints(self, controller: str) -> list[str] | None:
        info = next((c for c in self.manager.list() if c.name == controller), None)
        return list(info.resources) if info is not None and info.resources else None

    def send(self, controller: str, trajectory: Trajectory) -> ActionGoalHandle:
        client = self._clients.get(controller)
        goal = FollowJointTrajectoryGoal(trajectory=trajectory_msg(trajectory))
        return ActionGoalHandle(client, goal, ("error_code", "error_string"))

    def reachable(self, controller: str) -> bool:
        return self._clients.reachable(controller)

    def action_name(self, controller: str) -> str:
        """The FollowJointTrajectory action of `controller`."""
        return self._clients.name(controller)


class DeclaredTrajectoryExecutor(RosTrajectoryExecutor):
    """TrajectoryExecutor over the FollowJointTrajectory controllers a MoveIt controllers file declares
    (MoveIt's simple controller manager: their joints and actions as declared, no controller manager)."""

    def __init__(self, declared: Mapping[str, tuple[str, Sequence[str]]], wait: float = 5.0) -> None:
        self.declared = {name: (action, list(joints)) for name, (action, joints) in declared.items()}
        names = {name: "/" + action.lstrip("/") for name, (action, _) in self.declared.items()}
        self._clients = _ActionClients("follow_joint_trajectory", FollowJointTrajectoryAction, wait, names)

    def controllers(self) -> list[str]:
        return list(self.declared)

    def joints(self, controller: str) -> list[str] | None:
        entry = self.declared.get(controller)
        return list(entry[1]) if entry is not None else None


class RosGripperDriver:
    """GripperDriver over control_msgs/GripperCommand."""

    def __init__(self, controllers: ControllerManagerClient, wait: float = 5.0) -> None:
        self.manager = controllers
        self._clients = _ActionClients("gripper_cmd", GripperCommandAction, wait)

    def grippers(self) -> list[str]:
        return [c.name for c in self.manager.list() if c.type.endswith("GripperActionController")]

    def command(self, gripper: str, position: float, max_effort: float) -> ActionGoalHandle:
        goal = GripperCommandGoal()
        goal.command.position, goal.command.max_effort = float(position), float(max_effort)
        return ActionGoalHandle(self._clients.get(gripper), goal, ("position", "effort", "stalled", "reached_goal"))

    def joints(self, gripper: str) -> list[str] | None:
        info = next((c for c in self.manager.list() if c.name == gripper), None)
        return list(info.resources) if info is not None and info.resources else None

    def reachable(self, gripper: str) -> bool:
        return self._clients.reachable(gripper)


class RosToolDriver:
    """ToolDriver over a ToolCommand service ('' : the robot has no tool service; every id is unknown)."""

    def __init__(self, service: str = "/sim_cell/tool_command") -> None:
        self.service = service
        self._call = rospy.ServiceProxy(service, ToolCommand) if service else None

    def command(
        self, tool_id: str, action: str, property_id: str = "", torque: float = math.nan, rpm: float = math.nan
    ) -> ToolReply:
        if self._call is None:
            return ToolReply(-1, f"unknown tool {tool_id!r}: this robot has no tool service")
        try:
            answer = self._call(tool_id=tool_id, action=action, property_id=property_id, torque=torque, rpm=rpm)
        except (rospy.ServiceException, rospy.ROSException) as exc:
            raise ControlError(f"the tool service {self.service} did not answer: {exc}") from None
        return ToolReply(answer.code, answer.message, answer.running)

    def reachable(self) -> bool:
        if self._call is None:
            return True
        try:
            self._call.wait_for_service(timeout=0.05)
        except rospy.ROSException:
            return False
        return True


class RosConfigurationSwitcher:
    """ConfigurationSwitcher over configuration_msgs services."""

    def __init__(self, client: ConfigurationClient) -> None:
        self.client = client

    def configurations(self) -> list[str]:
        return self.client.configurations()

    def active(self) -> str | None:
        return self.client.active()

    def start(self, name: str, strictness: int) -> tuple[bool, str]:
        return self.client.start(name, strictness)


def ros_robot(joint_states, params: dict) -> RobotInterfaces:
    """The robot's interfaces as ROS clients (namespaces from `params`, the node's `robot_interfaces`:
    controller_manager, configuration_manager, tool_service ('' : none), action_timeout)."""
    wait = float(params.get("action_timeout", 5.0))
    controllers = ControllerManagerClient(params.get("controller_manager", "/controller_manager"), wait)
    configurations = ConfigurationClient(params.get("configuration_manager", "/configuration_manager"), wait)
    return RobotInterfaces(
        RosTrajectoryExecutor(controllers, wait),
        RosGripperDriver(controllers, wait),
        RosToolDriver(params.get("tool_service", "/sim_cell/tool_command")),
        RosConfigurationSwitcher(configurations),
        joint_states,
    )
