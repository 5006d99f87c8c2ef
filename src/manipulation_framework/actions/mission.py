"""A mission (the main job): steps of actions from YAML, run one after the other until one fails.

mission:
- action: go_to                       # any action by name, with its parameters
  params: {location_names: [home]}
- pick: {object_types: [cube]}        # a pick and a place, repeated while there is something to pick
  place: {slots_group_names: [tray]}
  repeat: true

A repeated pick-and-place ends well when its pick finds nothing (NO_OBJECTS_FOUND) after at least one
round; any other failure ends the mission. The runner takes any `run(name, params) -> ActionResult`,
the Action Manager in process or an actionlib client.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..model.codes import Code
from ..model.errors import ConfigError
from .base import ActionResult

MAX_ROUNDS = 1000  # a repeated step that never runs out of objects stops here


@dataclass(frozen=True)
class MissionStep:
    """One step: an action, or a pick then a place (repeated while objects are found)."""

    action: str = ""
    params: Mapping[str, Any] = field(default_factory=dict)
    pick: Mapping[str, Any] | None = None
    place: Mapping[str, Any] | None = None
    repeat: bool = False


def parse_mission(data: Any, where: str = "mission") -> list[MissionStep]:
    """The steps of a `mission:` list; ConfigError names the step and key."""
    if not isinstance(data, list) or not data:
        raise ConfigError(f"{where}: a non-empty list of steps is expected")
    steps = []
    for i, entry in enumerate(data):
        at = f"{where}[{i}]"
        if not isinstance(entry, Mapping):
            raise ConfigError(f"{at}: a step is a mapping")
        if "action" in entry:
            unknown = set(entry) - {"action", "params"}
            params = entry.get("params") or {}
            if unknown or not isinstance(params, Mapping):
                raise ConfigError(f"{at}: an action step is {{action, params}} (params a mapping)")
            steps.append(MissionStep(str(entry["action"]), dict(params)))
            continue
        unknown = set(entry) - {"pick", "place", "repeat"}
        if unknown or "pick" not in entry or "place" not in entry:
            raise ConfigError(f"{at}: a step is {{action, params}} or {{pick, place, repeat}}")
        pick, place = entry["pick"] or {}, entry["place"] or {}
        if not isinstance(pick, Mapping) or not isinstance(place, Mapping):
            raise ConfigError(f"{at}: pick and place take mappings of their parameters")
        steps.append(MissionStep(pick=dict(pick), place=dict(place), repeat=bool(entry.get("repeat", False))))
    return steps


@dataclass(frozen=True)
class Record:
    """One action of a mission, as the report shows it."""

    action: str
    object: str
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

    def table(self) -> str:
        """A table of the actions, one row each."""
        head = ("#", "action", "object", "grasp", "slot / location", "result", "planning ms", "execution s")
        rows = [
            (
                str(i + 1),
                r.action,
                r.object or "-",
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
        return (
            f"mission {state}: {len(self.records)} actions ({sum(r.ok for r in self.records)} succeeded) in "
            f"{self.duration:.1f} s, {planning / 1000.0:.2f} s planning; {self.message}"
        )

    def write_json(self, path: Path, extra: Mapping[str, Any] | None = None) -> None:
        """The report as JSON (records, outcome, times, and `extra`)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        document = {"ok": self.ok, "duration_s": self.duration, "message": self.message, **(extra or {})}
        document["actions"] = [asdict(r) for r in self.records]
        path.write_text(json.dumps(document, indent=2))


Run = Callable[[str, Mapping[str, Any]], ActionResult]


def run_mission(steps: list[MissionStep], run: Run, on_record: Callable[[Record], None] | None = None) -> MissionReport:
    """Runs the steps in order; stops at the first failure (the report says which)."""
    report = MissionReport()
    started = time.monotonic()

    def keep(result: ActionResult) -> ActionResult:
        record = Record.of(result)
        report.records.append(record)
        if on_record is not None:
            on_record(record)
        return result

    def do(name: str, params: Mapping[str, Any]) -> ActionResult:
        return keep(run(name, params))

    try:
        for i, step in enumerate(steps):
            if step.action:
                result = do(step.action, step.params)
                if not result:
                    report.message = f"step {i + 1} ({step.action}) failed: {result.message}"
                    return report
                continue
            for round_ in range(MAX_ROUNDS if step.repeat else 1):
                picked = run("pick", step.pick or {})
                if step.repeat and round_ > 0 and picked.code is Code.NO_OBJECTS_FOUND:
                    break  # nothing left to pick: the step is done (not a failed action)
                keep(picked)
                if not picked:
                    report.message = f"step {i + 1} (pick, round {round_ + 1}) failed: {picked.message}"
                    return report
                placed = do("place", {"object_name": picked.object, **(step.place or {})})
                if not placed:
                    report.message = f"step {i + 1} (place {picked.object}) failed: {placed.message}"
                    return report
        report.ok = True
        report.message = f"all {len(steps)} steps done"
        return report
    finally:
        report.duration = time.monotonic() - started
