"""A moveit_msgs/MotionPlanRequest as our planning takes it: the group, the start, the goals (joint
constraints, or a position and an orientation constraint on a link, any of several to be reached), the
planning parameters. What cannot be served is refused with the MoveItErrorCodes value MoveIt gives and a
message saying what was wrong; nothing is ignored in silence."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..model.codes import Code
from ..model.errors import ChainError, ManipulationError, UnknownNameError
from ..model.geometry import quaternion_to_matrix
from ..planning.motion_planner import check_planner
from ..planning.params import PlanningParams
from ..planning.planners import PLANNERS
from ..robot.config import Robot
from ..robot.move_group import MoveGroup
from ..scene.objects import AttachedObject


class RequestRefused(Exception):
    """A request MoveIt's interface cannot serve: its code (numbered as MoveItErrorCodes) and why."""

    def __init__(self, code: Code, message: str) -> None:
        super().__init__(message)
        self.code, self.message = code, message


@dataclass(frozen=True)
class MotionRequest:
    """What one MotionPlanRequest asks: the group, its start (every joint of the group), the joint goals
    any of which may be reached (G, dof), and the parameters of the plan."""

    group: MoveGroup
    start: np.ndarray
    goals: np.ndarray
    params: PlanningParams


def motion_request(
    msg,
    robot: Robot,
    params: PlanningParams,
    current: Mapping[str, float],
    planning_from: Callable[[str], np.ndarray],
    planner_configs: Mapping[str, tuple[str, dict]] | None = None,
    attached: Mapping[str, AttachedObject] | None = None,
) -> MotionRequest:
    """The request `msg` for `robot`, from the `current` joint values (`planning_from(frame)`: planning
    frame <- frame; `planner_configs`: a MoveIt config's, by name; `attached`: the scene's attached objects,
    whose frames and subframes pose goals may name); RequestRefused with MoveIt's code when it cannot be
    served."""
    group = _group(robot, msg.group_name)
    values = start_values(msg.start_state, robot, current)
    start = np.array([values[n] for n in group.joint_names])
    if not msg.goal_constraints:
        raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, "no goal_constraints: give joint constraints or a pose")
    _refuse_unsupported(msg)
    goals = [
        row
        for k, c in enumerate(msg.goal_constraints)
        for row in _goals(c, k, group, values, planning_from, attached or {})
    ]
    if not goals:
        raise RequestRefused(Code.NO_IK_SOLUTION, "no IK solution for any of the pose goals within the joint limits")
    return MotionRequest(group, start, np.array(goals), plan_params(msg, params, planner_configs))


def _group(robot: Robot, name: str) -> MoveGroup:
    try:
        return robot.group(name)
    except ManipulationError as exc:
        raise RequestRefused(Code.INVALID_GROUP_NAME, str(exc)) from None


def start_values(state, robot: Robot, current: Mapping[str, float]) -> dict[str, float]:
    """Every joint's start value: the request's start state over the current one (whether `is_diff` or
    not, as MoveIt fills a partial state from the current one); RequestRefused on an unknown joint or a
    value that is not finite."""
    values = dict(current)
    joints = state.joint_state
    if len(joints.position) != len(joints.name):
        raise RequestRefused(
            Code.INVALID_ROBOT_STATE,
            f"start_state: {len(joints.name)} joint names but {len(joints.position)} positions",
        )
    for name, value in zip(joints.name, joints.position):
        if name not in robot.model.joints:
            raise RequestRefused(Code.INVALID_ROBOT_STATE, f"start_state: joint {name!r} is not in the robot")
        if not math.isfinite(value):
            raise RequestRefused(Code.INVALID_ROBOT_STATE, f"start_state: joint {name!r} is {value}")
        values[name] = float(value)
    if state.multi_dof_joint_state.joint_names:
        raise RequestRefused(Code.INVALID_ROBOT_STATE, "start_state: the robot has no multi-DOF joints")
    if state.attached_collision_objects:
        raise RequestRefused(
            Code.INVALID_ROBOT_STATE,
            "start_state: attached objects are given through the planning scene, not the request",
        )
    return values


def _refuse_unsupported(msg) -> None:
    path = msg.path_constraints
    if (
        path.joint_constraints
        or path.position_constraints
        or path.orientation_constraints
        or path.visibility_constraints
    ):
        raise RequestRefused(Code.FAILURE, "path_constraints are not supported: plan without them (none was ignored)")
    if msg.trajectory_constraints.constraints:
        raise RequestRefused(Code.FAILURE, "trajectory_constraints are not supported: plan without them")
    if msg.reference_trajectories:
        raise RequestRefused(Code.FAILURE, "reference_trajectories are not supported: plan without them")
    if msg.cartesian_speed_limited_link or msg.max_cartesian_speed > 0:
        raise RequestRefused(
            Code.FAILURE, "a Cartesian speed limit is not supported: scale the joint velocities instead"
        )


def plan_params(msg, params: PlanningParams, planner_configs: Mapping[str, tuple[str, dict]] | None = None):
    """The node's planning parameters with the request's planner (a planner, or a configuration of
    `planner_configs` by name: its type with its settings), time, attempts and scaling (0: the node's, as
    MoveIt reads 0); RequestRefused for an unknown planner (MoveIt's INVALID_GROUP_NAME: it has no planning
    configuration of that name) or a factor outside [0, 1]."""
    changes: dict = {}
    if msg.planner_id:
        planner, settings = (planner_configs or {}).get(msg.planner_id, (msg.planner_id, None))
        try:
            name = check_planner(planner)
        except UnknownNameError as exc:
            raise RequestRefused(Code.INVALID_GROUP_NAME, f"planner_id {msg.planner_id!r}: {exc}") from None
        changes["planner_id"] = planner
        if settings is not None:
            taken = PLANNERS.get(name).settings
            changes["planner_settings"] = {k: v for k, v in settings.items() if k in taken}
    for key in ("allowed_planning_time", "num_planning_attempts"):
        value = getattr(msg, key)
        if not math.isfinite(value) or value < 0:
            raise RequestRefused(Code.FAILURE, f"{key} must be >= 0 (0: the node's), got {value}")
    if msg.allowed_planning_time > 0:
        changes["planning_time"] = float(msg.allowed_planning_time)
    if msg.num_planning_attempts > 0:
        changes["num_planning_attempts"] = int(msg.num_planning_attempts)
    for key in ("max_velocity_scaling_factor", "max_acceleration_scaling_factor"):
        value = getattr(msg, key)
        if not (math.isfinite(value) and 0.0 <= value <= 1.0):
            raise RequestRefused(Code.FAILURE, f"{key} must be within [0, 1] (0: the node's), got {value}")
        if value > 0:
            changes[key] = float(value)
    return dataclasses.replace(params, **changes)


def _goals(constraints, k: int, group: MoveGroup, values: Mapping[str, float], planning_from, attached) -> list:
    """The joint goals of one Constraints message: one for joint constraints, the IK solutions of a pose."""
    where = f"goal_constraints[{k}]"
    if constraints.visibility_constraints:
        raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, f"{where}: visibility constraints are not supported")
    has_joints = bool(constraints.joint_constraints)
    has_pose = bool(constraints.position_constraints or constraints.orientation_constraints)
    if has_joints and has_pose:
        raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, f"{where}: joint constraints and a pose together")
    if has_joints:
        return [_joint_goal(constraints.joint_constraints, where, group, values)]
    if len(constraints.position_constraints) != 1 or len(constraints.orientation_constraints) != 1:
        raise RequestRefused(
            Code.INVALID_GOAL_CONSTRAINTS,
            f"{where}: a pose goal is one position and one orientation constraint on a link "
            f"(got {len(constraints.position_constraints)} and {len(constraints.orientation_constraints)}; "
            "a position or an orientation alone is not supported)",
        )
    target = _pose_target(
        constraints.position_constraints[0],
        constraints.orientation_constraints[0],
        where,
        group,
        planning_from,
        attached,
    )
    try:
        return list(group.ik(target).solutions)
    except ManipulationError as exc:
        raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, f"{where}: {exc}") from None


def _joint_goal(joints, where: str, group: MoveGroup, values: Mapping[str, float]) -> np.ndarray:
    """A goal of the group's joints: the constrained ones at their positions, the others where they start."""
    goal = {n: values[n] for n in group.joint_names}
    for i, c in enumerate(joints):
        if c.joint_name not in goal:
            raise RequestRefused(
                Code.INVALID_GOAL_CONSTRAINTS,
                f"{where}.joint_constraints[{i}]: joint {c.joint_name!r} is not in group "
                f"{group.name!r} ({', '.join(group.joint_names)})",
            )
        numbers = (c.position, c.tolerance_above, c.tolerance_below, c.weight)
        if not all(math.isfinite(x) for x in numbers) or c.tolerance_above < 0 or c.tolerance_below < 0:
            raise RequestRefused(
                Code.INVALID_GOAL_CONSTRAINTS,
                f"{where}.joint_constraints[{i}] ({c.joint_name}): position {c.position} and tolerances "
                f"{c.tolerance_above}, {c.tolerance_below} must be finite, the tolerances >= 0",
            )
        goal[c.joint_name] = float(c.position)
    return np.array([goal[n] for n in group.joint_names])


def _pose_target(position, orientation, where: str, group: MoveGroup, planning_from, attached) -> np.ndarray:
    """The group's end-link target in its base frame: the position constraint's region centre (the link's
    target point there) and the orientation constraint's orientation, for a link on the end link."""
    link = position.link_name
    if orientation.link_name != link:
        raise RequestRefused(
            Code.INVALID_GOAL_CONSTRAINTS, f"{where}: position on {link!r} but orientation on {orientation.link_name!r}"
        )
    region = position.constraint_region
    if len(region.primitive_poses) != 1 or region.meshes:
        raise RequestRefused(
            Code.INVALID_GOAL_CONSTRAINTS,
            f"{where}: the position constraint's region must be one primitive (a tolerance)",
        )
    p, offset = region.primitive_poses[0].position, position.target_point_offset
    frames = {position.header.frame_id, orientation.header.frame_id} - {""}
    if len(frames) > 1:
        raise RequestRefused(
            Code.INVALID_GOAL_CONSTRAINTS, f"{where}: position and orientation in two frames {sorted(frames)}"
        )
    link_pose = _link_pose((p.x, p.y, p.z), orientation.orientation, (offset.x, offset.y, offset.z), where)
    return end_target(link, link_pose, next(iter(frames), ""), group, planning_from, where, attached)


def pose_matrix_of(stamped, link: str, group: MoveGroup, planning_from, where: str, attached=None) -> np.ndarray:
    """The group's end-link target in its base frame for a geometry_msgs/PoseStamped of `link` (the end
    link, a link rigidly on it, or the frame or a subframe of an object attached to one: `attached`)."""
    p = stamped.pose.position
    link_pose = _link_pose((p.x, p.y, p.z), stamped.pose.orientation, (0.0, 0.0, 0.0), where)
    return end_target(link, link_pose, stamped.header.frame_id, group, planning_from, where, attached)


def _link_pose(position, q, offset, where: str) -> np.ndarray:
    """The link's pose whose point `offset` (link frame) lies at `position`, oriented by quaternion q."""
    numbers = [*position, *offset, q.x, q.y, q.z, q.w]
    if not all(math.isfinite(x) for x in numbers):
        raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, f"{where}: the pose has NaN or inf")
    if (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 0.0):
        raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, f"{where}: the orientation is a zero quaternion")
    pose = np.eye(4)
    pose[:3, :3] = quaternion_to_matrix((q.x, q.y, q.z, q.w))
    pose[:3, 3] = np.asarray(position, dtype=float) - pose[:3, :3] @ np.asarray(offset, dtype=float)
    return pose


def end_target(
    link: str,
    link_pose: np.ndarray,
    frame: str,
    group: MoveGroup,
    planning_from,
    where: str,
    attached: Mapping[str, AttachedObject] | None = None,
) -> np.ndarray:
    """The group's end-link target in its base frame of `link` at `link_pose` in `frame`: `link` is the end
    link, a link rigidly on it, or `object` / `object/subframe` of an object attached to one (MoveIt's)."""
    held = _held_frame(link, attached or {})
    if group.members or (link not in group.model.links and held is None):
        known = "its members' end links" if group.members else f"the group's end link {group.end_link!r}"
        raise RequestRefused(
            Code.INVALID_LINK_NAME, f"{where}: link {link!r} is not {known} nor rigidly on it (nor an attached object)"
        )
    carrier, carrier_to_link = held if held is not None else (link, np.eye(4))
    end_to_link = rigid_on_end(group, carrier, where) @ carrier_to_link
    try:
        in_planning = planning_from(frame)
    except ManipulationError as exc:
        raise RequestRefused(Code.FRAME_TRANSFORM_FAILURE, f"{where}: {exc}") from None
    base = planning_from(group.config.base_link)
    return np.linalg.inv(base) @ in_planning @ link_pose @ np.linalg.inv(end_to_link)


def _held_frame(name: str, attached: Mapping[str, AttachedObject]) -> tuple[str, np.ndarray] | None:
    """The link carrying `object` or `object/subframe` and that frame's pose in the link (None: no such)."""
    object_id, _, subframe = name.partition("/")
    held = attached.get(object_id)
    if held is None or (subframe and subframe not in held.object.subframes):
        return None
    local = held.object.pose @ (held.object.subframes[subframe] if subframe else np.eye(4))
    return held.link, local


def end_to(group: MoveGroup, link: str) -> np.ndarray | None:
    """end link -> `link` when `link` is rigidly on the group's end link, else None."""
    if link == group.end_link:
        return np.eye(4)
    try:
        return group.model.fixed_transform(group.end_link, link)
    except ChainError:
        try:
            return np.linalg.inv(group.model.fixed_transform(link, group.end_link))
        except ChainError:
            return None


def rigid_on_end(group: MoveGroup, link: str, where: str) -> np.ndarray:
    """end link -> `link`, a link rigidly on the end link (RequestRefused otherwise)."""
    transform = end_to(group, link)
    if transform is None:
        raise RequestRefused(
            Code.INVALID_LINK_NAME, f"{where}: link {link!r} is not rigidly attached to {group.end_link!r}"
        )
    return transform


def relative_jump_cut(path: np.ndarray, threshold: float) -> int:
    """How many waypoints of `path` to keep: up to the first step longer than `threshold` times the mean
    step (MoveIt's relative jump_threshold, joint-space distance)."""
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    jumps = np.nonzero(steps > threshold * float(np.mean(steps)))[0]
    return int(jumps[0]) + 1 if len(jumps) else len(path)
