"""The Action Manager on ROS: the pick, place, go_to and execute_action servers of one move group
(`~<group>/...`, one goal of the arm at a time: `goal_server`), and the world model's services
(`~add_boxes`, `~list_objects`, ..., `~reconcile_world_model`)."""

from __future__ import annotations

from collections.abc import Callable

import rospy
from std_srvs.srv import Trigger, TriggerResponse

from manipulation_framework.msg import (
    ActionOutcome,
    ErrorCodes,
    ExecuteActionAction,
    ExecuteActionFeedback,
    ExecuteActionResult,
    GoToAction,
    GoToFeedback,
    GoToResult,
    PickObjectsAction,
    PickObjectsFeedback,
    PickObjectsResult,
    PlaceObjectsAction,
    PlaceObjectsFeedback,
    PlaceObjectsResult,
)
from manipulation_framework.srv import (
    AddBoxes,
    AddBoxesResponse,
    AddObjects,
    AddObjectsResponse,
    AddSlots,
    AddSlotsGroups,
    AddSlotsGroupsResponse,
    AddSlotsResponse,
    ListBoxes,
    ListBoxesResponse,
    ListObjects,
    ListObjectsResponse,
    ListSlotsGroups,
    ListSlotsGroupsResponse,
    ReconcileWorldModel,
    ReconcileWorldModelResponse,
    RemoveNames,
    RemoveNamesResponse,
)

from ..actions.base import ActionResult, disagreement
from ..actions.world_file import boxes_from_list, object_from_dict, slots_from_list, slots_groups_from_list
from ..actions.world_model import WorldModel
from ..actions.world_state import WorldState
from ..model.codes import Code
from ..model.errors import ControlError, InvalidRequestError, ManipulationError
from ..model.names import listed, shown
from ..stack import Stack
from .goal_server import ArmGoals, Goal, GoalServer
from .handlers import guarded, respond, yaml_mapping
from .world_model_messages import box_entry, box_msg, object_entry, object_msg, slot_entry, slots_group_msgs

# action name -> (action type, feedback, result); pick, place and go_to goals carry the action's parameters
SERVERS = {
    "pick": (PickObjectsAction, PickObjectsFeedback, PickObjectsResult),
    "place": (PlaceObjectsAction, PlaceObjectsFeedback, PlaceObjectsResult),
    "go_to": (GoToAction, GoToFeedback, GoToResult),
    "execute_action": (ExecuteActionAction, ExecuteActionFeedback, ExecuteActionResult),
}


def outcome_msg(result: ActionResult) -> ActionOutcome:
    """The ActionOutcome message of an ActionResult."""
    return ActionOutcome(
        code=ErrorCodes(int(result.code)),
        message=result.message,
        status=result.status.value,
        object=result.object,
        object_type=result.object_type,
        box=result.box,
        grasp=result.grasp,
        slot=result.slot,
        location=result.location,
        planning_time=result.planning_time,
        expected_duration=result.expected_duration,
        execution_time=result.actual_duration,
        path_length=result.path_length,
        cost=result.cost,
        skills=[o.skill for o in result.skills],
        holding=result.holding,
        retreat=result.retreat,
    )


def refused(code: Code, message: str) -> ActionOutcome:
    """The outcome of a goal refused (or canceled) before its action ran."""
    status = "preempted" if code is Code.PREEMPTED else "failed"
    return ActionOutcome(code=ErrorCodes(int(code)), message=message, status=status)


def goal_params(goal) -> dict:
    """A typed goal's fields as the action's parameters (lists as lists)."""
    return {
        name: list(v) if isinstance(v, list | tuple) else v for name in goal.__slots__ for v in [getattr(goal, name)]
    }


class ActionsService:
    """One robot's actions and world model on ROS; its goals run one at a time with the arm's other goals."""

    def __init__(
        self, stack: Stack, planning, arms: dict[str, ArmGoals], reset_services: list[str] | None = None
    ) -> None:
        """Every arm's action servers at `~<group>/...` (its goals one at a time with its `arms` entry's
        other goals) and the world model's services, once."""
        self.managers = {g: a.actions for g, a in stack.arms.items() if a.actions is not None}
        self.first = next(iter(self.managers))
        self.reset_services = list(reset_services or [])  # Trigger services reset with the world model
        self.world: WorldModel = stack.world
        self.initial, self.types = stack.initial, dict(stack.types)
        self.frames, self.frame = planning.frames.in_planning_frame, stack.scene.frame
        self.servers = {
            (group, name): GoalServer(
                f"~{group}/{name}",
                kind,
                lambda goal, g=group, n=name: self._execute(g, n, goal),
                arms[group],
                lambda code, message, r=result: r(refused(code, message)),
                lambda text, f=feedback, n=name: f(n, text),
            )
            for group in self.managers
            for name, (kind, feedback, result) in SERVERS.items()
        }
        services = [
            ("add_boxes", AddBoxes, self.add_boxes),
            ("remove_boxes", RemoveNames, self._remove("box", self.world.remove_boxes)),
            ("list_boxes", ListBoxes, self.list_boxes),
            ("reset_boxes", Trigger, self._reset("every box emptied", self.world.reset_boxes)),
            ("add_objects", AddObjects, self.add_objects),
            ("remove_objects", RemoveNames, self._remove("object", self.world.remove_objects)),
            ("list_objects", ListObjects, self.list_objects),
            ("add_slots_groups", AddSlotsGroups, self.add_slots_groups),
            ("remove_slots_groups", RemoveNames, self._remove("slots group", self.world.remove_slots_groups)),
            ("list_slots_groups", ListSlotsGroups, self.list_slots_groups),
            ("add_slots", AddSlots, self.add_slots),
            ("remove_slots", RemoveNames, self._remove("slot", self.world.remove_slots)),
            ("reset_slots", Trigger, self._reset("every slot emptied", self.world.reset_slots)),
            (
                "remove_object_from_slot",
                RemoveNames,
                self._remove("object taken from its slot", self.world.remove_objects_from_slots),
            ),
            (
                "reset_world_model",
                Trigger,
                self._reset("the configured initial world model restored", self.reset_world_model),
            ),
            ("reconcile_world_model", ReconcileWorldModel, self.reconcile),
        ]
        self._services = [
            rospy.Service("~" + name, kind, guarded(name, handler, kind._response_class))
            for name, kind, handler in services
        ]
        for group, manager in self.managers.items():
            mismatch = disagreement(manager.context)
            if mismatch is not None:
                rospy.logwarn("planning_server: %s: the world model and the cell disagree: %s", group, mismatch)

    # ---- actions ---------------------------------------------------------------------------
    def _execute(self, group: str, name: str, goal: Goal) -> None:
        """One goal: the action run to its one result (a cancel stops it), feedback per phase."""
        _, feedback_type, result_type = SERVERS[name]
        msg = goal.msg
        if name == "execute_action":
            action, params = msg.name, yaml_mapping(msg.parameters)
        else:
            action, params = name, goal_params(msg)
        if params is None:
            message = (
                f"execute_action {shown(msg.name)}: parameters must be a YAML mapping, got {shown(msg.parameters)}"
            )
            goal.finish("failed", result_type(refused(Code.INVALID_REQUEST, message)), message)
            return
        result = self.managers[group].run(
            action, params, goal.cancel, lambda phase: goal.feedback(feedback_type(action, phase), phase)
        )
        if not result and result.code is not Code.PREEMPTED:
            rospy.logwarn("%s: %s", action, result.message)
        goal.finish(result.status.value, result_type(outcome_msg(result)), result.message)

    def reconcile(self, req) -> ReconcileWorldModelResponse:
        """The world model told what the gripper holds (after a WORLD_MODEL_MISMATCH)."""

        def run() -> str:
            manager = self.managers.get(req.group or self.first)
            if manager is None:
                raise InvalidRequestError(
                    f"reconcile_world_model: {shown(req.group)} is not an arm with actions ({listed(self.managers)})"
                )
            return manager.reconcile(req.held)

        return respond(ReconcileWorldModelResponse(), run)

    # ---- world model -----------------------------------------------------------------------
    def _remove(self, what: str, remove: Callable[[list[str]], WorldState]) -> Callable:
        def handler(req) -> RemoveNamesResponse:
            def run() -> str:
                remove(list(req.names))
                return f"{what}: {listed(req.names)}"

            return respond(RemoveNamesResponse(), run)

        return handler

    def reset_world_model(self) -> WorldState:
        """The initial world model restored, after each of `reset_services` (the simulated cell's world)
        answered; the first that does not leaves the world model as it was."""
        for name in self.reset_services:
            try:
                rospy.wait_for_service(name, timeout=2.0)
                answer = rospy.ServiceProxy(name, Trigger)()
            except (rospy.ROSException, rospy.ServiceException) as exc:
                raise ControlError(
                    f"reset_world_model: {name} did not answer ({exc}); the world model is unchanged"
                ) from None
            if not answer.success:
                raise ControlError(f"reset_world_model: {name} refused: {answer.message}; the world model is unchanged")
        return self.world.reset(self.initial)

    def _reset(self, message: str, reset: Callable[[], WorldState]) -> Callable:
        def handler(req) -> TriggerResponse:
            try:
                reset()
            except ManipulationError as exc:
                return TriggerResponse(False, str(exc))
            return TriggerResponse(True, message)

        return handler

    def add_boxes(self, req) -> AddBoxesResponse:
        """All boxes or none (empty; objects come with add_objects)."""

        def run() -> str:
            entries = [box_entry(b, f"boxes[{i}] ({shown(b.name)})") for i, b in enumerate(req.boxes)]
            boxes = boxes_from_list(entries, "boxes")
            self.world.add_boxes(boxes.values())
            return f"added {len(boxes)} box(es): {listed(boxes)}"

        return respond(AddBoxesResponse(), run)

    def add_objects(self, req) -> AddObjectsResponse:
        """All objects into the box, or none; shapes and grasps left empty come from their type."""

        def run() -> str:
            states = []
            for i, o in enumerate(req.objects):
                where = f"objects[{i}] ({shown(o.name)})"
                states.append(object_from_dict(object_entry(o, req.box_name, self.frames, where), self.types, where))
            self.world.add_objects(req.box_name, [(s.object, s.pose) for s in states])
            return (
                f"added {len(states)} object(s) to box {shown(req.box_name)}: {listed(s.object.name for s in states)}"
            )

        return respond(AddObjectsResponse(), run)

    def add_slots_groups(self, req) -> AddSlotsGroupsResponse:
        """All groups with their slots, or none."""

        def run() -> str:
            entries = [
                {"name": g.name, "slots": [slot_entry(s, f"groups[{i}].slots[{k}]") for k, s in enumerate(g.slots)]}
                for i, g in enumerate(req.groups)
            ]
            groups, slots = slots_groups_from_list(entries, "groups")
            self.world.add_slots_groups({g: [slots[s].slot for s in names] for g, names in groups.items()})
            return f"added {len(groups)} slots group(s): {listed(groups)}"

        return respond(AddSlotsGroupsResponse(), run)

    def add_slots(self, req) -> AddSlotsResponse:
        """All slots into the group, or none."""

        def run() -> str:
            slots = slots_from_list([slot_entry(s, f"slots[{i}]") for i, s in enumerate(req.slots)], "slots")
            self.world.add_slots(req.group_name, slots)
            return f"added {len(slots)} slot(s) to {shown(req.group_name)}: {listed(s.name for s in slots)}"

        return respond(AddSlotsResponse(), run)

    def list_boxes(self, req) -> ListBoxesResponse:
        """Every box with the objects in it now."""
        state = self.world.snapshot()
        return ListBoxesResponse([box_msg(b, state, self.frame) for _, b in sorted(state.boxes.items())])

    def list_objects(self, req) -> ListObjectsResponse:
        """Every object of the world model and where it is (its `place`)."""
        state = self.world.snapshot()
        return ListObjectsResponse([object_msg(o, self.frame) for _, o in sorted(state.objects.items())])

    def list_slots_groups(self, req) -> ListSlotsGroupsResponse:
        """Every slots group, its slots and what they hold."""
        return ListSlotsGroupsResponse(slots_group_msgs(self.world.snapshot()))
