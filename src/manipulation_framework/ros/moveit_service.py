"""move_group's planning interfaces, with MoveIt's names and messages, over our Locations Manager's
scene and planning: `plan_kinematic_path` (GetMotionPlan), `query_planner_interface`, `compute_fk`,
`compute_ik` and `check_state_validity`. Advertised with names relative to the node's namespace, as
move_group advertises them (`/plan_kinematic_path` for a node in the root namespace)."""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np
import rospy
from geometry_msgs.msg import PoseStamped
from moveit_msgs.msg import (
    ContactInformation,
    DisplayTrajectory,
    MotionPlanResponse,
    MoveItErrorCodes,
    PlannerInterfaceDescription,
    RobotState,
    RobotTrajectory,
)
from moveit_msgs.srv import (
    GetCartesianPath,
    GetCartesianPathResponse,
    GetMotionPlan,
    GetMotionPlanResponse,
    GetPositionFK,
    GetPositionFKResponse,
    GetPositionIK,
    GetPositionIKResponse,
    GetStateValidity,
    GetStateValidityResponse,
    QueryPlannerInterfaces,
    QueryPlannerInterfacesResponse,
)

from ..collision import CHECKERS
from ..model.codes import Code
from ..model.errors import ManipulationError
from ..model.names import frame_name
from ..planning.context import PlanningContext
from ..planning.planners import PLANNERS
from ..planning.result import PlanResult
from ..robot.move_group import MoveGroup
from .conversions import pose_msg_from_matrix, trajectory_msg
from .handlers import serve
from .moveit_requests import (
    MotionRequest,
    RequestRefused,
    motion_request,
    pose_matrix_of,
    relative_jump_cut,
    start_values,
)

#: rad: the largest joint step of a Cartesian path when the request sets no revolute_jump_threshold (a
#: step of max_step metres never needs more; MoveIt would take any step, we never do)
CARTESIAN_JUMP = 0.5
#: MoveIt's name of our planning pipeline (move_group's planning_plugin answers with its own)
PIPELINE = "manipulation_framework"


def moveit_code(code: Code) -> int:
    """The MoveItErrorCodes value of one of our codes: the same number where MoveIt has the name, else
    FAILURE (the message says more)."""
    return int(code) if hasattr(MoveItErrorCodes, Code(code).name) else MoveItErrorCodes.FAILURE


class MoveItPlanning:
    """MoveIt's planning services over the Locations Manager (`manager`: its scene, groups and planning
    parameters) and the frames (`transforms`: TF beside the robot's links)."""

    def __init__(
        self, manager, robot, transforms, planner_configs: Mapping[str, tuple[str, dict]] | None = None
    ) -> None:
        self.manager, self.scene, self.robot, self.transforms = manager, manager.scene, robot, transforms
        self.planner_configs = dict(planner_configs or {})  # a MoveIt config's, by name: (type, settings)
        self._display = rospy.Publisher("move_group/display_planned_path", DisplayTrajectory, queue_size=4)
        self._services = [
            serve(name, kind, handler)
            for name, kind, handler in (
                ("plan_kinematic_path", GetMotionPlan, self.plan_kinematic_path),
                ("query_planner_interface", QueryPlannerInterfaces, self.query_planner_interface),
                ("compute_fk", GetPositionFK, self.compute_fk),
                ("compute_ik", GetPositionIK, self.compute_ik),
                ("compute_cartesian_path", GetCartesianPath, self.compute_cartesian_path),
                ("check_state_validity", GetStateValidity, self.check_state_validity),
            )
        ]

    def plan_kinematic_path(self, req) -> GetMotionPlanResponse:
        """A plan of the request (not executed), or MoveIt's code of why not (logged with the reason)."""
        out, _, _ = self.motion_plan(req.motion_plan_request, "plan_kinematic_path")
        return GetMotionPlanResponse(motion_plan_response=out)

    def motion_plan(
        self, msg, caller: str, request: MotionRequest | None = None
    ) -> tuple[MotionPlanResponse, PlanResult | None, str]:
        """The MotionPlanResponse of a MotionPlanRequest (`request`: it, parsed already), our result (None:
        refused) and what happened; a plan is shown on move_group/display_planned_path. `caller` names who
        asked in the log."""
        t0 = time.perf_counter()
        out = MotionPlanResponse(group_name=msg.group_name)
        state = self.scene.snapshot().robot_state
        try:
            request = self.parsed(msg) if request is None else request
        except RequestRefused as refused:
            out.error_code.val = moveit_code(refused.code)
            rospy.logwarn("%s refused: %s", caller, refused.message)
            return out, None, refused.message
        out.trajectory_start = robot_state(self.robot.model.joints, state, request.group.joint_names, request.start)
        result = PlanningContext(self.scene, request.group, request.params).plan_to_joints(request.goals, request.start)
        out.planning_time = time.perf_counter() - t0
        out.error_code.val = moveit_code(result.code)
        if not result:
            rospy.logwarn("%s: %s", caller, result.message)
            return out, result, result.message
        out.trajectory.joint_trajectory = trajectory_msg(result.trajectory)
        out.trajectory.joint_trajectory.header.frame_id = self.scene.frame
        self.display(out.trajectory_start, out.trajectory)
        return out, result, result.message

    def parsed(self, msg) -> MotionRequest:
        """A MotionPlanRequest as our planning takes it, on the current scene; RequestRefused when it cannot
        be served."""
        snapshot = self.scene.snapshot()
        known = msg.group_name in self.manager.groups  # its planning parameters (the group's own time)
        base = self.manager.context(msg.group_name).params if known else self.manager.params
        frames = self.transforms.in_planning_frame
        return motion_request(
            msg, self.robot, base, snapshot.robot_state, frames, self.planner_configs, snapshot.attached
        )

    def display(self, start: RobotState, trajectory: RobotTrajectory) -> None:
        """A planned trajectory on move_group/display_planned_path (RViz's Planned Path)."""
        shown_msg = DisplayTrajectory(model_id=self.robot.model.name, trajectory=[trajectory], trajectory_start=start)
        self._display.publish(shown_msg)

    def query_planner_interface(self, req) -> QueryPlannerInterfacesResponse:
        """Our pipeline and the planners it takes by name."""
        names = sorted({*PLANNERS.names(), *self.planner_configs})
        return QueryPlannerInterfacesResponse([PlannerInterfaceDescription(PIPELINE, PIPELINE, names)])

    def compute_fk(self, req) -> GetPositionFKResponse:
        """The poses of the links asked, at the request's robot state (over the current one), in its frame."""
        response = GetPositionFKResponse()
        try:
            values = start_values(req.robot_state, self.robot, self.scene.snapshot().robot_state)
            frame = frame_name(req.header.frame_id) or self.scene.frame
            unknown = [n for n in req.fk_link_names if n not in self.scene.body.model.links]
            if unknown:
                raise RequestRefused(Code.INVALID_LINK_NAME, f"link(s) {unknown} are not in the robot")
            poses = self.scene.body.tree.link_poses(values)  # robot root <- link
            planning_from_root = self.scene.frame_pose(self.scene.body.model.root)
            to_frame = np.linalg.inv(self.transforms.in_planning_frame(frame)) @ planning_from_root
        except RequestRefused as refused:
            response.error_code.val = moveit_code(refused.code)
            rospy.logwarn("compute_fk refused: %s", refused.message)
            return response
        except ManipulationError as exc:
            response.error_code.val = MoveItErrorCodes.FRAME_TRANSFORM_FAILURE
            rospy.logwarn("compute_fk: %s", exc)
            return response
        for name in req.fk_link_names:
            stamped = PoseStamped(pose=pose_msg_from_matrix(to_frame @ poses[name]))
            stamped.header.frame_id, stamped.header.stamp = frame, rospy.Time.now()
            response.pose_stamped.append(stamped)
        response.fk_link_names = list(req.fk_link_names)
        response.error_code.val = MoveItErrorCodes.SUCCESS
        return response

    def compute_ik(self, req) -> GetPositionIKResponse:
        """The IK solution nearest the seed (the request's robot state) of the group's end link at the pose
        (or a link rigidly on it); with `avoid_collisions`, the nearest one free in the scene."""
        response = GetPositionIKResponse()
        ik = req.ik_request
        try:
            group = self.manager.groups.get(ik.group_name)
            if group is None:
                raise RequestRefused(Code.INVALID_GROUP_NAME, f"unknown move group {ik.group_name!r}")
            if ik.pose_stamped_vector or ik.ik_link_names:
                raise RequestRefused(Code.FAILURE, "IK of several links at once is not supported: one pose_stamped")
            values = start_values(ik.robot_state, self.robot, self.scene.snapshot().robot_state)
            link = ik.ik_link_name or group.config.tip_link  # MoveIt: the chain's tip, not our TCP
            attached = self.scene.snapshot().attached
            frames = self.transforms.in_planning_frame
            target = pose_matrix_of(ik.pose_stamped, link, group, frames, "ik_request", attached)
            timeout = ik.timeout.to_sec() if ik.timeout.to_sec() > 0 else None
            seed = np.array([values[n] for n in group.joint_names])
            result = group.ik(target, max_solutions=16, seed=seed, timeout=timeout)
        except RequestRefused as refused:
            response.error_code.val = moveit_code(refused.code)
            rospy.logwarn("compute_ik refused: %s", refused.message)
            return response
        except ManipulationError as exc:  # a seed outside the joint limits
            response.error_code.val = MoveItErrorCodes.INVALID_ROBOT_STATE
            rospy.logwarn("compute_ik refused: robot_state: %s", exc)
            return response
        solutions = sorted(result.solutions, key=lambda q: float(np.linalg.norm(q - seed)))
        if ik.avoid_collisions and solutions:
            free = self.manager.context(group.name).checker().valid_states(np.array(solutions))
            solutions = [q for q, ok in zip(solutions, free) if ok]
        if not solutions:
            response.error_code.val = MoveItErrorCodes.NO_IK_SOLUTION
            return response
        response.solution = robot_state(self.robot.model.joints, values, group.joint_names, solutions[0])
        response.error_code.val = MoveItErrorCodes.SUCCESS
        return response

    def compute_cartesian_path(self, req) -> GetCartesianPathResponse:
        """The end link (or a link rigidly on it) on straight lines through the waypoints, as far as it
        goes: the timed trajectory of the part achieved and its fraction (-1 when refused, as MoveIt)."""
        response = GetCartesianPathResponse(fraction=-1.0)
        try:
            group, start, targets = self._cartesian_request(req)
        except RequestRefused as refused:
            response.error_code.val = moveit_code(refused.code)
            rospy.logwarn("compute_cartesian_path refused: %s", refused.message)
            return response
        context = self.manager.context(group.name)
        checker = context.checker()
        revolute = req.revolute_jump_threshold if req.revolute_jump_threshold > 0 else CARTESIAN_JUMP
        path, fraction = [start], 1.0
        for k, target in enumerate(targets):
            line = context.cartesian_path(target, path[-1], req.max_step, revolute, checker, req.avoid_collisions)
            path.extend(line.path[1:])
            if line.fraction < 1.0:
                fraction = (k + line.fraction) / len(targets)
                rospy.loginfo("compute_cartesian_path: waypoint %d: %s", k, line.message)
                break
        path = np.array(path)
        if req.jump_threshold > 0 and len(path) > 2:
            kept = relative_jump_cut(path, req.jump_threshold)
            fraction *= (kept - 1) / (len(path) - 1)
            path = path[:kept]
        values = start_values(req.start_state, self.robot, self.scene.snapshot().robot_state)
        response.start_state = robot_state(self.robot.model.joints, values, group.joint_names, start)
        if len(path) > 1:
            response.solution.joint_trajectory = trajectory_msg(context.parameterize(path, checker))
            response.solution.joint_trajectory.header.frame_id = self.scene.frame
        response.fraction = float(fraction)
        response.error_code.val = MoveItErrorCodes.SUCCESS
        return response

    def _cartesian_request(self, req) -> tuple[MoveGroup, np.ndarray, list[np.ndarray]]:
        group = self.manager.groups.get(req.group_name)
        if group is None or group.members:
            what = "a group of groups (ask one of its members)" if group is not None else "an unknown move group"
            raise RequestRefused(Code.INVALID_GROUP_NAME, f"group_name {req.group_name!r} is {what}")
        unsupported = req.path_constraints
        if unsupported.joint_constraints or unsupported.position_constraints or unsupported.orientation_constraints:
            raise RequestRefused(Code.FAILURE, "path_constraints are not supported: a straight line holds its own")
        if req.cartesian_speed_limited_link or req.max_cartesian_speed > 0:
            raise RequestRefused(Code.FAILURE, "a Cartesian speed limit is not supported: scale the joint velocities")
        if not req.waypoints:
            raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, "no waypoints")
        numbers = {
            "max_step": req.max_step,
            "jump_threshold": req.jump_threshold,
            "prismatic_jump_threshold": req.prismatic_jump_threshold,
            "revolute_jump_threshold": req.revolute_jump_threshold,
        }
        bad = {k: v for k, v in numbers.items() if not math.isfinite(v) or v < 0} or (
            {"max_step": req.max_step} if req.max_step <= 0 else {}
        )
        if bad:
            raise RequestRefused(Code.FAILURE, f"{bad}: max_step must be > 0 (m), the jump thresholds >= 0")
        values = start_values(req.start_state, self.robot, self.scene.snapshot().robot_state)
        link = req.link_name or group.config.tip_link
        targets = [
            pose_matrix_of(
                PoseStamped(header=req.header, pose=w),
                link,
                group,
                self.transforms.in_planning_frame,
                f"waypoints[{k}]",
                self.scene.snapshot().attached,
            )
            for k, w in enumerate(req.waypoints)
        ]
        return group, np.array([values[n] for n in group.joint_names]), targets

    def check_state_validity(self, req) -> GetStateValidityResponse:
        """Whether the robot state (over the current one) is free in the scene, with every contact: of the
        group's links, or of every group's when no group is named (MoveIt: the whole robot)."""
        response = GetStateValidityResponse(valid=False)
        if req.group_name and req.group_name not in self.manager.groups:
            rospy.logwarn("check_state_validity: unknown move group %r", req.group_name)
            return response
        if (
            req.constraints.joint_constraints
            or req.constraints.position_constraints
            or req.constraints.orientation_constraints
        ):
            rospy.logwarn("check_state_validity: constraints are not evaluated; the state is not called valid")
            return response
        snapshot = self.scene.snapshot()  # one view: the state checked and the world it is checked in
        try:
            values = start_values(req.robot_state, self.robot, snapshot.robot_state)
        except RequestRefused as refused:
            rospy.logwarn("check_state_validity refused: %s", refused.message)
            return response
        state = dataclasses.replace(snapshot, robot_state=MappingProxyType(values))
        names = [req.group_name] if req.group_name else [n for n, g in self.manager.groups.items() if not g.members]
        seen = set()
        for name in names:
            group = self.manager.groups[name]
            checker = CHECKERS.checker(self.scene.body, state, group.chain)
            q = np.array([values[n] for n in group.joint_names])
            for contact in checker.contacts(q):
                pair = tuple(sorted((contact.a, contact.b)))
                if pair not in seen:
                    seen.add(pair)
                    response.contacts.append(self._contact(contact.a, contact.b, state))
        response.valid = not response.contacts
        return response

    def _contact(self, a: str, b: str, state) -> ContactInformation:
        def kind(name: str) -> int:
            if name in state.attached:
                return ContactInformation.ROBOT_ATTACHED
            return (
                ContactInformation.ROBOT_LINK
                if name in self.scene.body.model.links
                else ContactInformation.WORLD_OBJECT
            )

        info = ContactInformation(contact_body_1=a, body_type_1=kind(a), contact_body_2=b, body_type_2=kind(b))
        info.header.frame_id = self.scene.frame
        return info


def robot_state(joints, values, group_joints, start) -> RobotState:
    """A moveit_msgs/RobotState of every actuated joint: the group's at `start`, the others at `values`."""
    state = RobotState()
    at = dict(values)
    at.update(zip(group_joints, map(float, start)))
    names = [n for n, j in joints.items() if j.type != "fixed" and j.mimic is None and n in at]
    state.joint_state.name = names
    state.joint_state.position = [at[n] for n in names]
    return state
