"""The second paper's action server on ROS: `~<group>/plan_and_move` (PlanAndMove) runs the
pipeline of `~pipeline_file`; `~reload_pipeline` (Trigger) re-reads it while the server runs."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import rospy
import yaml
from sensor_msgs.msg import PointCloud2
from std_srvs.srv import Trigger, TriggerResponse

from manipulation_framework.msg import ErrorCodes, PlanAndMoveAction, PlanAndMoveFeedback, PlanAndMoveResult

from ..model.codes import Code, code_for
from ..model.errors import ManipulationError, PointCloudTimeoutError
from ..model.point_cloud import PointCloud
from ..pipeline.heuristic import PipelineEnv
from ..pipeline.movers import direct_mover, skills_mover
from ..pipeline.moves import MoveSpec
from ..pipeline.runner import MotionPipeline, MoveRequest, PipelineResult
from .controller_clients import ControllerManagerClient
from .conversions import trajectory_msg
from .execution_clients import RosTrajectoryExecutor
from .goal_server import ArmGoals, Goal, GoalServer
from .point_cloud import cloud_points


class RosCloudSource:
    """Point clouds from topics: subscribed on first use; `wait` returns the first cloud that
    arrives after it is called (not an old one)."""

    def __init__(self) -> None:
        self._subscribers: dict[str, rospy.Subscriber] = {}
        self._latest: dict[str, tuple[int, PointCloud2]] = {}
        self._arrived = threading.Condition()

    def _on_cloud(self, msg: PointCloud2, topic: str) -> None:
        with self._arrived:
            count = self._latest.get(topic, (0, None))[0] + 1
            self._latest[topic] = (count, msg)
            self._arrived.notify_all()

    def wait(self, topic: str, timeout: float) -> PointCloud:
        """The next cloud on `topic`; PointCloudTimeoutError after `timeout` s."""
        topic = rospy.resolve_name(topic)
        if topic not in self._subscribers:
            self._subscribers[topic] = rospy.Subscriber(
                topic, PointCloud2, self._on_cloud, callback_args=topic, queue_size=1, buff_size=2**24
            )
        with self._arrived:
            seen = self._latest.get(topic, (0, None))[0]
            if not self._arrived.wait_for(lambda: self._latest.get(topic, (0, None))[0] > seen, timeout):
                raise PointCloudTimeoutError(
                    f"no point cloud on {topic!r} within {timeout:g} s (is a sensor publishing? rostopic info {topic})"
                )
            msg = self._latest[topic][1]
        return PointCloud(cloud_points(msg), msg.header.frame_id.lstrip("/"), msg.header.stamp.to_sec())


class PipelineService:
    """plan_and_move for one move group over the planning server's shared scene."""

    def __init__(
        self,
        service,
        group: str,
        path: Path,
        controller: str = "",
        arm: ArmGoals | None = None,
        joint_states_timeout: float = 5.0,
    ) -> None:
        self.path = path
        self.joint_states, self.joint_states_timeout = service.joint_states, joint_states_timeout
        self.pipeline = MotionPipeline.from_file(path)
        self.env = PipelineEnv(
            service.scene,
            service.manager.context(group),
            service.frames,
            RosCloudSource(),
            self._mover(service, controller),
            lambda name, value: rospy.set_param(name, value),
        )
        self.server = GoalServer(
            f"~{group}/plan_and_move",
            PlanAndMoveAction,
            self.execute,
            arm or ArmGoals(group),
            lambda code, message: self._result_msg(PipelineResult(code, message)),
            lambda text: PlanAndMoveFeedback(heuristic=text),
        )
        self.reload_service = rospy.Service("~reload_pipeline", Trigger, self.reload)

    @staticmethod
    def _mover(service, controller: str):
        """Through the Skills Manager when the server has one, else straight to `controller`."""
        if service.skills is not None:
            return skills_mover(service.skills.manager)
        if not controller:
            return None
        executor = RosTrajectoryExecutor(ControllerManagerClient("/controller_manager", 5.0), 5.0)
        return direct_mover(executor, service.joint_states, controller)

    def reload(self, _req) -> TriggerResponse:
        """Re-reads the pipeline file (the `~pipeline_file` parameter, which may name a new one)."""
        path = Path(rospy.get_param("~pipeline_file", str(self.path))).expanduser()
        try:
            config = self.pipeline.reload(path)
        except ManipulationError as exc:
            code = code_for(exc)
            message = f"refused ({code.name} {int(code)}), the previous pipeline keeps serving: {exc}"
            rospy.logwarn("reload_pipeline %s", message)
            return TriggerResponse(False, message)
        self.path = path
        steps = ", ".join(s.name for s in config.steps)
        return TriggerResponse(True, f"pipeline from {path}: {steps}; moves {sorted(config.moves)}")

    def execute(self, handle: Goal) -> None:
        """One goal, one terminal state; a cancel stops the run and the arm."""
        goal = handle.msg
        request = MoveRequest(
            mode=goal.mode or "NPC",
            move=goal.move_name,
            target=self._target(goal),
            execute=goal.execute,
            planner_id=goal.planner_id,
        )
        names = self.env.planning.group.joint_names
        deadline = time.monotonic() + self.joint_states_timeout
        while self.joint_states.positions(names) is None and time.monotonic() < deadline and not rospy.is_shutdown():
            time.sleep(0.05)  # a plan starts where the robot is: never from the model's defaults
        if self.joint_states.positions(names) is None:
            message = f"no /joint_states for {names} within {self.joint_states_timeout:g} s: the start is unknown"
            result = PipelineResult(Code.START_STATE_INVALID, message)
            handle.finish("failed", self._result_msg(result), message)
            return
        result = self.pipeline.run(
            request,
            self.env,
            lambda name: handle.feedback(PlanAndMoveFeedback(heuristic=name), name),
            handle.cancel,
        )
        handle.finish(_status(result), self._result_msg(result), result.message)

    @staticmethod
    def _target(goal) -> MoveSpec | None:
        if goal.move_name:
            return None
        p, q = goal.target.pose.position, goal.target.pose.orientation
        values = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
        if not goal.target.header.frame_id and not any(values):
            return None  # neither given: the runner says so
        return MoveSpec(goal.target.header.frame_id.lstrip("/"), goal.tool_frame.lstrip("/"), values)

    def _result_msg(self, result: PipelineResult) -> PlanAndMoveResult:
        msg = PlanAndMoveResult(code=ErrorCodes(int(result.code)), message=result.message, executed=result.executed)
        if result.trajectory is not None:
            msg.trajectory = trajectory_msg(result.trajectory)
        msg.heuristics = [t.name for t in result.timings]
        msg.durations = [t.seconds for t in result.timings]
        msg.skipped = [t.skipped for t in result.timings]
        msg.notes = yaml.safe_dump({k: _plain(v) for k, v in result.notes.items()}, default_flow_style=True).strip()
        return msg


def _status(result: PipelineResult) -> str:
    if result:
        return "succeeded"
    return "preempted" if result.code == Code.PREEMPTED else "failed"


def _plain(value):
    return value.tolist() if isinstance(value, np.ndarray) else value
