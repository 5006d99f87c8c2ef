"""move_group's planning interfaces, with MoveIt's names and messages, over our Locations Manager's
scene and planning: `plan_kinematic_path` (GetMotionPlan) and `query_planner_interface`. Advertised
with names relative to the node's namespace, as move_group advertises them (`/plan_kinematic_path` for a
node in the root namespace)."""

from __future__ import annotations

import time

import rospy
from moveit_msgs.msg import MoveItErrorCodes, PlannerInterfaceDescription, RobotState
from moveit_msgs.srv import (
    GetMotionPlan,
    GetMotionPlanResponse,
    QueryPlannerInterfaces,
    QueryPlannerInterfacesResponse,
)

from ..model.codes import Code
from ..planning.context import PlanningContext
from ..planning.planners import PLANNERS
from .conversions import trajectory_msg
from .handlers import guarded
from .moveit_requests import RequestRefused, motion_request

#: MoveIt's name of our planning pipeline (move_group's planning_plugin answers with its own)
PIPELINE = "manipulation_framework"


def moveit_code(code: Code) -> int:
    """The MoveItErrorCodes value of one of our codes: the same number where MoveIt has the name, else
    FAILURE (the message says more)."""
    return int(code) if hasattr(MoveItErrorCodes, Code(code).name) else MoveItErrorCodes.FAILURE


class MoveItPlanning:
    """MoveIt's planning services over the Locations Manager (`manager`: its scene, groups and planning
    parameters) and the frames (`transforms`: TF beside the robot's links)."""

    def __init__(self, manager, robot, transforms) -> None:
        self.manager, self.scene, self.robot, self.transforms = manager, manager.scene, robot, transforms
        self._services = [
            rospy.Service(
                "plan_kinematic_path",
                GetMotionPlan,
                guarded("plan_kinematic_path", self.plan_kinematic_path, GetMotionPlanResponse),
            ),
            rospy.Service(
                "query_planner_interface",
                QueryPlannerInterfaces,
                guarded("query_planner_interface", self.query_planner_interface, QueryPlannerInterfacesResponse),
            ),
        ]

    def plan_kinematic_path(self, req) -> GetMotionPlanResponse:
        """A plan of the request (not executed), or MoveIt's code of why not (logged with the reason)."""
        t0 = time.perf_counter()
        response = GetMotionPlanResponse()
        out = response.motion_plan_response
        msg = req.motion_plan_request
        out.group_name = msg.group_name
        state = self.scene.snapshot().robot_state
        known = msg.group_name in self.manager.groups  # its planning parameters (the group's own time)
        base = self.manager.context(msg.group_name).params if known else self.manager.params
        try:
            request = motion_request(msg, self.robot, base, state, self.transforms.in_planning_frame)
        except RequestRefused as refused:
            out.error_code.val = moveit_code(refused.code)
            rospy.logwarn("plan_kinematic_path refused: %s", refused.message)
            return response
        out.trajectory_start = robot_state(self.robot.model.joints, state, request.group.joint_names, request.start)
        result = PlanningContext(self.scene, request.group, request.params).plan_to_joints(request.goals, request.start)
        out.planning_time = time.perf_counter() - t0
        out.error_code.val = moveit_code(result.code)
        if not result:
            rospy.logwarn("plan_kinematic_path: %s", result.message)
            return response
        out.trajectory.joint_trajectory = trajectory_msg(result.trajectory)
        out.trajectory.joint_trajectory.header.frame_id = self.scene.frame
        return response

    def query_planner_interface(self, req) -> QueryPlannerInterfacesResponse:
        """Our pipeline and the planners it takes by name."""
        names = sorted(PLANNERS.names())
        return QueryPlannerInterfacesResponse([PlannerInterfaceDescription(PIPELINE, PIPELINE, names)])


def robot_state(joints, values, group_joints, start) -> RobotState:
    """A moveit_msgs/RobotState of every actuated joint: the group's at `start`, the others at `values`."""
    state = RobotState()
    at = dict(values)
    at.update(zip(group_joints, map(float, start)))
    names = [n for n, j in joints.items() if j.type != "fixed" and j.mimic is None and n in at]
    state.joint_state.name = names
    state.joint_state.position = [at[n] for n in names]
    return state
