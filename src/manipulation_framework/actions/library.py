"""The framework's actions: pick, place and go_to (the first paper's three), registered by name."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from ..model.codes import Code
from ..model.errors import CodedError
from ..model.names import check_names, listed, shown
from ..model.world_model import Phase
from ..skills.base import SkillStatus
from .base import ACTIONS, Action, allowing, disagreement
from .world_state import Retreat
from .world_sync import grasp_name, slot_name

log = logging.getLogger(__name__)


def leave_line(action: Action, location: str, solution: int, controller_id: str) -> None:
    """The straight line out to `location`'s leave pose, from the IK solution the action went in by."""
    action.skill(
        "returning to the approach",
        "move_to",
        location=location,
        phase="leave",
        cartesian=True,
        solution=solution,
        configuration=configuration_of(action, controller_id, "leave"),
    )


def configuration_of(action: Action, given: str, phase: str) -> str | None:
    """The configuration of a phase: the goal's, else the actions config's, else the skill's default."""
    return given or action.context.config.configurations.get(phase) or None


def gripper_params(action: Action, property_id: str, default: str) -> dict:
    """The gripper skill's parameters of a gripper property (by id)."""
    properties = action.context.config.gripper_properties
    pid = property_id or default
    if pid not in properties:
        raise CodedError(
            Code.INVALID_REQUEST, f"unknown gripper property {shown(pid)} (known: {listed(sorted(properties))})"
        )
    return dict(properties[pid])


def grasped(action: Action, location: str, solution: int, out: Callable, properties: tuple[str, str], missed: str):
    """The gripper closed at `location` (`properties`: the close and open gripper properties); with nothing
    between the fingers it opens again, backs out along the leave line, calls `out` and raises GRASP_FAILED
    saying `missed`."""
    closed = action.skill("grasping", "gripper", **gripper_params(action, properties[0], "close"))
    if not closed.data.get("stalled"):
        action.skill("opening after a missed grasp", "gripper", **gripper_params(action, properties[1], "open"))
        action.skill("backing out", "move_to", location=location, phase="leave", cartesian=True, solution=solution)
        out()
        raise CodedError(Code.GRASP_FAILED, f"the gripper closed on nothing at {shown(location)}: {missed}")
    return closed


@contextmanager
def in_contact(action: Action, location: str, solution: int, pairs: list[tuple[str, str]]) -> Iterator[Callable]:
    """The arm goes into contact at `location` (a grasp's or a slot's straight lines): the pairs allowed while
    the block runs; until the block calls the function it is given (once out again), a stop leaves a
    retreat in the world model, which the next action makes first."""
    world, gripper = action.context.world, action.context.gripper
    world.set_retreat(Retreat(location, solution, tuple(pairs), gripper))
    with allowing(action.context.scene, pairs):
        yield lambda: world.set_retreat(None, gripper)


def contact_pairs(action: Action, obj: str, support: str) -> list[tuple[str, str]]:
    """The gripper's links and the object, and the object and what it rests on (as MoveIt's
    support surface): the contacts a grasp or a release makes on purpose."""
    links = action.context.config.links
    support = support or action.context.config.support
    return [(link, obj) for link in (*links.touch, links.link)] + ([(obj, support)] if support else [])


@ACTIONS.register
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
        """The grasp locations of the objects that may be picked (checked against the world model): objects
        named wherever they lie (a box, or alone in a single slot), else objects of the types (or any) in
        the boxes, or in the boxes and slots `box_names` names."""
        p, world = self.params, self.context.world.snapshot()
        held = world.held(self.context.gripper)
        if held is not None:
            raise CodedError(Code.ALREADY_HOLDING, f"the gripper already holds {shown(held.object.name)}")
        names = check_names(list(p.object_names), "object name")
        types = check_names(list(p.object_types), "object type")
        boxes = check_names(list(p.box_names), "box name")
        for box in boxes:
            if box not in world.boxes and box not in world.slots:
                raise CodedError(
                    Code.UNKNOWN_BOX,
                    f"unknown box {shown(box)} (boxes: {listed(sorted(world.boxes))}; a slot may be named too: "
                    f"{listed(sorted(world.slots))})",
                )
        for name in names:
            if name not in world.objects:
                raise CodedError(
                    Code.INVALID_OBJECT_NAME,
                    f"unknown object {shown(name)}: {world.where(name)} (objects: {listed(sorted(world.objects))})",
                )
        known_types = {o.object.type for o in world.objects.values()}
        for kind in types:
            if kind not in known_types:
                raise CodedError(
                    Code.NO_OBJECTS_FOUND, f"no object of type {shown(kind)} (types: {listed(sorted(known_types))})"
                )
        matching = [
            (n, o)
            for n, o in sorted(world.objects.items())
            if (not names and not types) or n in names or o.object.type in types
        ]

        def wanted(name: str, o) -> bool:  # by name: wherever it lies; else in a box, or a slot named as one
            if not world.pickable(o):
                return False
            return (o.box or o.slot) in boxes if boxes else bool(o.box) or name in names

        objects = [o for n, o in matching if wanted(n, o)]
        if not objects:
            where = f" in {listed(boxes)}" if boxes else " in a box"
            what = listed(names + types) if names or types else "anything"
            elsewhere = [o for _, o in matching if not o.held]
            if elsewhere:
                where += " (" + ", ".join(f"{shown(o.object.name)} lies in {_place(world, o)}" for o in elsewhere) + ")"
            raise CodedError(Code.NO_OBJECTS_FOUND, f"no object{where} matches {what}")
        tool = p.tool_id or self.context.config.tool_id
        stored = set(self.context.locations.names())
        grasps = [
            grasp_name(o.object.name, k)
            for o in objects
            for k, g in enumerate(o.object.grasps)
            if g.tool_name == tool and grasp_name(o.object.name, k) in stored
        ]
        if not grasps:
            raise CodedError(
                Code.NO_REACHABLE_GRASP,
                f"none of {listed(o.object.name for o in objects)} has a reachable grasp for tool {shown(tool)}",
            )
        return grasps

    def prepare(self) -> None:
        p = self.params
        for pid, default in ((p.property_pre_exec_id, "open"), (p.property_exec_id, "close")):
            gripper_params(self, pid, default)  # an unknown property is refused before anything moves
        if p.property_post_exec_id:
            gripper_params(self, p.property_post_exec_id, "")
        self.grasps = self.candidates()

    def execute(self) -> str:
        p, ctx = self.params, self.context
        self.skill("opening the gripper", "gripper", **gripper_params(self, p.property_pre_exec_id, "open"))
        chosen, k = SELECTIONS[ctx.config.grasp_selection](self, self.grasps)
        obj = chosen.rsplit("/grasp", 1)[0]
        state = ctx.world.snapshot().objects[obj]
        source = f"box {state.box!r}" if state.box else f"slot {state.slot!r}"
        self.fields.update(object=obj, object_type=state.object.type, box=state.box, grasp=chosen)
        self.skill(
            "going to the approach",
            "move_to",
            location=[chosen],
            phase="approach",
            solution=k,
            configuration=configuration_of(self, p.approach_loc_ctrl_id, "approach"),
        )
        # the fingers close around it; it rests on its support until it is out
        with in_contact(self, chosen, k, contact_pairs(self, obj, self._support(obj))) as out:
            self.skill(
                "approaching the grasp",
                "move_to",
                location=chosen,
                phase="pose",
                cartesian=True,
                solution=k,
                configuration=configuration_of(self, p.to_loc_ctrl_id, "to"),
            )
            missed = f"{shown(obj)} is not where the world model has it (the world model is unchanged)"
            closed = grasped(self, chosen, k, out, (p.property_exec_id, p.property_pre_exec_id), missed)
            ctx.skills.context.sync_scene()  # attached where the robot holds it now
            ctx.world.take(
                obj, closed.data.get("position"), ctx.gripper
            )  # held from now on: attached, out of its box or slot
            leave_line(self, chosen, k, p.leave_loc_ctrl_id)
            out()
        if p.property_post_exec_id:
            self.skill("after the pick", "gripper", **gripper_params(self, p.property_post_exec_id, ""))
        return f"picked {obj!r} from {source} at {chosen!r}"

    def _support(self, obj: str) -> str:
        world = self.context.world.snapshot()
        o = world.objects[obj]
        return world.boxes[o.box].support if o.box else world.slots[o.slot].slot.support

    def usable(self, candidates: list[str], tried: set[tuple[str, int]]) -> tuple[str, int] | None:
        """The grasp and IK solution of the cheapest plan to the candidates' approaches whose straight line
        in is free, or None (`usable_approach`)."""

        def pairs(location: str) -> list[tuple[str, str]]:
            obj = location.rsplit("/grasp", 1)[0]
            return contact_pairs(self, obj, self._support(obj))

        return usable_approach(self, candidates, tried, pairs)

    def cleanup(self, status: SkillStatus) -> None:
        if status is not SkillStatus.SUCCEEDED and self.fields.get("object"):
            held = self.context.held()
            if held is None:  # not taken: open again, so the next pick starts open
                self.context.skills.run("gripper", {"action": "open"})


LINE_CHECKS = 12  # approaches a pick plans (and straight lines in it checks) before it gives up


def usable_approach(
    action: Action, candidates: list[str], tried: set[tuple[str, int]], pairs: Callable[[str], list[tuple[str, str]]]
) -> tuple[str, int] | None:
    """The location and IK solution of the cheapest plan to the candidates' approaches whose straight line
    in is free with `pairs(location)` allowed (checked before the arm moves: from some IK branches the line
    hits the arm or the table), or None; planning only."""
    ctx = action.context
    group = ctx.config.group
    action.phase = "choosing the grasp"
    action.feedback(action.phase)
    ctx.skills.context.sync_scene()  # plans start where the robot is
    for _ in range(LINE_CHECKS):
        t0 = time.perf_counter()
        plan = ctx.locations.plan_to(group, candidates, Phase.APPROACH, exclude=tried)
        if not plan.result:
            action.planning_time += time.perf_counter() - t0
            log.info("%s: no plan to the approaches of %s: %s", action.name, listed(candidates), plan.result.message)
            return None
        with allowing(ctx.scene, pairs(plan.location)):
            end = plan.result.path[-1]
            line = ctx.locations.plan_to(
                group, [plan.location], Phase.POSE, end, cartesian=True, solution=plan.solution
            )
        action.planning_time += time.perf_counter() - t0
        if line.result:
            return plan.location, plan.solution
        tried.add((plan.location, plan.solution))
        log.info(
            "%s: no straight line into %s from solution %d (%s); excluded",
            action.name,
            plan.location,
            plan.solution,
            line.result.message,
        )
    return None


def _best_grasp(action: Pick, grasps: list[str]) -> tuple[str, int]:
    """The cheapest of all grasps of all candidates (the Locations Manager plans to all at once)."""
    found = action.usable(grasps, set())
    if found is None:
        raise CodedError(Code.NO_REACHABLE_GRASP, f"no grasp of {listed(grasps)} has a plan and a free line in")
    return found


def _first_grasp(action: Pick, grasps: list[str]) -> tuple[str, int]:
    """The first grasp, in order, that a plan reaches with a free line in (the common baseline)."""
    tried: set[tuple[str, int]] = set()
    for name in grasps:
        found = action.usable([name], tried)
        if found is not None:
            return found
    raise CodedError(Code.NO_REACHABLE_GRASP, f"no grasp of {listed(grasps)} has a plan and a free line in")


SELECTIONS = {"best": _best_grasp, "first": _first_grasp}  # ActionsConfig.grasp_selection


@ACTIONS.register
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
        held = world.held(self.context.gripper)
        if held is None:
            raise CodedError(Code.NOTHING_HELD, "the gripper holds nothing to place")
        if p.object_name and p.object_name != held.object.name:
            raise CodedError(
                Code.NOTHING_HELD, f"the gripper holds {shown(held.object.name)}, not {shown(p.object_name)}"
            )
        self.fields.update(object=held.object.name, object_type=held.object.type)  # named by every result
        groups = check_names(list(p.slots_group_names), "slots group name")
        named = check_names(list(p.slot_names), "slot name")
        if not groups and not named:
            raise CodedError(Code.INVALID_REQUEST, "place: give slots_group_names or slot_names")
        slots = []
        for group in groups:
            if group not in world.groups:
                raise CodedError(
                    Code.UNKNOWN_SLOT, f"unknown slots group {shown(group)} (groups: {listed(sorted(world.groups))})"
                )
            slots += list(world.groups[group])
        for slot in named:
            if slot not in world.slots:
                raise CodedError(
                    Code.UNKNOWN_SLOT, f"unknown slot {shown(slot)} (slots: {listed(sorted(world.slots))})"
                )
            slots.append(slot)
        free = [s for s in dict.fromkeys(slots) if world.slots[s].free]
        if not free:
            self.fields.update(slot=", ".join(groups + named))
            raise CodedError(Code.FULL, f"every slot of {listed(groups + named)} is full")
        stored = set(self.context.locations.names())
        reachable = [slot_name(s) for s in free if slot_name(s) in stored]
        if not reachable:
            raise CodedError(Code.NO_IK_SOLUTION, f"no free slot of {listed(free)} is reachable")
        return held.object.name, reachable

    def prepare(self) -> None:
        gripper_params(self, self.params.property_exec_id, "open")  # an unknown property is refused before moving
        self.held, self.slots = self.candidates()

    def execute(self) -> str:
        p, ctx = self.params, self.context
        obj, slots = self.held, self.slots
        self.fields.update(object=obj, object_type=ctx.world.snapshot().objects[obj].object.type)
        approach = self.skill(
            "going to the approach",
            "move_to",
            location=slots,
            phase="approach",
            configuration=configuration_of(self, p.approach_loc_ctrl_id, "approach"),
        )
        chosen, k = approach.data["location"], approach.data["solution"]
        slot = chosen.removeprefix("slot/")
        self.fields["slot"] = slot
        support = ctx.world.snapshot().slots[slot].slot.support
        with in_contact(self, chosen, k, contact_pairs(self, obj, support)) as out:
            self.skill(
                "going to the release",
                "move_to",
                location=chosen,
                phase="pose",
                cartesian=True,
                solution=k,
                configuration=configuration_of(self, p.to_loc_ctrl_id, "to"),
            )
            mismatch = disagreement(ctx)
            if mismatch is not None:  # lost on the way: nothing to release
                raise CodedError(Code.WORLD_MODEL_MISMATCH, f"nothing was placed: {mismatch}")
            self.skill("releasing", "gripper", **gripper_params(self, p.property_exec_id, "open"))
            self._put(obj, slot)
            leave_line(self, chosen, k, p.leave_loc_ctrl_id)
            out()
        return f"placed {obj!r} in slot {slot!r}"

    def _put(self, obj: str, slot: str) -> None:
        """The released object in the slot, where the gripper let it go (counted; an infinite slot lets it go)."""
        ctx = self.context
        ctx.skills.context.sync_scene()  # released where the robot holds it now
        attached = ctx.scene.snapshot().attached[obj]
        ctx.world.put(obj, slot, ctx.scene.frame_pose(attached.link) @ attached.object.pose)

    def cleanup(self, status: SkillStatus) -> None:
        """Stopped while releasing: the gripper has let go (or is letting go) in the slot: it opens all the
        way and the object is in the slot, as it is in the cell."""
        obj, slot = self.fields.get("object"), self.fields.get("slot")
        if status is SkillStatus.SUCCEEDED or self.phase != "releasing" or not obj or not slot:
            return
        held = self.context.held()
        if held is None or held.object.name != obj:
            return
        opened = self.context.skills.run("gripper", gripper_params(self, self.params.property_exec_id, "open"))
        if opened:
            self._put(obj, slot)
        else:
            log.warning("place: the gripper did not open after a stop while releasing: %s", opened.message)


@ACTIONS.register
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

    def prepare(self) -> None:
        self.names = check_names(list(self.params.location_names), "location name")
        if not self.names:
            raise CodedError(Code.INVALID_REQUEST, "go_to: no location names given")

    def execute(self) -> str:
        p, ctx = self.params, self.context
        names = self.names
        configuration = configuration_of(self, p.to_loc_ctrl_id, "to")
        if names == ["home"] and "home" not in ctx.locations.names():
            if ctx.config.home is None:
                raise CodedError(Code.UNKNOWN_NAME, "go_to home: no home configured (actions.home)")
            self.skill("going home", "move_joints", joints=list(ctx.config.home), configuration=configuration)
            self.fields["location"] = "home"
        else:
            outcome = self.skill("going to the location", "move_to", location=names, configuration=configuration)
            self.fields["location"] = outcome.data["location"]
        if p.tool_id:
            self.skill("tool", "tool", tool_id=p.tool_id, action="start", property_id=p.property_exec_id)
        return f"at {self.fields['location']!r}" + (f", tool {p.tool_id!r} started" if p.tool_id else "")


def _place(world, o) -> str:
    """Where an object lies, and why a pick cannot take it from there when it cannot."""
    if world.pickable(o):
        return o.place
    slot = world.slots[o.slot].slot
    return f"slot {slot.name!r}, a bin of {slot.size} (where it lies in it is not known: it cannot be picked)"
