"""The Skills Manager on ROS: the `~run_skill` action of the planning node, over ROS clients of the
robot (control_msgs actions, controller and configuration managers, a tool service)."""

from __future__ import annotations

import actionlib
import rospy
import yaml

from manipulation_framework.msg import ErrorCodes, RunSkillAction, RunSkillFeedback, RunSkillResult

from ..locations.manager import LocationsManager
from ..model.codes import Code
from ..skills.base import SkillStatus
from ..skills.context import SkillContext, SkillsConfig
from ..skills.manager import SkillsManager
from .controller_clients import ConfigurationClient, ControllerManagerClient
from .execution_clients import RosConfigurationSwitcher, RosGripperDriver, RosToolDriver, RosTrajectoryExecutor
from .handlers import cancel_on_preempt, finish, yaml_mapping


def skills_manager(config: SkillsConfig, locations: LocationsManager, joint_states, params: dict) -> SkillsManager:
    """A Skills Manager over ROS clients (namespaces from `params`: controller_manager,
    configuration_manager, tool_service, action_timeout)."""
    wait = float(params.get("action_timeout", 5.0))
    controllers = ControllerManagerClient(params.get("controller_manager", "/controller_manager"), wait)
    configurations = ConfigurationClient(params.get("configuration_manager", "/configuration_manager"), wait)
    context = SkillContext(
        config,
        RosTrajectoryExecutor(controllers, wait),
        RosGripperDriver(controllers, wait),
        RosToolDriver(params.get("tool_service", "/sim_cell/tool_command")),
        RosConfigurationSwitcher(configurations),
        joint_states,
        locations,
    )
    return SkillsManager(context)


def _data(value):
    """YAML-friendly values (numpy and tuples to lists)."""
    if isinstance(value, dict):
        return {str(k): _data(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_data(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


class SkillsService:
    """`~run_skill` (RunSkill): one skill per goal, one terminal state per goal; preempt cancels it."""

    def __init__(self, manager: SkillsManager) -> None:
        self.manager = manager
        self.server = actionlib.SimpleActionServer("~run_skill", RunSkillAction, self.execute, auto_start=False)
        self.server.start()

    def execute(self, goal) -> None:
        """Runs the goal's skill; succeeded, preempted or aborted with the outcome in the result."""
        result = RunSkillResult()
        with cancel_on_preempt(self.server) as cancel:
            self.server.publish_feedback(RunSkillFeedback(skill=goal.skill, state="running"))
            params = yaml_mapping(goal.parameters)
            if params is None:
                result.code = ErrorCodes(int(Code.INVALID_REQUEST))
                result.message = f"run_skill: parameters must be a YAML mapping, got {goal.parameters[:80]!r}"
                result.status = SkillStatus.FAILED.value
                self.server.set_aborted(result, result.message)
                return
            outcome = self.manager.run(goal.skill, params, cancel)
            result.code = ErrorCodes(int(outcome.code))
            result.message = outcome.message
            result.status = outcome.status.value
            result.planned_duration = outcome.planned_duration
            result.actual_duration = outcome.actual_duration
            result.planning_time = outcome.planning_time
            result.configuration = outcome.configuration
            result.data = yaml.safe_dump(_data(dict(outcome.data)), default_flow_style=True).strip()
            finish(self.server, outcome.status.value, result, outcome.message)
            if not outcome and outcome.status is not SkillStatus.PREEMPTED:
                rospy.logwarn("run_skill %s: %s", goal.skill, outcome.message)
