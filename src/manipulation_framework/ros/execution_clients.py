"""The execution protocols (`execution/interfaces.py`) as ROS clients: control_msgs action clients,
the controller and configuration managers' services, a tool service and /joint_states."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence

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

from ..execution.interfaces import GoalResult, GoalState, ToolReply
from ..model.errors import UnknownControllerError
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
    """A GoalHandle over a SimpleActionClient's one goal."""

    def __init__(self, client: actionlib.SimpleActionClient, goal, result_fields: Sequence[str]) -> None:
        self._client = client
        self._fields = result_fields
        self._done = threading.Event()
        self._state = None
        self._result = None
        self.done_at: float | None = None
        client.send_goal(goal, done_cb=self._on_done)
        self.sent_at = time.monotonic()

    def _on_done(self, state, result) -> None:
        self._state, self._result = state, result
        self.done_at = time.monotonic()
        self._done.set()

    def wait(self, timeout: float) -> bool:
        return self._done.wait(timeout)

    def cancel(self) -> None:
        self._client.cancel_goal()

    def result(self) -> GoalResult:
        if not self._done.is_set():
            return GoalResult(GoalState.PENDING)
        state = _STATES.get(self._state, GoalState.ABORTED)
        r = self._result
        text = self._client.get_goal_status_text()
        code = int(getattr(r, "error_code", 0) or 0)
        message = str(getattr(r, "error_string", "") or text or "")
        values = {f: getattr(r, f) for f in self._fields if r is not None and hasattr(r, f)}
        return GoalResult(state, code, message, values)


class _ActionClients:
    """SimpleActionClients by controller name, each made and connected once."""

    def __init__(self, action: str, spec, wait: float) -> None:
        self.action, self.spec, self.wait = action, spec, wait
        self._clients: dict[str, actionlib.SimpleActionClient] = {}
        self._lock = threading.Lock()

    def get(self, controller: str) -> actionlib.SimpleActionClient:
        with self._lock:
            client = self._clients.get(controller)
            if client is None:
                client = actionlib.SimpleActionClient(f"/{controller}/{self.action}", self.spec)
                if not client.wait_for_server(rospy.Duration(self.wait)):
                    raise UnknownControllerError(f"no action server /{controller}/{self.action} within {self.wait:g} s")
                self._clients[controller] = client
            return client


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


class RosToolDriver:
    """ToolDriver over a ToolCommand service."""

    def __init__(self, service: str = "/sim_cell/tool_command") -> None:
        self._call = rospy.ServiceProxy(service, ToolCommand)

    def command(
        self, tool_id: str, action: str, property_id: str = "", torque: float = math.nan, rpm: float = math.nan
    ) -> ToolReply:
        answer = self._call(tool_id=tool_id, action=action, property_id=property_id, torque=torque, rpm=rpm)
        return ToolReply(answer.code, answer.message, answer.running)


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
