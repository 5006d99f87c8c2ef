"""Actions (first paper, II-B3): compositions of skills over the world model, with one lifecycle.

`Action.run` calls `execute`, which runs skills through `skill()`; every action ends in exactly
one ActionResult: a skill that fails ends it with the skill's code and the phase it was in, a
typed error with its code, any other exception ABORTED, a cancel PREEMPTED (the running skill
stops the arm). The world model only changes at the moments an action commits to (the gripper
closed on the object, opened in the slot), so a stopped action leaves it consistent. Before anything
moves, the gripper is checked against what the world model says it holds (`disagreement`); an action
stopped inside a grasp's or a slot's straight lines leaves a retreat in the world model, which the
next action makes first (`Action._leave_contact`).
"""

from __future__ import annotations

import abc
import logging
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, ClassVar

from ..locations.manager import LocationsManager
from ..model.codes import Code, code_for
from ..model.errors import CodedError, ConfigError, ManipulationError
from ..model.registry import Registry
from ..scene.planning_scene import PlanningScene
from ..skills.base import SkillOutcome, SkillStatus
from ..skills.manager import SkillsManager
from .world_model import WorldModel
from .world_sync import GripperLinks

log = logging.getLogger(__name__)


#: the gripper properties pick and place use when the actions file gives none
GRIPPER_PROPERTIES = {"open": {"action": "open"}, "close": {"action": "close"}}


@dataclass(frozen=True)
class ActionsConfig:
    """The `actions:` section (config/cells/*/actions.yaml): defaults the actions fall back on."""

    group: str
    tool_id: str = "gripper"  # the tool grasps are made with (Grasp.tool_name)
    # per phase of pick and place: the controller configuration (empty: the skill's default)
    configurations: Mapping[str, str] = field(default_factory=dict)
    # gripper properties by id: the gripper skill's parameters (action, width, effort)
    gripper_properties: Mapping[str, Mapping[str, Any]] = field(default_factory=lambda: dict(GRIPPER_PROPERTIES))
    links: GripperLinks = field(default_factory=lambda: GripperLinks(""))
    home: tuple[float, ...] | None = None  # joints of the home configuration (go_to "home")
    support: str = ""  # what objects rest on where a box or slot names nothing (a link or scene object)
    grasp_selection: str = "best"  # pick: "best" (cheapest plan over all grasps) or "first" (first that plans)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None, where: str = "actions") -> ActionsConfig:
        """The configuration of a mapping; ConfigError names unknown keys."""
        data = dict(data or {})
        known = {
            "group",
            "tool_id",
            "configurations",
            "gripper_properties",
            "links",
            "home",
            "support",
            "grasp_selection",
            "custom",
            "python",
        }
        unknown = set(data) - known
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)} (known: {sorted(known)})")
        if not isinstance(data.get("group"), str) or not data["group"]:
            raise ConfigError(f"{where}.group: required (the move group the actions move)")
        links = dict(data.get("links") or {})
        if not isinstance(links.get("link"), str) or not links["link"]:
            raise ConfigError(f"{where}.links.link: required (the gripper's link a held object hangs from: its TCP)")
        try:
            gripper_links = GripperLinks(str(links["link"]), tuple(links.get("touch") or ()))
        except TypeError as exc:
            raise ConfigError(f"{where}.links: {exc}") from None
        properties = dict(data.get("gripper_properties") or GRIPPER_PROPERTIES)
        for pid, value in properties.items():
            if not isinstance(value, Mapping) or value.get("action") not in ("open", "close"):
                raise ConfigError(f"{where}.gripper_properties.{pid}: a mapping with action open or close")
        home = data.get("home")
        selection = str(data.get("grasp_selection", "best"))
        if selection not in ("best", "first"):
            raise ConfigError(f"{where}.grasp_selection: {selection!r} (best or first)")
        return cls(
            data["group"],
            str(data.get("tool_id", "gripper")),
            {str(k): str(v) for k, v in (data.get("configurations") or {}).items()},
            properties,
            gripper_links,
            None if home is None else tuple(float(v) for v in home),
            str(data.get("support") or ""),
            selection,
        )


@dataclass
class ActionContext:
    """What actions reach: the skills, the world model, the Locations Manager and the scene."""

    config: ActionsConfig
    skills: SkillsManager
    world: WorldModel
    locations: LocationsManager
    scene: PlanningScene
    gripper: str = ""  # the arm's gripper in the world model: its link when the cell has several arms

    def held(self):
        """The object this arm's gripper holds in the world model, if any."""
        return self.world.snapshot().held(self.gripper)


@dataclass(frozen=True)
class ActionResult:
    """The one result of an action; truthy only on success. Durations in s."""

    action: str
    status: SkillStatus
    code: Code
    message: str
    object: str = ""
    object_type: str = ""
    box: str = ""
    grasp: str = ""
    slot: str = ""
    location: str = ""
    planning_time: float = 0.0
    expected_duration: float = 0.0  # the skills' planned durations
    actual_duration: float = 0.0
    path_length: float = 0.0  # rad, joint space
    cost: float = 0.0
    skills: tuple[SkillOutcome, ...] = ()
    holding: str = ""  # what the gripper holds now the action ended ("": nothing)
    retreat: str = ""  # the arm was left in contact at this location: the next action first leaves it

    def __bool__(self) -> bool:
        return self.status is SkillStatus.SUCCEEDED


class SkillFailed(Exception):
    """A skill of the action did not succeed (its outcome carries why)."""

    def __init__(self, phase: str, outcome: SkillOutcome) -> None:
        super().__init__(outcome.message)
        self.phase, self.outcome = phase, outcome


class Action(abc.ABC):
    """An action: parameters (dataclass `Params`), `execute`, and the lifecycle in `run`."""

    name: ClassVar[str] = ""
    Params: ClassVar[type]

    def __init__(self, params: Any, context: ActionContext) -> None:
        self.params = params
        self.context = context
        self.outcomes: list[SkillOutcome] = []
        self.fields: dict[str, Any] = {}  # what the result names (object, box, slot, ...)
        self.cancel = threading.Event()
        self.feedback: Callable[[str], None] = lambda phase: None
        self.phase = ""
        self.planning_time = 0.0  # s the action planned outside its skills (checks before it moves)

    def prepare(self) -> None:  # noqa: B027  (a hook: actions without checks of their own have none)
        """Checks the request against the world model before anything moves (raises to refuse it)."""

    @abc.abstractmethod
    def execute(self) -> str:
        """Does the action (through `skill`); returns its success message, raises to fail."""

    def cleanup(self, status: SkillStatus) -> None:  # noqa: B027  (a hook: most actions have nothing to undo)
        """Called once at the end, whatever happened (the world model must stay consistent)."""

    def skill(self, phase: str, name: str, /, **params: Any) -> SkillOutcome:
        """Runs one skill in `phase` (published as feedback); a failure stops the action."""
        self.phase = phase
        self.feedback(phase)
        if self.cancel.is_set():
            raise _Canceled()
        outcome = self.context.skills.run(name, params, self.cancel)
        self.outcomes.append(outcome)
        if not outcome:
            raise SkillFailed(phase, outcome)
        return outcome

    def run(self, cancel: threading.Event | None = None, feedback: Callable[[str], None] | None = None) -> ActionResult:
        """The cell checked against the world model, prepare, a retreat an earlier action left, execute,
        cleanup; exactly one result, which says what the gripper holds and whether the arm is left in
        contact."""
        if cancel is not None:
            self.cancel = cancel
        if feedback is not None:
            self.feedback = feedback
        started = time.monotonic()
        try:
            mismatch = disagreement(self.context)
            if mismatch is not None:
                raise CodedError(Code.WORLD_MODEL_MISMATCH, mismatch)
            self.prepare()
            self._leave_contact()
            message = self.execute()
            status, code = SkillStatus.SUCCEEDED, Code.SUCCESS
        except _Canceled:
            status, code, message = SkillStatus.PREEMPTED, Code.PREEMPTED, f"canceled while {self.phase or 'starting'}"
        except SkillFailed as stop:
            o = stop.outcome
            status = SkillStatus.PREEMPTED if o.status is SkillStatus.PREEMPTED else SkillStatus.FAILED
            code, message = o.code, f"{stop.phase}: {o.message}"
        except ManipulationError as exc:
            status, code, message = SkillStatus.FAILED, code_for(exc), f"{self.phase + ': ' if self.phase else ''}{exc}"
        except Exception as exc:  # noqa: BLE001  (one result, whatever execute raises)
            log.exception("action %s raised", self.name)
            status, code, message = SkillStatus.ABORTED, Code.FAILURE, f"aborted: {type(exc).__name__}: {exc}"
        try:
            self.cleanup(status)
        except Exception as exc:  # noqa: BLE001
            log.exception("action %s: cleanup raised", self.name)
            message += f"; cleanup failed: {type(exc).__name__}: {exc}"
            if status is SkillStatus.SUCCEEDED:
                status, code = SkillStatus.ABORTED, Code.FAILURE
        state = self.context.world.snapshot()
        held = state.held(self.context.gripper)
        holding = held.object.name if held is not None else ""
        left = state.retreat_of(self.context.gripper)
        retreat = left.location if left is not None else ""
        if status is not SkillStatus.SUCCEEDED and self.outcomes:  # it moved: say what it left
            message += f"; the gripper holds {holding!r}" if holding else "; the gripper holds nothing"
            if retreat:
                message += f"; the arm is in contact at {retreat!r}: the next action first leaves along its leave line"
        moved = [o for o in self.outcomes if o.planned_duration > 0]
        return ActionResult(
            self.name,
            status,
            code,
            message,
            planning_time=self.planning_time + sum(o.planning_time for o in self.outcomes),
            expected_duration=sum(o.planned_duration for o in moved),
            actual_duration=time.monotonic() - started,
            path_length=sum(float(o.data.get("length", 0.0)) for o in self.outcomes),
            cost=sum(float(o.data.get("length", 0.0)) for o in self.outcomes),
            skills=tuple(self.outcomes),
            holding=holding,
            retreat=retreat,
            **self.fields,
        )

    def _leave_contact(self) -> None:
        """An earlier action stopped with the arm in contact (inside a grasp's or a slot's straight lines):
        out along that location's leave line first, those contacts allowed until it is out."""
        world, gripper = self.context.world, self.context.gripper
        retreat = world.snapshot().retreat_of(gripper)
        if retreat is None:
            return
        if retreat.location not in self.context.locations.names():  # removed since: nothing to leave along
            log.warning("the retreat from %s is dropped: the location is gone", retreat.location)
            world.set_retreat(None, retreat.gripper)
            return
        with allowing(self.context.scene, retreat.allowed):
            self.skill(
                f"leaving {retreat.location} first",
                "move_to",
                location=retreat.location,
                phase="leave",
                cartesian=True,
                solution=retreat.solution,
            )
        world.set_retreat(None, retreat.gripper)


def disagreement(context: ActionContext) -> str | None:
    """How the world model and the gripper disagree about what the gripper holds (None: they agree).

    A held object must still have the gripper closed on it: its opening within `holding_tolerance` of the
    one it closed at (or, when that is not known, of the object's width at one of its grasps). A gripper
    that holds something the world model does not know cannot be told from one closed on nothing, and
    passes."""
    held = context.held()
    if held is None:
        return None
    name = held.object.name
    try:
        opening = context.skills.context.gripper_opening()
    except ManipulationError as exc:
        return f"the world model says the gripper holds {name!r}, and the gripper cannot be read: {exc}"
    if opening is None:
        return f"the world model says the gripper holds {name!r}; the gripper's joint state is not known yet"
    if holds(context, held.object, opening, held.opening) is not None:
        return None
    expected = f"at {1000 * held.opening:.1f} mm" if held.opening is not None else "on it"
    return (
        f"the world model says the gripper holds {name!r} (closed {expected}); the gripper is at "
        f"{1000 * opening:.1f} mm and holds nothing like it. Nothing moves until the two agree: call "
        "reconcile_world_model with what the gripper holds ('' : nothing)"
    )


def holds(context: ActionContext, obj, opening: float, closed_at: float | None = None) -> int | None:
    """Could a gripper at `opening` hold `obj`: the index of the grasp whose width it matches (-1: it
    matches `closed_at`, the opening it closed on it at), or None."""
    gripper = context.skills.context.config.gripper
    tolerance = gripper.holding_tolerance
    if closed_at is not None:
        return -1 if abs(opening - closed_at) <= tolerance else None
    fits = [
        (abs(opening - obj.width(g, gripper.closing_axis)), k)
        for k, g in enumerate(obj.grasps)
        if g.tool_name == context.config.tool_id
    ]
    best = min(fits, default=None)
    return best[1] if best is not None and best[0] <= tolerance else None


@contextmanager
def allowing(scene: PlanningScene, pairs: Iterable[tuple[str, str]]) -> Iterator[None]:
    """Contact between the pairs allowed in the scene while the block runs (checked again after)."""
    pairs = list(pairs)
    scene.edit([scene.allowing(pairs)])
    try:
        yield
    finally:
        scene.edit([scene.allowing(pairs, allowed=False)])


class _Canceled(Exception):
    """The action's cancel event was set."""


ACTIONS: Registry[type[Action]] = Registry("action")
