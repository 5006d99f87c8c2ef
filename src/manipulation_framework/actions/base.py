"""Actions (first paper, II-B3): compositions of skills over the world model, with one lifecycle.

`Action.run` calls `execute`, which runs skills through `skill()`; every action ends in exactly
one ActionResult: a skill that fails ends it with the skill's code and the phase it was in, a
typed error with its code, any other exception ABORTED, a cancel PREEMPTED (the running skill
stops the arm). The world model only changes at the moments an action commits to (the gripper
closed on the object, opened in the slot), so a stopped action leaves it consistent.
"""

from __future__ import annotations

import abc
import logging
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from ..locations.manager import LocationsManager
from ..model.codes import Code, code_for
from ..model.errors import ConfigError, ManipulationError
from ..model.registry import Registry
from ..scene.planning_scene import PlanningScene
from ..skills.base import SkillOutcome, SkillStatus
from ..skills.manager import SkillsManager
from .world_model import WorldModel
from .world_sync import GripperLinks

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ActionsConfig:
    """The `actions:` section (config/actions/*.yaml): defaults the actions fall back on."""

    group: str = "manipulator"
    tool_id: str = "gripper"  # the tool grasps are made with (Grasp.tool_name)
    # per phase of pick and place: the controller configuration (empty: the skill's default)
    configurations: Mapping[str, str] = field(default_factory=dict)
    # gripper properties by id: the gripper skill's parameters (action, width, effort)
    gripper_properties: Mapping[str, Mapping[str, Any]] = field(
        default_factory=lambda: {"open": {"action": "open"}, "close": {"action": "close"}}
    )
    links: GripperLinks = field(default_factory=GripperLinks)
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
        links = dict(data.get("links") or {})
        try:
            gripper_links = GripperLinks(
                str(links.get("link", "gripper_tcp")), tuple(links.get("touch", GripperLinks().touch))
            )
        except TypeError as exc:
            raise ConfigError(f"{where}.links: {exc}") from None
        properties = dict(data.get("gripper_properties") or cls().gripper_properties)
        for pid, value in properties.items():
            if not isinstance(value, Mapping) or value.get("action") not in ("open", "close"):
                raise ConfigError(f"{where}.gripper_properties.{pid}: a mapping with action open or close")
        home = data.get("home")
        selection = str(data.get("grasp_selection", "best"))
        if selection not in ("best", "first"):
            raise ConfigError(f"{where}.grasp_selection: {selection!r} (best or first)")
        return cls(
            str(data.get("group", "manipulator")),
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
        """execute -> cleanup; exactly one result."""
        if cancel is not None:
            self.cancel = cancel
        if feedback is not None:
            self.feedback = feedback
        started = time.monotonic()
        try:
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
            **self.fields,
        )


class _Canceled(Exception):
    """The action's cancel event was set."""


ACTIONS: Registry[type[Action]] = Registry("action")
