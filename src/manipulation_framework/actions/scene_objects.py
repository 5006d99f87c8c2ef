"""Pick and place of scene objects (not world-model objects), the grasps and places given with the goal:
what MoveIt's pickup and place do (moveit_msgs Pickup / Place). Each grasp or place becomes a location of
its own for the goal (the end link's pose, its approach and its leave, in the planning frame), made when
the goal starts and removed when it ends.

- pick_scene_object: open; to the pre-grasp of the first grasp, in order, that has a plan and a free
  straight line in; in; close (stalled on it, else open, back out: GRASP_FAILED); the object attached to
  the gripper's link with its touch links; out along the retreat.
- place_scene_object: to the pre-place of the cheapest place; in; open; the object back in the world
  where the gripper let it go; out along the retreat.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

from ..model.codes import Code
from ..model.errors import CodedError
from ..model.geometry import Pose
from ..model.names import check_name, listed, shown
from ..model.world_model import Location
from ..skills.base import SkillStatus
from .base import ACTIONS, Action
from .library import contact_pairs, grasped, gripper_params, in_contact, leave_line, usable_approach

log = logging.getLogger(__name__)

#: the prefix of the locations these actions make for their goals
PREFIX = "scene_object"


@dataclass(frozen=True)
class Place:
    """Where the end link goes for one grasp or place: its pose in the planning frame ([x y z qx qy qz
    qw]), and the approach and leave poses relative to it."""

    pose: list[float]
    approach: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    leave: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


def _pose(values, what: str) -> Pose:
    values = [float(v) for v in values]
    if len(values) != 7:
        raise CodedError(Code.INVALID_REQUEST, f"{what}: [x, y, z, qx, qy, qz, qw], got {len(values)} numbers")
    return Pose(tuple(values[:3]), tuple(values[3:]))


class _SceneObjectAction(Action):
    """The goal's locations: made in `prepare`, removed in `cleanup` (one the world model's retreat needs
    is kept until that retreat is made)."""

    made: list[str]

    def _locations(self, kind: str, entries: list) -> list[str]:
        ctx = self.context
        self._drop_made(keep_retreat=True)
        frame = ctx.scene.frame
        locations = []
        for k, entry in enumerate(entries):
            place = entry if isinstance(entry, Place) else Place(**dict(entry))
            what = f"{kind} {k}"
            locations.append(
                Location(
                    f"{PREFIX}/{self.params.object_id}/{kind}{k}",
                    frame,
                    _pose(place.pose, what),
                    _pose(place.approach, f"{what}: approach"),
                    _pose(place.leave, f"{what}: leave"),
                )
            )
        if not locations:
            raise CodedError(Code.INVALID_REQUEST, f"{self.name}: no {kind}s given")
        stored = ctx.locations.add_locations(locations, [ctx.config.group], skip_unreachable=True)
        self.made = [loc.name for loc in locations if loc.name in stored]  # in the goal's order
        return self.made

    def _drop_made(self, keep_retreat: bool = False) -> None:
        """Removes the locations of earlier goals (but the one a retreat still needs)."""
        ctx = self.context
        retreat = ctx.world.snapshot().retreat_of(ctx.gripper)
        keep = {retreat.location} if retreat is not None and keep_retreat else set()
        mine = [n for n in ctx.locations.names() if n.startswith(PREFIX + "/") and n not in keep]
        if mine:
            ctx.locations.remove_locations(mine)

    def cleanup(self, status: SkillStatus) -> None:
        """The goal's locations removed; one a retreat needs stays until the next action leaves along it."""
        self._drop_made(keep_retreat=True)


@ACTIONS.register
class PickSceneObject(_SceneObjectAction):
    """Picks a scene object at the first of the grasps (in order) with a plan to its approach and a free
    straight line in; holds it attached to the gripper's link, the touch links allowed to touch it."""

    name = "pick_scene_object"

    @dataclass(frozen=True)
    class Params:
        object_id: str
        grasps: list = field(default_factory=list)  # Place mappings: the end link at the grasp
        touch_links: list[str] = field(default_factory=list)  # besides the gripper's own
        support: str = ""  # what the object rests on (contact allowed while it is taken)
        gripper_touches_support: bool = False  # MoveIt's allow_gripper_support_collision

    def prepare(self) -> None:
        p, ctx = self.params, self.context
        check_name(p.object_id, "object id")
        state = ctx.scene.snapshot()
        if p.object_id not in state.world:
            where = f"attached to {state.attached[p.object_id].link!r}" if p.object_id in state.attached else "unknown"
            raise CodedError(
                Code.INVALID_OBJECT_NAME,
                f"scene object {shown(p.object_id)} is {where} (world objects: {listed(sorted(state.world))})",
            )
        held = [oid for oid, a in state.attached.items() if a.link == ctx.config.links.link] or (
            [ctx.held().object.name] if ctx.held() is not None else []
        )
        if held:
            raise CodedError(Code.ALREADY_HOLDING, f"the gripper holds {listed(held)}: place it first")
        unknown = [n for n in p.touch_links if n not in ctx.scene.body.model.links]
        if unknown:
            raise CodedError(Code.INVALID_LINK_NAME, f"touch_links {unknown} are not links of the robot")
        if not self._locations("grasp", list(p.grasps)):
            raise CodedError(Code.NO_REACHABLE_GRASP, f"none of the {len(p.grasps)} grasps is reachable")

    def pairs(self, _location: str = "") -> list[tuple[str, str]]:
        """The contacts the grasp makes on purpose."""
        p, ctx = self.params, self.context
        pairs = contact_pairs(self, p.object_id, p.support) + [(link, p.object_id) for link in p.touch_links]
        if p.gripper_touches_support and p.support:
            links = ctx.config.links
            pairs += [(link, p.support) for link in (*links.touch, links.link)]
        return pairs

    def execute(self) -> str:
        p, ctx = self.params, self.context
        self.skill("opening the gripper", "gripper", **gripper_params(self, "", "open"))
        found = None
        tried: set[tuple[str, int]] = set()
        for name in self.made:  # MoveIt's order: the best grasp first
            found = usable_approach(self, [name], tried, self.pairs)
            if found is not None:
                break
        if found is None:
            raise CodedError(Code.NO_REACHABLE_GRASP, f"no grasp of {listed(self.made)} has a plan and a free line in")
        chosen, k = found
        self.fields.update(object=p.object_id, grasp=chosen)
        self.skill("going to the pre-grasp", "move_to", location=[chosen], phase="approach", solution=k)
        with in_contact(self, chosen, k, self.pairs()) as out:
            self.skill("approaching the grasp", "move_to", location=chosen, phase="pose", cartesian=True, solution=k)
            grasped(self, chosen, k, out, ("", ""), f"{shown(p.object_id)} is not there (the scene is unchanged)")
            ctx.skills.context.sync_scene()  # attached where the robot holds it now
            touch = {*ctx.config.links.touch, *p.touch_links}
            ctx.scene.attach(p.object_id, ctx.config.links.link, touch)
            leave_line(self, chosen, k, "")
            out()
        return f"picked scene object {p.object_id!r} at {chosen!r}"

    def cleanup(self, status: SkillStatus) -> None:
        super().cleanup(status)
        if status is not SkillStatus.SUCCEEDED and self.fields.get("object"):
            if self.params.object_id not in self.context.scene.snapshot().attached:
                self.context.skills.run("gripper", {"action": "open"})  # not taken: the next pick starts open


@ACTIONS.register
class PlaceSceneObject(_SceneObjectAction):
    """Places the held scene object at the cheapest of the places (the end link's poses that put the
    object where it is to go); it is back in the world where the gripper let it go."""

    name = "place_scene_object"

    @dataclass(frozen=True)
    class Params:
        object_id: str
        places: list = field(default_factory=list)  # Place mappings: the end link at the release
        support: str = ""  # what the object comes to rest on (contact allowed while it is released)

    def prepare(self) -> None:
        p, ctx = self.params, self.context
        check_name(p.object_id, "object id")
        attached = ctx.scene.snapshot().attached.get(p.object_id)
        if attached is None or attached.link != ctx.config.links.link:
            raise CodedError(
                Code.NOTHING_HELD, f"the gripper does not hold scene object {shown(p.object_id)}: pick it first"
            )
        held = ctx.held()
        if held is not None:
            raise CodedError(
                Code.INVALID_REQUEST, f"{held.object.name!r} is a world-model object: place it with the place action"
            )
        if not self._locations("place", list(p.places)):
            raise CodedError(Code.NO_IK_SOLUTION, f"none of the {len(p.places)} places is reachable")

    def execute(self) -> str:
        p = self.params
        self.fields["object"] = p.object_id
        approach = self.skill("going to the pre-place", "move_to", location=list(self.made), phase="approach")
        chosen, k = approach.data["location"], approach.data["solution"]
        self.fields["location"] = chosen
        with in_contact(self, chosen, k, contact_pairs(self, p.object_id, p.support)) as out:
            self.skill("going to the release", "move_to", location=chosen, phase="pose", cartesian=True, solution=k)
            self.skill("releasing", "gripper", **gripper_params(self, "", "open"))
            self._release()
            leave_line(self, chosen, k, "")
            out()
        return f"placed scene object {p.object_id!r} at {chosen!r}"

    def _release(self) -> None:
        ctx = self.context
        ctx.skills.context.sync_scene()  # released where the robot holds it now
        ctx.scene.detach(self.params.object_id)

    def cleanup(self, status: SkillStatus) -> None:
        """Stopped while releasing: the gripper opens all the way and the object is in the world."""
        super().cleanup(status)
        if status is SkillStatus.SUCCEEDED or self.phase != "releasing":
            return
        if self.params.object_id in self.context.scene.snapshot().attached:
            opened = self.context.skills.run("gripper", {"action": "open"})
            if opened:
                self._release()
            else:
                log.warning("place_scene_object: the gripper did not open after a stop: %s", opened.message)
