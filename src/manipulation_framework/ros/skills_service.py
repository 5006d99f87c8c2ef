"""The Skills Manager on ROS: the `~run_skill` action of the planning node, over ROS clients of the
robot (control_msgs actions, controller and configuration managers, a tool service)."""

from __future__ import annotations

import rospy
import yaml

from manipulation_framework.msg import ErrorCodes, RunSkillAction, RunSkillFeedback, RunSkillResult

from ..model.codes import Code
from ..skills.base import SkillStatus
from ..skills.manager import SkillsManager
from .goal_server import ArmGoals, Goal, GoalServer
from .handlers import yaml_mapping


def _data(value):
    """YAML-friendly values (numpy and tuples to lists)."""
    if isinstance(value, dict):
        return {str(k): _data(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_data(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def _result(code: Code, message: str, status: str = "failed") -> RunSkillResult:
    return RunSkillResult(
        code=ErrorCodes(int(code)), message=message, status="preempted" if code is Code.PREEMPTED else status
    )


class SkillsService:
    """`~run_skill` (RunSkill): one skill per goal, one terminal state per goal; a cancel stops it. Its
    goals run one at a time with the arm's other goals (`goal_server`)."""

    def __init__(self, manager: SkillsManager, arm: ArmGoals, name: str = "~run_skill") -> None:
        self.manager = manager
        self.server = GoalServer(
            name,
            RunSkillAction,
            self.execute,
            arm,
            _result,
            lambda text: RunSkillFeedback(skill="", state=text),
        )

    def execute(self, goal: Goal) -> None:
        """Runs the goal's skill; succeeded, preempted or aborted with the outcome in the result."""
        msg = goal.msg
        goal.feedback(RunSkillFeedback(skill=msg.skill, state="running"), msg.skill)
        params = yaml_mapping(msg.parameters)
        if params is None:
            message = f"run_skill: parameters must be a YAML mapping, got {msg.parameters[:80]!r}"
            goal.finish("failed", _result(Code.INVALID_REQUEST, message), message)
            return
        outcome = self.manager.run(msg.skill, params, goal.cancel)
        result = RunSkillResult()
        result.code = ErrorCodes(int(outcome.code))
        result.message = outcome.message
        result.status = outcome.status.value
        result.planned_duration = outcome.planned_duration
        result.actual_duration = outcome.actual_duration
        result.planning_time = outcome.planning_time
        result.configuration = outcome.configuration
        result.data = yaml.safe_dump(_data(dict(outcome.data)), default_flow_style=True).strip()
        goal.finish(outcome.status.value, result, outcome.message)
        if not outcome and outcome.status is not SkillStatus.PREEMPTED:
            rospy.logwarn("run_skill %s: %s", msg.skill, outcome.message)
