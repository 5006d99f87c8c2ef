"""The Skills Manager (first paper, II-B2): runs skills by name, switching the controller
configuration first when the skill needs another one than the active (one switch, only then)."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Mapping
from typing import Any

from ..model.codes import Code, code_for
from ..model.errors import ManipulationError, UnknownConfigurationError, UnknownSkillError
from ..model.names import shown
from . import library  # noqa: F401  (registers the framework's skills)
from .base import SKILLS, SkillOutcome, SkillStatus, parse_params
from .context import SkillContext
from .library import start_configuration

log = logging.getLogger(__name__)


class SkillsManager:
    """Runs skills on one robot through one SkillContext; one skill at a time per manager."""

    def __init__(self, context: SkillContext) -> None:
        self.context = context
        self._lock = threading.Lock()

    def skills(self) -> list[str]:
        """The registered skill names."""
        return SKILLS.names()

    def run(
        self, skill: str, params: Mapping[str, Any] | None = None, cancel: threading.Event | None = None
    ) -> SkillOutcome:
        """Runs one skill; every problem (unknown skill, bad parameters, a failed switch) is an outcome."""
        started = time.monotonic()
        try:
            if skill not in SKILLS:
                raise UnknownSkillError(f"unknown skill {shown(skill)} (known: {', '.join(SKILLS.names())})")
            cls = SKILLS.get(skill)
            instance = cls(parse_params(cls.Params, params, skill), self.context)
            needed = instance.configuration()
        except ManipulationError as exc:
            return _refused(skill, exc, started)
        with self._lock:
            if needed and needed != self.context.configurations.active():
                try:
                    ok, message = start_configuration(self.context, needed, 1)
                except UnknownConfigurationError as exc:
                    return _refused(skill, exc, started)
                if not ok:
                    return SkillOutcome(
                        skill,
                        SkillStatus.FAILED,
                        Code.CONTROL_FAILED,
                        f"switching to {needed!r} failed: {message}",
                        started_at=started,
                        actual_duration=time.monotonic() - started,
                    )
                log.info("skill %s: configuration %s started (%s)", skill, needed, message)
            outcome = instance.run(cancel)
        log.info("%s", outcome.line())
        return outcome


def _refused(skill: str, exc: ManipulationError, started: float) -> SkillOutcome:
    return SkillOutcome(
        skill,
        SkillStatus.FAILED,
        code_for(exc),
        str(exc),
        started_at=started,
        actual_duration=time.monotonic() - started,
    )
