"""A mission (the main job): steps of actions from YAML, run one after the other until one fails.

mission:
- action: go_to                       # any action by name, with its parameters
  params: {location_names: [home]}
- pick: {object_types: [cube]}        # a pick and a place, repeated while there is something to pick
  place: {slots_group_names: [tray]}
  repeat: true

- pick: {object_types: [cube]}        # the tray first; when its place fails (FULL), the bin
  place: {slots_group_names: [tray, bin]}
  repeat: true
  on_failure: next_group
- action: screw                        # a failed screw is reported and the mission goes on
  params: {location: screw_spot}
  on_failure: next
- together:                            # two arms at the same time (each step names its arm)
  - {arm: left_arm, pick: {box_names: [box_left]}, place: {slots_group_names: [tray_left]}, repeat: true}
  - {arm: right_arm, pick: {box_names: [box_right]}, place: {slots_group_names: [tray_right]}, repeat: true}

A repeated pick-and-place ends well when its pick finds nothing (NO_OBJECTS_FOUND) after at least one
round. What a failure does is the step's `on_failure`: `stop` (the default: the mission ends, failed),
`next` (the failure is reported and the mission goes on with the next step) or, for a pick and place
naming several slots groups, `next_group` (its place tries the groups one at a time, in order; a group
that answered FULL is not tried again in the step; when none takes the object, the mission stops). The
runner takes any `run(name, params) -> ActionResult`, the Action Manager in process or an actionlib client.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..model.codes import Code
from ..model.errors import ConfigError
from .base import ActionResult

MAX_ROUNDS = 1000  # a repeated step that never runs out of objects stops here
#: what a step's failure does
ON_FAILURE = ("stop", "next", "next_group")


@dataclass(frozen=True)
class MissionStep:
    """One step: an action, or a pick then a place (repeated while objects are found)."""

    action: str = ""
    params: Mapping[str, Any] = field(default_factory=dict)
    pick: Mapping[str, Any] | None = None
    place: Mapping[str, Any] | None = None
    repeat: bool = False
    on_failure: str = "stop"  # one of ON_FAILURE
    arm: str = ""  # the move group whose actions run it ('' : the first arm's)
    together: tuple[MissionStep, ...] = ()  # steps of different arms run at the same time (this step is them)


def _on_failure(entry: Mapping, at: str, groups: int | None) -> str:
    value = entry.get("on_failure", "stop")
    if value not in ON_FAILURE:
        raise ConfigError(f"{at}.on_failure: {value!r} is not one of {', '.join(ON_FAILURE)}")
    if value == "next_group" and (groups is None or groups < 2):
        raise ConfigError(
            f"{at}.on_failure: next_group needs a pick and place whose place names two slots groups or more "
            f"(slots_group_names)"
        )
    return value


def parse_mission(data: Any, where: str = "mission", nested: bool = False) -> list[MissionStep]:
    """The steps of a `mission:` list; ConfigError names the step and key."""
    if not isinstance(data, list) or not data:
        raise ConfigError(f"{where}: a non-empty list of steps is expected")
    steps = []
    for i, entry in enumerate(data):
        at = f"{where}[{i}]"
        if not isinstance(entry, Mapping):
            raise ConfigError(f"{at}: a step is a mapping")
        if "together" in entry:
            if nested or set(entry) != {"together"}:
                raise ConfigError(f"{at}: a together step is {{together: [steps of different arms]}}, not nested")
            inner = parse_mission(entry["together"], f"{at}.together", nested=True)
            arms = [s.arm for s in inner]
            if len(inner) < 2 or "" in arms or len(set(arms)) < len(arms):
                raise ConfigError(
                    f"{at}.together: two steps or more, each naming a different arm (arm: ...), got {arms}"
                )
            steps.append(MissionStep(together=tuple(inner)))
            continue
        arm = entry.get("arm", "")
        if not isinstance(arm, str):
            raise ConfigError(f"{at}.arm: the name of an arm's move group, got {arm!r}")
        if "action" in entry:
            unknown = set(entry) - {"action", "params", "on_failure", "arm"}
            params = entry.get("params") or {}
            if unknown or not isinstance(params, Mapping):
                raise ConfigError(f"{at}: an action step is {{action, params, on_failure}} (params a mapping)")
            steps.append(
                MissionStep(str(entry["action"]), dict(params), on_failure=_on_failure(entry, at, None), arm=arm)
            )
            continue
        unknown = set(entry) - {"pick", "place", "repeat", "on_failure", "arm"}
        if unknown or "pick" not in entry or "place" not in entry:
            raise ConfigError(f"{at}: a step is {{action, params, on_failure}} or {{pick, place, repeat, on_failure}}")
        pick, place = entry["pick"] or {}, entry["place"] or {}
        if not isinstance(pick, Mapping) or not isinstance(place, Mapping):
            raise ConfigError(f"{at}: pick and place take mappings of their parameters")
        groups = place.get("slots_group_names")
        count = len(groups) if isinstance(groups, list) else 0
        steps.append(
            MissionStep(
                pick=dict(pick),
                place=dict(place),
                repeat=bool(entry.get("repeat", False)),
                on_failure=_on_failure(entry, at, count),
                arm=arm,
            )
        )
    return steps


@dataclass(frozen=True)
class Record:
    """One action of a mission, as the report shows it."""

    action: str
    object: str
    box: str
    grasp: str
    slot: str
    location: str
    result: str
    message: str
    planning_ms: float
    execution_s: float
    path_length: float
    ok: bool

    @classmethod
    def of(cls, result: ActionResult) -> Record:
        """The record of an action's result."""
        return cls(
            result.action,
            result.object,
            result.box,
            result.grasp,
            result.slot,
            result.location,
            result.code.name,
            result.message,
            1000.0 * result.planning_time,
            result.actual_duration,
            result.path_length,
            bool(result),
        )


@dataclass
class MissionReport:
    """What a mission did: one record per action, whether it succeeded, how long it took."""

    records: list[Record] = field(default_factory=list)
    ok: bool = False
    duration: float = 0.0
    message: str = ""
    handled: list[str] = field(default_factory=list)  # failures a step's on_failure went on from

    def table(self) -> str:
        """A table of the actions, one row each."""
        head = ("#", "action", "object", "from", "grasp", "slot / location", "result", "planning ms", "execution s")
        rows = [
            (
                str(i + 1),
                r.action,
                r.object or "-",
                r.box or "-",
                r.grasp or "-",
                r.slot or r.location or "-",
                r.result,
                f"{r.planning_ms:.0f}",
                f"{r.execution_s:.2f}",
            )
            for i, r in enumerate(self.records)
        ]
        widths = [max(len(x) for x in column) for column in zip(head, *rows)]
        line = lambda cells: "  ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip()  # noqa: E731
        return "\n".join([line(head), line(["-" * w for w in widths]), *map(line, rows)])

    def summary(self) -> str:
        """One line: the outcome, counts and times."""
        planning = sum(r.planning_ms for r in self.records)
        state = "SUCCEEDED" if self.ok else "FAILED"
        handled = f", {len(self.handled)} failure(s) gone on from" if self.handled else ""
        return (
            f"mission {state}: {len(self.records)} actions ({sum(r.ok for r in self.records)} succeeded{handled}) "
            f"in {self.duration:.1f} s, {planning / 1000.0:.2f} s planning; {self.message}"
        )

    def write_json(self, path: Path, extra: Mapping[str, Any] | None = None) -> None:
        """The report as JSON (records, outcome, times, and `extra`)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        document = {
            "ok": self.ok,
            "duration_s": self.duration,
            "message": self.message,
            "handled_failures": self.handled,
            **(extra or {}),
        }
        document["actions"] = [asdict(r) for r in self.records]
        path.write_text(json.dumps(document, indent=2))


Run = Callable[[str, Mapping[str, Any]], ActionResult]


def run_mission(
    steps: list[MissionStep],
    run: Run,
    on_record: Callable[[Record], None] | None = None,
    arms: Mapping[str, Run] | None = None,
) -> MissionReport:
    """Runs the steps in order, each through `run` or, when it names an arm, through `arms[arm]`; a
    failure does what its step's on_failure says (the report says which)."""
    report = MissionReport()
    started = time.monotonic()

    def keep(result: ActionResult) -> ActionResult:
        record = Record.of(result)
        report.records.append(record)
        if on_record is not None:
            on_record(record)
        return result

    lock = threading.Lock()

    def kept(result: ActionResult) -> ActionResult:  # steps run at once record in turn
        with lock:
            return keep(result)

    try:
        for i, step in enumerate(steps):
            if step.together:
                failures = _run_together(step.together, run, arms or {}, kept)
            else:
                failure = _run_step(step, (arms or {}).get(step.arm, run), keep)
                failures = [] if failure is None else [(step, failure)]
            stop = False
            for inner, failure in failures:
                failure = f"step {i + 1} ({inner.arm + ' ' if inner.arm else ''}{failure})"
                if inner.on_failure != "next":
                    report.message = f"{failure} failed"
                    stop = True
                else:
                    report.handled.append(failure)
            if stop:
                return report
        report.ok = True
        report.message = f"all {len(steps)} steps done"
        return report
    finally:
        report.duration = time.monotonic() - started


def _run_together(
    steps: tuple[MissionStep, ...], run: Run, arms: Mapping[str, Run], keep: Callable[[ActionResult], ActionResult]
) -> list[tuple[MissionStep, str]]:
    """Each step on its own arm at the same time; what failed, once all have ended."""
    failures: list[tuple[MissionStep, str]] = []
    workers = [
        threading.Thread(
            target=lambda s=step: failures.extend([(s, f)] if (f := _run_step(s, arms.get(s.arm, run), keep)) else []),
            name=f"mission {step.arm}",
        )
        for step in steps
    ]
    for worker in workers:
        worker.start()
    for worker in workers:
        worker.join()
    return failures


def _run_step(step: MissionStep, run: Run, keep: Callable[[ActionResult], ActionResult]) -> str | None:
    """One step; what failed, in words (None: the step is done)."""
    if step.action:
        result = keep(run(step.action, step.params))
        return None if result else f"{step.action}: {result.message}"
    full: set[str] = set()  # next_group: groups that answered FULL are not tried again
    for round_ in range(MAX_ROUNDS if step.repeat else 1):
        picked = run("pick", step.pick or {})
        if step.repeat and round_ > 0 and picked.code is Code.NO_OBJECTS_FOUND:
            return None  # nothing left to pick: the step is done (not a failed action)
        keep(picked)
        if not picked:
            return f"pick, round {round_ + 1}: {picked.message}"
        place = {"object_name": picked.object, **(step.place or {})}
        if step.on_failure != "next_group":
            placed = keep(run("place", place))
            if not placed:
                return f"place {picked.object}: {placed.message}"
            continue
        groups = [g for g in place["slots_group_names"] if g not in full]
        for group in groups:
            placed = keep(run("place", {**place, "slots_group_names": [group]}))
            if placed:
                break
            if placed.code is Code.FULL:
                full.add(group)
        else:
            return f"place {picked.object}: no slots group of {', '.join(place['slots_group_names'])} took it"
    return None
