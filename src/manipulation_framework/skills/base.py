"""One lifecycle for every skill, owned by the base class (as py_trees' Behaviour).

`Skill.run` calls the hooks `initialise` (check and prepare: plan, for a motion) and `update`
(called until it returns a Step) and always `terminate`; whatever happens it returns exactly one
SkillOutcome. A typed error becomes a FAILED outcome with its code, any other exception ABORTED
with its message, a cancel PREEMPTED; on every path but success, goals still running on the
robot are canceled and waited for (the arm left stopped).
"""

from __future__ import annotations

import abc
import logging
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar

from ..execution.interfaces import GoalHandle
from ..model.codes import Code, code_for
from ..model.errors import ManipulationError
from ..model.registry import Registry

log = logging.getLogger(__name__)


class SkillStatus(Enum):
    """How a skill ended."""

    SUCCEEDED = "succeeded"
    FAILED = "failed"  # a known failure, with its code
    ABORTED = "aborted"  # an unexpected exception
    PREEMPTED = "preempted"  # canceled


@dataclass(frozen=True)
class Step:
    """What `update` returns when the skill is done: a code and a message (and data for the outcome)."""

    code: Code
    message: str
    data: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SkillOutcome:
    """The one result of a skill run; truthy only on success. Durations in s, times monotonic."""

    skill: str
    status: SkillStatus
    code: Code
    message: str
    planned_duration: float = 0.0  # how long the robot was expected to move
    actual_duration: float = 0.0  # from the skill's start to its outcome
    planning_time: float = 0.0
    configuration: str = ""  # the controller configuration it ran under
    data: Mapping[str, Any] = field(default_factory=dict)
    started_at: float = 0.0
    first_command_at: float | None = None  # the first trajectory point (or command) left for the robot
    result_at: float | None = None  # the controller's result arrived

    def __bool__(self) -> bool:
        return self.status is SkillStatus.SUCCEEDED

    def line(self) -> str:
        """One line for people: skill, code, planned and actual duration, message."""
        return (
            f"{self.skill:20s} {self.code.name:24s} planned {self.planned_duration:6.2f} s  "
            f"actual {self.actual_duration:6.2f} s  {self.message}"
        )


class Skill(abc.ABC):
    """A skill: parameters (a dataclass `Params`, checked by model/params.py), hooks, and the lifecycle in `run`."""

    name: ClassVar[str] = ""
    Params: ClassVar[type]

    def __init__(self, params: Any, context: Any) -> None:
        self.params = params
        self.context = context
        self.planned_duration = 0.0
        self.planning_time = 0.0
        self.first_command_at: float | None = None
        self.result_at: float | None = None
        self.cancel = threading.Event()
        self._goals: list[GoalHandle] = []

    # ---- hooks ----------------------------------------------------------------------------
    def configuration(self) -> str | None:
        """The controller configuration this skill needs (None: any)."""
        return None

    def initialise(self) -> None:  # noqa: B027  (a hook: most skills need no preparation)
        """Checks and prepares (raises a typed error to fail)."""

    @abc.abstractmethod
    def update(self) -> Step | None:
        """Does (part of) the work; None while not done."""

    def terminate(self, status: SkillStatus) -> None:  # noqa: B027  (a hook: most have nothing to clean)
        """Cleans up (always called, after the goals still running were stopped)."""

    # ---- helpers for skills -------------------------------------------------------------
    def track(self, handle: GoalHandle) -> GoalHandle:
        """Keeps a goal sent to the robot, to stop it if the skill does not end well."""
        self._goals.append(handle)
        if self.first_command_at is None:
            self.first_command_at = handle.sent_at
        return handle

    # ---- the lifecycle -------------------------------------------------------------------
    def run(self, cancel: threading.Event | None = None) -> SkillOutcome:
        """initialise -> update until done -> terminate; exactly one outcome, whatever happens."""
        if cancel is not None:
            self.cancel = cancel
        started = time.monotonic()
        status, code, message, data = SkillStatus.FAILED, Code.FAILURE, "", {}
        try:
            if self.cancel.is_set():
                raise _Canceled()
            self.initialise()
            step = None
            while step is None:
                if self.cancel.is_set():
                    raise _Canceled()
                step = self.update()
            code, message, data = step.code, step.message, dict(step.data)
            if code == Code.PREEMPTED:
                status = SkillStatus.PREEMPTED
            else:
                status = SkillStatus.SUCCEEDED if code == Code.SUCCESS else SkillStatus.FAILED
        except _Canceled:
            status, code, message = SkillStatus.PREEMPTED, Code.PREEMPTED, "canceled before it finished"
        except ManipulationError as exc:
            status, code, message = SkillStatus.FAILED, code_for(exc), str(exc)
        except Exception as exc:  # noqa: BLE001  (one outcome, whatever the hooks raise)
            log.exception("skill %s raised", self.name)
            status, code, message = SkillStatus.ABORTED, Code.FAILURE, f"aborted: {type(exc).__name__}: {exc}"
        finally:
            if status is not SkillStatus.SUCCEEDED:
                message = self._stop_goals(message)
            try:
                self.terminate(status)
            except Exception as exc:  # noqa: BLE001  (cleanup failing is reported, not raised)
                log.exception("skill %s: terminate raised", self.name)
                if status is SkillStatus.SUCCEEDED:
                    status, code = SkillStatus.ABORTED, Code.FAILURE
                message += f"; cleanup failed: {type(exc).__name__}: {exc}"
        return SkillOutcome(
            self.name,
            status,
            code,
            message,
            self.planned_duration,
            time.monotonic() - started,
            self.planning_time,
            getattr(self, "running_configuration", "") or "",
            data,
            started,
            self.first_command_at,
            self.result_at,
        )

    def _stop_goals(self, message: str) -> str:
        """Cancels the goals still running and waits for them to end (the robot stops)."""
        for handle in self._goals:
            if not handle.wait(0.0):
                handle.cancel()
                if not handle.wait(2.0):
                    message += "; a goal did not confirm its stop within 2 s"
        return message


class _Canceled(Exception):
    """The skill's cancel event was set."""


SKILLS: Registry[type[Skill]] = Registry("skill")
