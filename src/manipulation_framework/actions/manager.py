"""The Action Manager (first paper, II-B3): runs actions by name (built-in, YAML-declared, Python),
one at a time per robot, each ending in one ActionResult."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

from ..model.codes import Code, code_for
from ..model.errors import ConfigError, ManipulationError, WorldModelError
from ..model.names import shown
from ..skills.base import SkillStatus, parse_params
from . import library  # noqa: F401  (registers pick, place, go_to)
from .base import ACTIONS, Action, ActionContext, ActionResult, ActionsConfig
from .custom import SequenceAction, SequenceSpec, parse_sequences, python_actions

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
            raise WorldModelError(
                Code.UNKNOWN_ACTION, f"unknown action {shown(name)} (known: {', '.join(self.actions())})"
            )
        return cls(parse_params(cls.Params, params, name, "action"), self.context)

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
        except ManipulationError as exc:
            return ActionResult(
                name, SkillStatus.FAILED, code_for(exc), str(exc), actual_duration=time.monotonic() - started
            )
        with self._lock:
            result = action.run(cancel, feedback)
        log.info("action %s: %s %s", name, result.code.name, result.message)
        return result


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
