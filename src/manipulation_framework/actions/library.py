"""The framework's actions: pick, place and go_to (the first paper's three), registered by name."""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from ..model.codes import Code
from ..model.errors import WorldModelError
from ..model.names import check_names, listed, shown
from ..model.world import Phase
from ..skills.base import SkillStatus
from .base import ACTIONS, Action
from .world_sync import grasp_name, slot_name

log = logging.getLogger(__name__)


def _leave(action: Action, location: str, solution: int, controller_id: str) -> None:
    """The straight line out to `location`'s leave pose, from the IK solution the action went in by."""
    action.skill(
        "returning to the approach",
        "move_to",
        location=location,
        phase="leave",
        cartesian=True,
        solution=solution,
        configuration=_configuration(action, controller_id, "leave"),
    )


def _configuration(action: Action, given: str, phase: str) -> str | None:
    """The configuration of a phase: the goal's, else the actions config's, else the skill's default."""
    return given or action.context.config.configurations.get(phase) or None


def _gripper(action: Action, property_id: str, default: str) -> dict:
    """The gripper skill's parameters of a gripper property (by id)."""
    properties = action.context.config.gripper_properties
    pid = property_id or default
    if pid not in properties:
        raise WorldModelError(
            Code.INVALID_REQUEST, f"unknown gripper property {shown(pid)} (known: {listed(sorted(properties))})"
        )
    return dict(properties[pid])


@contextmanager
def _allowed(action: Action, pairs: Iterable[tuple[str, str]]) -> Iterator[None]:
    """Contact between the pairs allowed in the scene while the block runs (checked again after)."""
    scene, pairs = action.context.scene, list(pairs)
    scene.edit([scene.allowing(pairs)])
    try:
        yield
    finally:
        scene.edit([scene.allowing(pairs, allowed=False)])


def _contact_pairs(action: Action, obj: str, support: str) -> list[tuple[str, str]]:
    """The gripper's links and the object, and the object and what it rests on (as MoveIt's
    support surface): the contacts a grasp or a release makes on purpose."""
    links = action.context.config.links
    support = support or action.context.config.support
    return [(link, obj) for link in (*links.touch, links.link)] + ([(obj, support)] if support else [])


@ACTIONS.register("pick")
class Pick(Action):
    """Picks the best reachable of the candidate objects (by name or type, from any or the named boxes):
    open, to the approach of the best grasp of all, a straight line in, close (stalled on it: held),
    attached in the scene and out of its box, a straight line out."""

    name = "pick"

    @dataclass(frozen=True)
    class Params:
        object_names: list[str] = field(default_factory=list)
        object_types: list[str] = field(default_factory=list)
        box_names: list[str] = field(default_factory=list)
        approach_loc_ctrl_id: str = ""
        to_loc_ctrl_id: str = ""
        leave_loc_ctrl_id: str = ""
        tool_id: str = ""
        property_pre_exec_id: str = ""
        property_exec_id: str = ""
        property_post_exec_id: str = ""

    def candidates(self) -> list[str]:
        """The grasp locations of the objects that may be picked (checked against the world model)."""
        p, world = self.params, self.context.world.snapshot()
        held = world.held()
        if held is not None:
            raise WorldModelError(Code.ALREADY_HOLDING, f"the gripper already holds {shown(held.object.name)}")
        names = check_names(list(p.object_names), "object name")
        types = check_names(list(p.object_types), "object type")
        boxes = check_names(list(p.box_names), "box name")
        for box in boxes:
            if box not in world.boxes:
                raise WorldModelError(
                    Code.UNKNOWN_BOX, f"unknown box {shown(box)} (boxes: {listed(sorted(world.boxes))})"
                )
        for name in names:
            if name not in world.objects:
                raise WorldModelError(
                    Code.INVALID_OBJECT_NAME, f"unknown object {shown(name)} (objects: {listed(sorted(world.objects))})"
                )
        known_types = {o.object.type for o in world.objects.values()}
        for kind in types:
            if kind not in known_types:
                raise WorldModelError(
                    Code.NO_OBJECTS_FOUND, f"no object of type {shown(kind)} (types: {listed(sorted(known_types))})"
                )
        objects = [
            o
            for n, o in sorted(world.objects.items())
            if o.box
            and (not boxes or o.box in boxes)
            and ((not names and not types) or n in names or o.object.type in types)
        ]
        if not objects:
            where = f" in {listed(boxes)}" if boxes else " in a box"
            what = listed(names + types) if names or types else "anything"
            raise WorldModelError(Code.NO_OBJECTS_FOUND, f"no object{where} matches {what}")
        tool = p.tool_id or self.context.config.tool_id
        stored = set(self.context.locations.names())
        grasps = [
            grasp_name(o.object.name, k)
            for o in objects
            for k, g in enumerate(o.object.grasps)
            if g.tool_name == tool and grasp_name(o.object.name, k) in stored
        ]
        if not grasps:
            raise WorldModelError(
                Code.NO_REACHABLE_GRASP,
                f"none of {listed(o.object.name for o in objects)} has a reachable grasp for tool {shown(tool)}",
            )
        return grasps

    def execute(self) -> str:
        p, ctx = self.params, self.context
        grasps = self.candidates()
        self.skill("opening the gripper", "gripper", **_gripper(self, p.property_pre_exec_id, "open"))
        chosen, k = SELECTIONS[ctx.config.grasp_selection](self, grasps)
        obj = chosen.rsplit("/grasp", 1)[0]
        state = ctx.world.snapshot().objects[obj]
        self.fields.update(object=obj, object_type=state.object.type, box=state.box, grasp=chosen)
        self.skill(
            "going to the approach",
            "move_to",
            location=[chosen],
            phase="approach",
            solution=k,
            configuration=_configuration(self, p.approach_loc_ctrl_id, "approach"),
        )
        # the fingers close around it; it rests on its support
        with _allowed(self, _contact_pairs(self, obj, self._support(obj))):
            self.skill(
                "approaching the grasp",
                "move_to",
                location=chosen,
                phase="pose",
                cartesian=True,
                solution=k,
                configuration=_configuration(self, p.to_loc_ctrl_id, "to"),
            )
            closed = self.skill("grasping", "gripper", **_gripper(self, p.property_exec_id, "close"))
            if not closed.data.get("stalled"):  # nothing between the fingers: back out, empty-handed
                self.skill("opening after a missed grasp", "gripper", **_gripper(self, p.property_pre_exec_id, "open"))
                self.skill("backing out", "move_to", location=chosen, phase="leave", cartesian=True, solution=k)
                raise WorldModelError(
                    Code.GRASP_FAILED,
                    f"the gripper closed on nothing at {shown(chosen)}: {shown(obj)} is not where the world model "
                    "has it (the world model is unchanged)",
                )
            ctx.skills.context.sync_scene()  # attached where the robot holds it now
            ctx.world.take(obj)  # held from now on: attached in the scene, out of its box
            _leave(self, chosen, k, p.leave_loc_ctrl_id)
        if p.property_post_exec_id:
            self.skill("after the pick", "gripper", **_gripper(self, p.property_post_exec_id, ""))
        return f"picked {obj!r} from box {self.fields['box']!r} at {chosen!r}"

    def _support(self, obj: str) -> str:
        world = self.context.world.snapshot()
        return world.boxes[world.objects[obj].box].support

    def usable(self, candidates: list[str], tried: set[tuple[str, int]]) -> tuple[str, int] | None:
        """The grasp and IK solution of the cheapest plan to the candidates' approaches whose straight
        line in is free (checked before the arm moves: from some IK branches the line hits the arm or
        the table), or None; planning only."""
        ctx = self.context
        group = ctx.config.group
        self.phase = "choosing the grasp"
        self.feedback(self.phase)
        ctx.skills.context.sync_scene()  # plans start where the robot is
        for _ in range(LINE_CHECKS):
            t0 = time.perf_counter()
            plan = ctx.locations.plan_to(group, candidates, Phase.APPROACH, exclude=tried)
            if not plan.result:
                self.planning_time += time.perf_counter() - t0
                log.info("pick: no plan to the approaches of %s: %s", listed(candidates), plan.result.message)
                return None
            obj = plan.location.rsplit("/grasp", 1)[0]
            with _allowed(self, _contact_pairs(self, obj, self._support(obj))):
                end = plan.result.path[-1]
                line = ctx.locations.plan_to(
                    group, [plan.location], Phase.POSE, end, cartesian=True, solution=plan.solution
                )
            self.planning_time += time.perf_counter() - t0
            if line.result:
                return plan.location, plan.solution
            tried.add((plan.location, plan.solution))
            log.info(
                "pick: no straight line into %s from solution %d (%s); excluded",
                plan.location,
                plan.solution,
                line.result.message,
            )
        return None

    def cleanup(self, status: SkillStatus) -> None:
        if status is not SkillStatus.SUCCEEDED and self.fields.get("object"):
            held = self.context.world.snapshot().held()
            if held is None:  # not taken: open again, so the next pick starts open
                self.context.skills.run("gripper", {"action": "open"})


LINE_CHECKS = 12  # approaches a pick plans (and straight lines in it checks) before it gives up


def _best_grasp(action: Pick, grasps: list[str]) -> tuple[str, int]:
    """The cheapest of all grasps of all candidates (the Locations Manager plans to all at once)."""
    found = action.usable(grasps, set())
    if found is None:
        raise WorldModelError(Code.NO_REACHABLE_GRASP, f"no grasp of {listed(grasps)} has a plan and a free line in")
    return found


def _first_grasp(action: Pick, grasps: list[str]) -> tuple[str, int]:
    """The first grasp, in order, that a plan reaches with a free line in (the common baseline)."""
    tried: set[tuple[str, int]] = set()
    for name in grasps:
        found = action.usable([name], tried)
        if found is not None:
            return found
    raise WorldModelError(Code.NO_REACHABLE_GRASP, f"no grasp of {listed(grasps)} has a plan and a free line in")


SELECTIONS = {"best": _best_grasp, "first": _first_grasp}  # ActionsConfig.grasp_selection


@ACTIONS.register("place")
class Place(Action):
    """Places the held object into the best reachable free slot of the named groups (or slots): to the
    approach, a straight line down, open, detached into the world at the slot and counted, out."""

    name = "place"

    @dataclass(frozen=True)
    class Params:
        object_name: str = ""  # the held object (empty: whatever is held)
        slots_group_names: list[str] = field(default_factory=list)
        slot_names: list[str] = field(default_factory=list)
        approach_loc_ctrl_id: str = ""
        to_loc_ctrl_id: str = ""
        leave_loc_ctrl_id: str = ""
        tool_id: str = ""
        property_pre_exec_id: str = ""
        property_exec_id: str = ""
        property_post_exec_id: str = ""

    def candidates(self) -> tuple[str, list[str]]:
        """The held object and the locations of the free slots it may go to."""
        p, world = self.params, self.context.world.snapshot()
        held = world.held()
        if held is None:
            raise WorldModelError(Code.NOTHING_HELD, "the gripper holds nothing to place")
        if p.object_name and p.object_name != held.object.name:
            raise WorldModelError(
                Code.NOTHING_HELD, f"the gripper holds {shown(held.object.name)}, not {shown(p.object_name)}"
            )
        groups = check_names(list(p.slots_group_names), "slots group name")
        named = check_names(list(p.slot_names), "slot name")
        if not groups and not named:
            raise WorldModelError(Code.INVALID_REQUEST, "place: give slots_group_names or slot_names")
        slots = []
        for group in groups:
            if group not in world.groups:
                raise WorldModelError(
                    Code.UNKNOWN_SLOT, f"unknown slots group {shown(group)} (groups: {listed(sorted(world.groups))})"
                )
            slots += list(world.groups[group])
        for slot in named:
            if slot not in world.slots:
                raise WorldModelError(
                    Code.UNKNOWN_SLOT, f"unknown slot {shown(slot)} (slots: {listed(sorted(world.slots))})"
                )
            slots.append(slot)
        free = [s for s in dict.fromkeys(slots) if world.slots[s].free]
        if not free:
            raise WorldModelError(Code.FULL, f"every slot of {listed(groups + named)} is full")
        stored = set(self.context.locations.names())
        reachable = [slot_name(s) for s in free if slot_name(s) in stored]
        if not reachable:
            raise WorldModelError(Code.NO_IK_SOLUTION, f"no free slot of {listed(free)} is reachable")
        return held.object.name, reachable

    def execute(self) -> str:
        p, ctx = self.params, self.context
        obj, slots = self.candidates()
        self.fields.update(object=obj, object_type=ctx.world.snapshot().objects[obj].object.type)
        approach = self.skill(
            "going to the approach",
            "move_to",
            location=slots,
            phase="approach",
            configuration=_configuration(self, p.approach_loc_ctrl_id, "approach"),
        )
        chosen, k = approach.data["location"], approach.data["solution"]
        slot = chosen.removeprefix("slot/")
        self.fields["slot"] = slot
        support = ctx.world.snapshot().slots[slot].slot.support
        with _allowed(self, _contact_pairs(self, obj, support)):
            self.skill(
                "going to the release",
                "move_to",
                location=chosen,
                phase="pose",
                cartesian=True,
                solution=k,
                configuration=_configuration(self, p.to_loc_ctrl_id, "to"),
            )
            self.skill("releasing", "gripper", **_gripper(self, p.property_exec_id, "open"))
            ctx.skills.context.sync_scene()  # released where the robot holds it now
            attached = ctx.scene.snapshot().attached[obj]
            pose = ctx.scene.frame_pose(attached.link) @ attached.object.pose
            ctx.world.put(obj, slot, pose)  # in the slot from now on (counted; an infinite slot lets it go)
            _leave(self, chosen, k, p.leave_loc_ctrl_id)
        return f"placed {obj!r} in slot {slot!r}"


@ACTIONS.register("go_to")
class GoTo(Action):
    """Goes to the best reachable of some locations (or `home`, the configured joints), then,
    optionally, commands a tool there (tool_id and property_exec_id)."""

    name = "go_to"

    @dataclass(frozen=True)
    class Params:
        location_names: list[str] = field(default_factory=list)
        to_loc_ctrl_id: str = ""
        tool_id: str = ""
        property_exec_id: str = ""

    def execute(self) -> str:
        p, ctx = self.params, self.context
        names = check_names(list(p.location_names), "location name")
        if not names:
            raise WorldModelError(Code.INVALID_REQUEST, "go_to: no location names given")
        configuration = _configuration(self, p.to_loc_ctrl_id, "to")
        if names == ["home"] and "home" not in ctx.locations.names():
            if ctx.config.home is None:
                raise WorldModelError(Code.UNKNOWN_NAME, "go_to home: no home configured (actions.home)")
            self.skill("going home", "move_joints", joints=list(ctx.config.home), configuration=configuration)
            self.fields["location"] = "home"
        else:
            outcome = self.skill("going to the location", "move_to", location=names, configuration=configuration)
            self.fields["location"] = outcome.data["location"]
        if p.tool_id:
            self.skill("tool", "tool", tool_id=p.tool_id, action="start", property_id=p.property_exec_id)
        return f"at {self.fields['location']!r}" + (f", tool {p.tool_id!r} started" if p.tool_id else "")
