"""The Skills Manager (first paper, II-B2): runs skills by name, switching the controller
configuration first when the skill needs another one than the active (one switch, only then)."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

from ..model.codes import Code, code_for
from ..model.errors import ControlError, ManipulationError, UnknownSkillError
from ..model.names import shown
from ..model.params import build
from . import library  # noqa: F401  (registers the framework's skills)
from .base import SKILLS, SkillOutcome, SkillStatus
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

    def wait_for_robot(
        self,
        timeout: float = 0.0,
        poll: float = 0.2,
        report: float = 5.0,
        stopped: Callable[[], bool] = lambda: False,
    ) -> float:
        """Waits until everything the skills need answers (SkillContext.waiting_for), saying what it waits
        for (at once, then whenever that changes or every `report` s); returns the seconds waited.
        ControlError naming what never answered after `timeout` s (0: no limit) or when `stopped()`."""
        started = time.monotonic()
        said, said_at = None, 0.0
        while True:
            waiting = self.context.waiting_for()
            waited = time.monotonic() - started
            if not waiting:
                if said is not None:
                    log.info("the robot answers (after %.1f s)", waited)
                return waited
            text = "; ".join(waiting)
            if text != said or time.monotonic() - said_at >= report:
                log.info("waiting %.0f s for: %s", waited, text)
                said, said_at = text, time.monotonic()
            if stopped() or (timeout and waited >= timeout):
                raise ControlError(f"after {waited:.0f} s, still waiting for: {text}")
            time.sleep(poll)

    def run(
        self, skill: str, params: Mapping[str, Any] | None = None, cancel: threading.Event | None = None
    ) -> SkillOutcome:
        """Runs one skill; every problem (unknown skill, bad parameters, a failed switch, a robot interface
        that does not answer, any exception) is an outcome, never an exception."""
        started = time.monotonic()
        try:
            if skill not in SKILLS:
                raise UnknownSkillError(f"unknown skill {shown(skill)} (known: {', '.join(SKILLS.names())})")
            cls = SKILLS.get(skill)
            instance = cls(build(cls.Params, params, f"skill {shown(skill)}"), self.context)
            needed = instance.configuration()
            with self._lock:
                switched = self._switch(skill, needed, started)
                outcome = switched if switched is not None else instance.run(cancel)
        except ManipulationError as exc:
            outcome = _refused(skill, exc, started)
        except Exception as exc:  # noqa: BLE001  (one outcome, whatever happens)
            log.exception("skill %s raised", skill)
            outcome = _refused(skill, exc, started, SkillStatus.ABORTED)
        log.info("%s", outcome.line())
        return outcome

    def _switch(self, skill: str, needed: str | None, started: float) -> SkillOutcome | None:
        """Starts the configuration the skill needs when another is active; the failed outcome, else None."""
        if not needed or needed == self.context.configurations.active():
            return None
        ok, message = start_configuration(self.context, needed, 1)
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
        return None


def _refused(skill: str, exc: Exception, started: float, status: SkillStatus = SkillStatus.FAILED) -> SkillOutcome:
    message = str(exc) if status is SkillStatus.FAILED else f"aborted: {type(exc).__name__}: {exc}"
    return SkillOutcome(
        skill,
        status,
        code_for(exc),
        message,
        started_at=started,
        actual_duration=time.monotonic() - started,
    )
