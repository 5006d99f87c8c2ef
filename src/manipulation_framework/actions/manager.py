"""The Action Manager (first paper, II-B3): runs actions by name (built-in, YAML-declared, Python),
one at a time per robot, each ending in one ActionResult."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from ..model.codes import Code, code_for
from ..model.errors import CodedError, ConfigError, ManipulationError, UnknownActionError
from ..model.geometry import invert
from ..model.names import check_name, shown
from ..model.params import build
from ..skills.base import SkillStatus
from . import library, scene_objects  # noqa: F401  (registers pick, place, go_to and the scene-object ones)
from .base import ACTIONS, Action, ActionContext, ActionResult, ActionsConfig, holds
from .custom import SequenceAction, SequenceSpec, parse_sequences, python_actions
from .mission import MissionStep

log = logging.getLogger(__name__)


class ActionManager:
    """Actions over one ActionContext (one robot, one world model)."""

    def __init__(
        self,
        context: ActionContext,
        sequences: Mapping[str, SequenceSpec] | None = None,
        python: Mapping[str, type[Action]] | None = None,
    ) -> None:
        self.context = context
        self.sequences = dict(sequences or {})
        self.python = dict(python or {})
        self._lock = threading.Lock()

    def actions(self) -> list[str]:
        """Every action name this manager runs."""
        return [*ACTIONS.names(), *sorted(self.python), *sorted(self.sequences)]

    def make(self, name: str, params: Mapping[str, Any] | None) -> Action:
        """The action `name` with its parameters checked (typed errors name what is wrong)."""
        if name in self.sequences:
            return SequenceAction(self.sequences[name], dict(params or {}), self.context)
        cls = self.python.get(name) or (ACTIONS.get(name) if name in ACTIONS else None)
        if cls is None:
            raise UnknownActionError(f"unknown action {shown(name)} (known: {', '.join(self.actions())})")
        return cls(build(cls.Params, params, f"action {shown(name)}"), self.context)

    def check_mission(self, steps: Sequence[MissionStep], where: str = "mission") -> None:
        """Every step names an action this manager runs, with parameters it has (ConfigError names the step)."""
        for i, step in enumerate(steps):
            self.check_step(step, f"{where}[{i}]")

    def check_step(self, step: MissionStep, where: str) -> None:
        """The step names an action this manager runs, with parameters it has (ConfigError names the key)."""
        calls = [(step.action, step.params, "params")] if step.action else []
        calls += [] if step.action else [("pick", step.pick, "pick"), ("place", step.place, "place")]
        for name, params, key in calls:
            try:
                self.make(name, params)
            except ManipulationError as exc:
                raise ConfigError(f"{where}.{key}: {exc}") from None

    def run(
        self,
        name: str,
        params: Mapping[str, Any] | None = None,
        cancel: threading.Event | None = None,
        feedback: Callable[[str], None] | None = None,
    ) -> ActionResult:
        """Runs one action; bad input becomes a result with its code, never an exception."""
        started = time.monotonic()
        try:
            action = self.make(name, params)
            with self._lock:
                result = action.run(cancel, feedback)
        except ManipulationError as exc:
            result = ActionResult(
                name, SkillStatus.FAILED, code_for(exc), str(exc), actual_duration=time.monotonic() - started
            )
        except Exception as exc:  # noqa: BLE001  (one result, whatever happens)
            log.exception("action %s raised", name)
            result = ActionResult(
                name,
                SkillStatus.ABORTED,
                Code.FAILURE,
                f"aborted: {type(exc).__name__}: {exc}",
                actual_duration=time.monotonic() - started,
            )
        log.info("action %s: %s %s", name, result.code.name, result.message)
        return result

    def reconcile(self, held: str) -> str:
        """The world model told what the gripper really holds (`held`, '' : nothing), after it disagreed
        with the cell; refused (and nothing changed) while an action runs, for an object it does not know,
        or when the gripper is open or closed on nothing but `held` is named. Returns what changed."""
        if not self._lock.acquire(blocking=False):
            raise CodedError(Code.BUSY, "reconcile_world_model: an action is running; cancel it first")
        try:
            ctx = self.context
            before = ctx.held()
            opening, grip = None, None
            if held:
                check_name(held, "object name")
                state = ctx.world.snapshot().objects.get(held)
                opening = ctx.skills.context.gripper_opening()
                grasp = None if state is None or opening is None else holds(ctx, state.object, opening)
                if state is not None and grasp is None:
                    shown_opening = "not known" if opening is None else f"at {1000 * opening:.1f} mm"
                    raise CodedError(
                        Code.WORLD_MODEL_MISMATCH,
                        f"reconcile_world_model: the gripper is {shown_opening}, which fits no grasp of {shown(held)}: "
                        "it cannot be holding it; nothing changed",
                    )
                if state is not None and not state.held:  # held as the grasp its width fits holds it
                    grip = invert(state.object.grasps[grasp].location.pose.matrix())
            ctx.world.reconcile(held, grip, opening, ctx.gripper)
            was = before.object.name if before is not None else ""
            if was == held:
                return f"the gripper holds {held!r}, as the world model had it" if held else "nothing held, as before"
            gone = f"; {was!r} left the world model" if was else ""
            return (f"the gripper holds {held!r} now" if held else "the gripper holds nothing now") + gone
        finally:
            self._lock.release()


def load_actions(
    data: Mapping[str, Any] | None, where: str = "actions"
) -> tuple[ActionsConfig, dict[str, SequenceSpec], dict[str, type[Action]]]:
    """The `actions:` section: the defaults, the YAML-declared and the Python actions (all checked now)."""
    data = dict(data or {})
    config = ActionsConfig.from_dict(data, where)
    sequences = parse_sequences(data.get("custom"), f"{where}.custom")
    python = python_actions(data.get("python"), f"{where}.python")
    clash = sorted(set(sequences) & set(python))
    if clash:
        raise ConfigError(f"{where}: {clash[0]!r} is declared both in custom and in python")
    return config, sequences, python
