"""One request, one motion: the goal checked first, then every heuristic of the pipeline in order.

The pipeline can be replaced while the server runs (`MotionPipeline.reload`); a file that does not
load is refused and the pipeline before it keeps serving."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..model.codes import Code, code_for
from ..model.errors import InvalidRequestError, ManipulationError, UnknownMoveError
from ..planning.motion_planner import check_planner
from ..planning.result import Trajectory
from .config import PipelineConfig, load_pipeline
from .heuristic import Mode, PipelineEnv, RunState, Target
from .moves import MoveSpec, resolve

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class MoveRequest:
    """Plan (and execute) to a named move or to an explicit target, in NPC or WPC mode."""

    mode: str = "NPC"
    move: str = ""  # a named move of the pipeline file
    target: MoveSpec | None = None  # or an explicit goal in any pair of frames
    execute: bool = True
    planner_id: str = ""  # '' : the Planning heuristic's (or the server's) planner


@dataclass(frozen=True)
class StepTime:
    """How long a heuristic took (0 and `skipped` when the mode skips it)."""

    name: str
    seconds: float
    skipped: bool = False


@dataclass
class PipelineResult:
    """What the request came to; truthy only on success."""

    code: Code
    message: str
    timings: list[StepTime] = field(default_factory=list)
    trajectory: Trajectory | None = None
    trajectory_msg: dict | None = None
    target: np.ndarray | None = None  # the end-link goal in the group's base frame
    executed: bool = False
    notes: dict[str, Any] = field(default_factory=dict)

    def __bool__(self) -> bool:
        return self.code == Code.SUCCESS


class MotionPipeline:
    """The configured heuristics and moves, run per request; one request at a time."""

    def __init__(self, config: PipelineConfig) -> None:
        self._config = config
        self._run_lock = threading.Lock()

    @classmethod
    def from_file(cls, path: str | Path) -> MotionPipeline:
        """The pipeline of a YAML file (raises PipelineConfigError)."""
        return cls(load_pipeline(path))

    @property
    def config(self) -> PipelineConfig:
        """The pipeline that serves now."""
        return self._config

    def reload(self, path: str | Path) -> PipelineConfig:
        """Serve the pipeline of `path` from the next request on; on any error (raised) the current
        one keeps serving."""
        config = load_pipeline(path)
        self._config = config  # one reference: a running request keeps the steps it started with
        log.info("pipeline reloaded from %s: %s", path, ", ".join(s.name for s in config.steps))
        return config

    def run(
        self,
        request: MoveRequest,
        env: PipelineEnv,
        feedback: Callable[[str], None] | None = None,
        cancel: threading.Event | None = None,
    ) -> PipelineResult:
        """Checks the request, then runs the heuristics; every problem is a result with its code."""
        config = self._config
        timings: list[StepTime] = []
        try:
            state = RunState(_mode(request.mode), _target(request, config, env), request.execute, request.planner_id)
        except ManipulationError as exc:
            return PipelineResult(code_for(exc), f"refused: {exc}")
        if cancel is not None:
            state.cancel = cancel
        with self._run_lock:
            for step in config.steps:
                if state.mode is Mode.NPC and step.needs_cloud:
                    timings.append(StepTime(step.name, 0.0, skipped=True))
                    continue
                if state.cancel.is_set():
                    return self._result(Code.PREEMPTED, f"canceled before {step.name}", timings, state)
                if feedback is not None:
                    feedback(step.name)
                t0 = time.perf_counter()
                try:
                    step.run(state, env)
                except ManipulationError as exc:
                    timings.append(StepTime(step.name, time.perf_counter() - t0))
                    code = Code.PREEMPTED if state.cancel.is_set() else code_for(exc)
                    return self._result(code, f"{step.name}: {exc}", timings, state)
                timings.append(StepTime(step.name, time.perf_counter() - t0))
        done = "planned and executed" if state.executed else "planned"
        return self._result(Code.SUCCESS, f"{done} in {sum(t.seconds for t in timings):.3f} s", timings, state)

    @staticmethod
    def _result(code: Code, message: str, timings: list[StepTime], state: RunState) -> PipelineResult:
        return PipelineResult(
            code,
            message,
            timings,
            state.trajectory,
            state.trajectory_msg,
            state.target.pose,
            state.executed,
            dict(state.notes),
        )


def _mode(value: str) -> Mode:
    try:
        return Mode(str(value).upper() or "NPC")
    except ValueError:
        raise InvalidRequestError(f"mode must be NPC or WPC, got {value!r}") from None


def _target(request: MoveRequest, config: PipelineConfig, env: PipelineEnv) -> Target:
    if request.planner_id:
        check_planner(request.planner_id)
    if bool(request.move) == (request.target is not None):
        raise InvalidRequestError("give either a named move or an explicit target, not both or neither")
    if request.move:
        spec = config.moves.get(request.move)
        if spec is None:
            known = ", ".join(sorted(config.moves)) or "none"
            raise UnknownMoveError(f"unknown move {request.move!r} (known: {known})")
        return resolve(spec, env.planning.group, env.frames, request.move)
    return resolve(request.target, env.planning.group, env.frames)
