"""move_group's actions with MoveIt's names: `move_group` (MoveGroup: the planning-scene diff applied
first, then a plan, then, unless `plan_only`, its execution) and `execute_trajectory`
(ExecuteTrajectory). A goal that moves an arm waits behind that arm's other goals like every server
that moves it (goal_server.py); a plan-only goal waits behind nothing. Feedback says MoveIt's states
(PLANNING, MONITOR, IDLE); a cancel stops the arm and ends the goal PREEMPTED."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
import rospy
from moveit_msgs.msg import (
    ExecuteTrajectoryAction,
    ExecuteTrajectoryFeedback,
    ExecuteTrajectoryResult,
    MoveGroupAction,
    MoveGroupFeedback,
    MoveGroupResult,
    MoveItErrorCodes,
)

from ..model.codes import Code
from ..model.errors import ManipulationError
from ..pipeline.heuristic import MoveFunction
from ..pipeline.movers import skills_mover
from ..planning.result import Trajectory
from ..robot.move_group import MoveGroup
from .goal_server import ArmGoals, Goal, GoalServer
from .moveit_requests import RequestRefused
from .moveit_service import MoveItPlanning, moveit_code

#: MoveIt's feedback states
PLANNING, MONITOR, IDLE = "PLANNING", "MONITOR", "IDLE"


def moveit_server(name: str, spec, execute, lane, result, feedback, code=moveit_code) -> GoalServer:
    """A GoalServer of one of move_group's actions: a goal refused or canceled before it ran is answered
    with MoveIt's code (`code` of ours), feedback is MoveIt's state."""
    return GoalServer(
        name,
        spec,
        execute,
        lane,
        lambda ours, _message: result(error_code=MoveItErrorCodes(code(ours))),
        lambda text: feedback(state=text),
    )


class TrajectoryRefused(Exception):
    """A trajectory to execute that cannot be: its code and why."""

    def __init__(self, code: Code, message: str) -> None:
        super().__init__(message)
        self.code, self.message = code, message


class MoveItActions:
    """The two action servers over MoveIt's planning (`planning`), the scene's MoveIt side (`scene`: its
    diffs), the arms' goal lanes (`arms`, by group) and the movers that run trajectories (`movers`, by
    group: the groups that can execute)."""

    def __init__(
        self,
        planning: MoveItPlanning,
        scene,
        arms: Mapping[str, ArmGoals],
        movers: Mapping[str, MoveFunction],
    ) -> None:
        self.planning, self.scene, self.arms, self.movers = planning, scene, dict(arms), dict(movers)
        self.move_group = moveit_server(
            "move_group", MoveGroupAction, self.run_move_group, self._lane_of_move, MoveGroupResult, MoveGroupFeedback
        )
        self.execute_trajectory = moveit_server(
            "execute_trajectory",
            ExecuteTrajectoryAction,
            self.run_execute_trajectory,
            self._lane_of_trajectory,
            ExecuteTrajectoryResult,
            ExecuteTrajectoryFeedback,
        )

    # ---- which arm a goal waits behind --------------------------------------------------------
    def _lane_of_move(self, msg) -> ArmGoals:
        group = msg.request.group_name
        if msg.planning_options.plan_only or group not in self.arms:
            return ArmGoals(f"{group} (plan only)", watch_shutdown=False)  # waits behind nothing
        return self.arms[group]

    def _lane_of_trajectory(self, msg) -> ArmGoals:
        group = self._group_of(msg.trajectory.joint_trajectory.joint_names)
        if group is None or group.name not in self.arms:
            return ArmGoals("(no arm)", watch_shutdown=False)  # refused when it runs
        return self.arms[group.name]

    def _group_of(self, joint_names) -> MoveGroup | None:
        """The group that can execute these joints (the same set, in any order)."""
        names = set(joint_names)
        return next(
            (g for n, g in self.planning.manager.groups.items() if n in self.movers and set(g.joint_names) == names),
            None,
        )

    # ---- move_group ------------------------------------------------------------------------
    def run_move_group(self, goal: Goal) -> None:
        """Diff, plan, execute: one terminal state, the arm stopped on every failure."""
        msg, options = goal.msg, goal.msg.planning_options
        result = MoveGroupResult()

        def end(status: str, code: int, text: str) -> None:
            result.error_code.val = code
            goal.feedback(MoveGroupFeedback(state=IDLE), IDLE)
            goal.finish(status, result, text)

        if not options.plan_only and msg.request.group_name not in self.movers:
            known = msg.request.group_name in self.planning.manager.groups
            code = MoveItErrorCodes.FAILURE if known else MoveItErrorCodes.INVALID_GROUP_NAME
            return end("aborted", code, self._cannot_execute(msg.request.group_name))
        diff = options.planning_scene_diff
        # a request refused changes nothing: parsed before its diff, unless the diff attaches what it names
        request = None
        if not diff.robot_state.attached_collision_objects:
            try:
                request = self.planning.parsed(msg.request)
            except RequestRefused as refused:
                rospy.logwarn("move_group refused, nothing changed: %s", refused.message)
                return end("aborted", moveit_code(refused.code), refused.message)
        if has_diff(diff):
            try:
                self.scene.apply(diff)
            except ManipulationError as exc:
                return end("aborted", MoveItErrorCodes.FAILURE, f"planning_scene_diff refused, nothing changed: {exc}")
        attempts = 1 + (max(0, options.replan_attempts) if options.replan and not options.plan_only else 0)
        for attempt in range(attempts):
            if goal.cancel.is_set():
                return end("preempted", MoveItErrorCodes.PREEMPTED, "canceled before planning")
            goal.feedback(MoveGroupFeedback(state=PLANNING), PLANNING)
            # replanning starts where the robot is now: the request parsed again
            planned, plan, why = self.planning.motion_plan(msg.request, "move_group", request if attempt == 0 else None)
            result.trajectory_start, result.planned_trajectory = planned.trajectory_start, planned.trajectory
            result.planning_time = planned.planning_time
            if planned.error_code.val != MoveItErrorCodes.SUCCESS:
                return end("aborted", planned.error_code.val, f"planning failed: {why}")
            if options.plan_only:
                return end("succeeded", MoveItErrorCodes.SUCCESS, why)
            goal.feedback(MoveGroupFeedback(state=MONITOR), MONITOR)
            code, text = self.movers[msg.request.group_name](plan.trajectory, goal.cancel)
            if code == Code.SUCCESS:
                result.executed_trajectory = planned.trajectory
                return end("succeeded", MoveItErrorCodes.SUCCESS, text)
            if code == Code.PREEMPTED or goal.cancel.is_set() or attempt == attempts - 1:
                status = "preempted" if code == Code.PREEMPTED or goal.cancel.is_set() else "aborted"
                return end(status, moveit_code(code), f"execution: {text}")
            rospy.logwarn("move_group: execution failed (%s); replanning (%d of %d)", text, attempt + 1, attempts - 1)
            if goal.cancel.wait(max(0.0, options.replan_delay)):
                return end("preempted", MoveItErrorCodes.PREEMPTED, "canceled while waiting to replan")
        return None

    def _cannot_execute(self, group: str) -> str:
        if group not in self.planning.manager.groups:
            return f"unknown move group {group!r} (groups: {sorted(self.planning.manager.groups)})"
        return (
            f"group {group!r} has no controller to execute on (executing groups: {sorted(self.movers)}): "
            "send it plan_only"
        )

    # ---- execute_trajectory ----------------------------------------------------------------
    def run_execute_trajectory(self, goal: Goal) -> None:
        """A trajectory checked (joints, numbers, times, limits, collisions) and then run on its arm."""
        result = ExecuteTrajectoryResult()

        def end(status: str, code: int, text: str) -> None:
            result.error_code.val = code
            goal.feedback(ExecuteTrajectoryFeedback(state=IDLE), IDLE)
            goal.finish(status, result, text)

        try:
            group, trajectory = self.checked_trajectory(goal.msg.trajectory)
        except TrajectoryRefused as refused:
            rospy.logwarn("execute_trajectory refused: %s", refused.message)
            return end("aborted", moveit_code(refused.code), refused.message)
        goal.feedback(ExecuteTrajectoryFeedback(state=MONITOR), MONITOR)
        code, text = self.movers[group.name](trajectory, goal.cancel)
        if code == Code.SUCCESS:
            return end("succeeded", MoveItErrorCodes.SUCCESS, text)
        status = "preempted" if code == Code.PREEMPTED or goal.cancel.is_set() else "aborted"
        return end(status, moveit_code(code), f"execution: {text}")

    def checked_trajectory(self, msg) -> tuple[MoveGroup, Trajectory]:
        """The group and our trajectory of a moveit_msgs/RobotTrajectory to execute, in the group's joint
        order; TrajectoryRefused with MoveIt's code when it cannot run."""
        jt = msg.joint_trajectory
        if msg.multi_dof_joint_trajectory.points:
            raise TrajectoryRefused(Code.INVALID_MOTION_PLAN, "the robot has no multi-DOF joints")
        if not jt.points:
            raise TrajectoryRefused(Code.INVALID_MOTION_PLAN, "the trajectory has no points")
        group = self._group_of(jt.joint_names)
        if group is None or len(set(jt.joint_names)) != len(jt.joint_names):
            raise TrajectoryRefused(
                Code.INVALID_MOTION_PLAN,
                f"joints {list(jt.joint_names)} are not those of a group that executes "
                f"({', '.join(f'{n}: {self.planning.manager.groups[n].joint_names}' for n in sorted(self.movers))})",
            )
        order = [list(jt.joint_names).index(n) for n in group.joint_names]
        times, positions, velocities, accelerations = _arrays(jt, order)
        chain = group.chain
        low, high = chain.lower, chain.upper
        outside = np.nonzero((positions < low - 1e-9) | (positions > high + 1e-9))
        if len(outside[0]):
            k, j = int(outside[0][0]), int(outside[1][0])
            raise TrajectoryRefused(
                Code.INVALID_MOTION_PLAN,
                f"point {k}: {group.joint_names[j]} = {positions[k, j]:.4f} is outside its limits "
                f"[{low[j]:.4f}, {high[j]:.4f}]",
            )
        checker = self.planning.manager.context(group.name).checker()
        params = self.planning.manager.context(group.name).params
        edges = checker.edge_check(params.longest_valid_segment, params.near_contact_refinement)
        try:
            for k in range(len(positions) - 1):
                if not edges(positions[k], positions[k + 1]):
                    raise TrajectoryRefused(
                        Code.INVALID_MOTION_PLAN, f"the motion from point {k} to point {k + 1} is in collision"
                    )
        finally:
            edges.close()
        return group, Trajectory(list(group.joint_names), times, positions, velocities, accelerations)


def _arrays(jt, order: list[int]) -> tuple[np.ndarray, ...]:
    """Times, positions, velocities and accelerations (zeros when not given) of a JointTrajectory."""
    dof = len(order)
    times = np.array([p.time_from_start.to_sec() for p in jt.points])
    rows = {"positions": [], "velocities": [], "accelerations": []}
    for k, point in enumerate(jt.points):
        for key, values in rows.items():
            given = list(getattr(point, key))
            if key == "positions" and len(given) != len(jt.joint_names):
                raise TrajectoryRefused(
                    Code.INVALID_MOTION_PLAN, f"point {k}: {len(given)} positions for {len(jt.joint_names)} joints"
                )
            if given and len(given) != len(jt.joint_names):
                raise TrajectoryRefused(Code.INVALID_MOTION_PLAN, f"point {k}: {len(given)} {key}, not {dof}")
            values.append([given[i] for i in order] if given else [0.0] * dof)
    arrays = {key: np.array(values, dtype=float) for key, values in rows.items()}
    if not all(np.all(np.isfinite(a)) for a in (times, *arrays.values())):
        raise TrajectoryRefused(Code.INVALID_MOTION_PLAN, "the trajectory has NaN or inf")
    if times[0] < 0 or np.any(np.diff(times) <= 0):
        raise TrajectoryRefused(Code.INVALID_MOTION_PLAN, "time_from_start must start >= 0 and increase at every point")
    return times, arrays["positions"], arrays["velocities"], arrays["accelerations"]


def has_diff(scene) -> bool:
    """Whether a PlanningScene diff changes anything we take (an empty one is sent by every client)."""
    return bool(
        scene.world.collision_objects
        or scene.robot_state.attached_collision_objects
        or scene.allowed_collision_matrix.entry_names
        or scene.allowed_collision_matrix.default_entry_names
        or scene.object_colors
        or scene.world.octomap.octomap.data
    )


def movers_of(stack, executors: Callable[[str], MoveFunction | None]) -> dict[str, MoveFunction]:
    """The groups that can execute: each arm with skills through its Skills Manager, else what
    `executors(group)` gives (a controller of a MoveIt config package)."""
    movers = {g: skills_mover(a.skills) for g, a in stack.arms.items() if a.skills is not None}
    for name in stack.locations.groups:
        if name not in movers:
            mover = executors(name)
            if mover is not None:
                movers[name] = mover
    return movers
