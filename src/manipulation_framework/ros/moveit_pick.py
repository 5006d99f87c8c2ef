"""move_group's `pickup` and `place` actions (moveit_msgs Pickup / Place) on the Action Manager's
pick_scene_object and place_scene_object (actions/scene_objects.py), on the arm's goal lane.

What fits MoveIt's semantics: the target as a scene object, grasps tried best quality first with their
pre-grasp approach and post-grasp retreat (a direction in a frame and a distance), the grasp pose of the
group's tip link (MoveIt's end-effector parent link), the attached object's touch links, the support
surface (and contact of the gripper with it), places as the object's pose (or the tip link's with
`place_eef`) with their approach and retreat. Our gripper skill opens and closes the gripper: the grasp
and place postures' joint values are not used (logged). Refused, with a code and a message: path
constraints, allowed touch objects, plan_only (our pick plans as it moves), an unknown group, planner or
object, poses with NaN or a zero quaternion, frames with no transform."""

from __future__ import annotations

import math

import numpy as np
import rospy
from moveit_msgs.msg import (
    MoveItErrorCodes,
    PickupAction,
    PickupFeedback,
    PickupResult,
    PlaceAction,
    PlaceFeedback,
    PlaceResult,
)

from ..model.codes import Code
from ..model.errors import ManipulationError, UnknownNameError
from ..model.geometry import matrix_to_quaternion
from ..planning.motion_planner import check_planner
from ..robot.move_group import MoveGroup
from .goal_server import ArmGoals, Goal
from .moveit_actions import has_diff, moveit_server
from .moveit_requests import RequestRefused, end_to, pose_matrix_of, rigid_on_end
from .moveit_service import moveit_code


def _code(code: Code) -> int:
    """MoveIt's code of an action's result (no reachable grasp is a planning failure to MoveIt)."""
    return MoveItErrorCodes.PLANNING_FAILED if code == Code.NO_REACHABLE_GRASP else moveit_code(code)


class MoveItPickPlace:
    """The pickup and place servers over each arm's Action Manager (`stack.arms`), on the arms' lanes."""

    def __init__(self, stack, planning, scene, arms: dict[str, ArmGoals]) -> None:
        self.stack, self.planning, self.scene = stack, planning, scene
        self.arms = arms
        self.pickup = moveit_server(
            "pickup", PickupAction, self.run_pickup, self._lane, PickupResult, PickupFeedback, _code
        )
        self.place = moveit_server("place", PlaceAction, self.run_place, self._lane, PlaceResult, PlaceFeedback, _code)

    def _lane(self, msg) -> ArmGoals:
        lane = self.arms.get(msg.group_name)
        return lane if lane is not None and self._manager(msg.group_name) else ArmGoals("(none)", watch_shutdown=False)

    def _manager(self, group: str):
        arm = self.stack.arms.get(group)
        return arm.actions if arm is not None else None

    def _checked(self, msg, what: str) -> MoveGroup:
        """The group of a pickup or place goal, after the checks every goal of either passes."""
        if self._manager(msg.group_name) is None:
            arms = sorted(g for g in self.stack.arms if self._manager(g) is not None)
            raise RequestRefused(Code.INVALID_GROUP_NAME, f"group {msg.group_name!r} has no actions (arms: {arms})")
        path = msg.path_constraints
        if path.joint_constraints or path.position_constraints or path.orientation_constraints:
            raise RequestRefused(Code.FAILURE, f"{what}: path_constraints are not supported")
        if msg.allowed_touch_objects:
            raise RequestRefused(Code.FAILURE, f"{what}: allowed_touch_objects are not supported")
        if msg.planning_options.plan_only:
            raise RequestRefused(Code.FAILURE, f"{what}: plan_only is not supported (the pick plans as it moves)")
        if msg.planner_id:
            try:
                check_planner(msg.planner_id)
            except UnknownNameError as exc:
                raise RequestRefused(Code.INVALID_GROUP_NAME, f"planner_id: {exc}") from None
            rospy.loginfo("%s: planner_id %s: the skills plan with the node's planner", what, msg.planner_id)
        return self.planning.manager.groups[msg.group_name]

    def _run(self, goal: Goal, kind: str, make, result, feedback) -> None:
        """Checks, the scene diff, then the action: one terminal state."""
        msg = goal.msg

        def end(status: str, code: int, text: str) -> None:
            result.error_code.val = code
            goal.finish(status, result, text)

        try:
            group = self._checked(msg, kind)
            if has_diff(msg.planning_options.planning_scene_diff):
                self.scene.apply(msg.planning_options.planning_scene_diff)
            name, params, chosen = make(msg, group)
        except RequestRefused as refused:
            rospy.logwarn("%s refused: %s", kind, refused.message)
            return end("aborted", _code(refused.code), refused.message)
        except ManipulationError as exc:
            rospy.logwarn("%s refused, nothing changed: %s", kind, exc)
            return end("aborted", MoveItErrorCodes.FAILURE, str(exc))
        outcome = self._manager(msg.group_name).run(
            name, params, goal.cancel, lambda phase: goal.feedback(feedback(state=phase), phase)
        )
        result.trajectory_descriptions = [f"{o.skill}: {o.message}" for o in outcome.skills]
        result.planning_time = outcome.planning_time
        chosen(result, outcome)
        if outcome:
            return end("succeeded", MoveItErrorCodes.SUCCESS, outcome.message)
        status = "preempted" if outcome.code == Code.PREEMPTED else "aborted"
        return end(status, _code(outcome.code), outcome.message)

    # ---- pickup ------------------------------------------------------------------------------
    def run_pickup(self, goal: Goal) -> None:
        self._run(goal, "pickup", self._pickup_params, PickupResult(), PickupFeedback)

    def _pickup_params(self, msg, group: MoveGroup):
        if not msg.possible_grasps:
            raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, "pickup: no possible_grasps")
        order = _by_quality(msg.possible_grasps, [g.grasp_quality for g in msg.possible_grasps], "possible_grasps")
        grasps = []
        for k, where in order:
            g = msg.possible_grasps[k]
            target = self._tip_target(g.grasp_pose, group, where)
            grasps.append(self._place(target, g.pre_grasp_approach, g.post_grasp_retreat, group, where))
        if any(g.grasp_posture.points or g.pre_grasp_posture.points for g in msg.possible_grasps):
            rospy.loginfo("pickup: the gripper skill opens and closes the gripper (postures' joint values not used)")
        params = {
            "object_id": msg.target_name,
            "grasps": grasps,
            "touch_links": list(msg.attached_object_touch_links),
            "support": msg.support_surface_name,
            "gripper_touches_support": bool(msg.allow_gripper_support_collision),
        }

        def chosen(result, outcome) -> None:
            grasp = outcome.grasp.rsplit("grasp", 1)[-1] if outcome.grasp else ""
            if grasp.isdigit():
                result.grasp = msg.possible_grasps[order[int(grasp)][0]]

        return "pick_scene_object", params, chosen

    # ---- place -------------------------------------------------------------------------------
    def run_place(self, goal: Goal) -> None:
        self._run(goal, "place", self._place_params, PlaceResult(), PlaceFeedback)

    def _place_params(self, msg, group: MoveGroup):
        if not msg.place_locations:
            raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, "place: no place_locations")
        state = self.planning.scene.snapshot()
        attached = state.attached.get(msg.attached_object_name)
        if attached is None:
            raise RequestRefused(
                Code.INVALID_OBJECT_NAME, f"place: {msg.attached_object_name!r} is not attached to the robot"
            )
        order = _by_quality(msg.place_locations, [p.quality for p in msg.place_locations], "place_locations")
        places = []
        for k, where in order:
            p = msg.place_locations[k]
            if msg.place_eef:
                target = self._tip_target(p.place_pose, group, where)
            else:  # the object's pose: the end link where the object, as it is held, lies there
                link_to_object = attached.object.pose
                link_to_end = np.linalg.inv(rigid_on_end(group, attached.link, where))
                frames = self.planning.transforms.in_planning_frame
                base = frames(group.config.base_link)
                object_pose = base @ pose_matrix_of(p.place_pose, group.end_link, group, frames, where)
                target = object_pose @ np.linalg.inv(link_to_object) @ link_to_end
            places.append(self._place(target, p.pre_place_approach, p.post_place_retreat, group, where))
        params = {"object_id": msg.attached_object_name, "places": places, "support": msg.support_surface_name}

        def chosen(result, outcome) -> None:
            place = outcome.location.rsplit("place", 1)[-1] if outcome.location else ""
            if place.isdigit():
                result.place_location = msg.place_locations[order[int(place)][0]]

        return "place_scene_object", params, chosen

    # ---- poses -------------------------------------------------------------------------------
    def _tip_target(self, stamped, group: MoveGroup, where: str) -> np.ndarray:
        """The end link's pose in the planning frame for a PoseStamped of the group's tip link."""
        frames = self.planning.transforms.in_planning_frame
        base = frames(group.config.base_link)
        return base @ pose_matrix_of(stamped, group.config.tip_link, group, frames, where)

    def _place(self, target: np.ndarray, approach, retreat, group: MoveGroup, where: str) -> dict:
        """A Place mapping: the end link at `target`, its approach back along the approach direction and its
        leave along the retreat, each its desired distance."""
        return {
            "pose": _seven(target),
            "approach": self._offset(target, approach, -1.0, group, f"{where}: approach"),
            "leave": self._offset(target, retreat, 1.0, group, f"{where}: retreat"),
        }

    def _offset(self, target: np.ndarray, translation, sign: float, group: MoveGroup, where: str) -> list[float]:
        """A GripperTranslation as a pose relative to `target`: `sign` times its distance along its
        direction (in its frame: a link of the arm's end where the end link is at `target`, else TF's)."""
        d = translation.direction.vector
        vector = np.array([d.x, d.y, d.z], dtype=float)
        distance = float(translation.desired_distance)
        if not (np.all(np.isfinite(vector)) and math.isfinite(distance) and distance >= 0):
            raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, f"{where}: direction and distance must be finite")
        if distance == 0.0:
            return [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
        if float(np.linalg.norm(vector)) < 1e-9:
            raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, f"{where}: the direction is zero")
        if translation.min_distance > distance:
            raise RequestRefused(Code.INVALID_GOAL_CONSTRAINTS, f"{where}: min_distance above desired_distance")
        frame = translation.direction.header.frame_id.lstrip("/")
        rotation = self._rotation(frame, target, group, where)
        moved = sign * distance * (rotation @ (vector / np.linalg.norm(vector)))  # in the planning frame
        local = target[:3, :3].T @ moved
        return [*map(float, local), 0.0, 0.0, 0.0, 1.0]

    def _rotation(self, frame: str, target: np.ndarray, group: MoveGroup, where: str) -> np.ndarray:
        """The orientation of `frame` with the end link at `target`: a link rigidly on the end link moves with
        it; any other frame is where it is now."""
        rigid = end_to(group, frame) if frame and frame in group.model.links and frame != group.model.root else None
        if rigid is not None:
            return (target @ rigid)[:3, :3]
        try:
            return self.planning.transforms.in_planning_frame(frame)[:3, :3]
        except ManipulationError as exc:
            raise RequestRefused(Code.FRAME_TRANSFORM_FAILURE, f"{where}: {exc}") from None


def _by_quality(entries, quality: list[float], what: str) -> list[tuple[int, str]]:
    """The entries' indices, best quality first (MoveIt's order), each with its name for messages;
    RequestRefused for one with allowed_touch_objects."""
    order = []
    for k in sorted(range(len(entries)), key=lambda k: -quality[k]):
        where = f"{what}[{k}] ({entries[k].id or 'no id'})"
        if entries[k].allowed_touch_objects:
            raise RequestRefused(Code.FAILURE, f"{where}: allowed_touch_objects are not supported")
        order.append((k, where))
    return order


def _seven(matrix: np.ndarray) -> list[float]:
    """[x, y, z, qx, qy, qz, qw] of a transform."""
    return [*map(float, matrix[:3, 3]), *map(float, matrix_to_quaternion(matrix[:3, :3]))]
