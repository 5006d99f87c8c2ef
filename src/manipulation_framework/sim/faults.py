"""Faults injected into the simulated cell for tests: set by parameters at start or by a service.

- a trajectory controller, `abort_at` (value: a fraction of the trajectory's duration): the goal
  is aborted there (PATH_TOLERANCE_VIOLATED) and the arm stopped;
- a trajectory controller, `no_answer`: goals are accepted, the arm does not move, no result comes;
- a gripper controller, `fail_to_close`: closing goals are aborted, the fingers do not move;
- a tool, `fail`: the tool reports a fault (TOOL_FAULT) on its next command.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from dataclasses import dataclass

from ..model.errors import ConfigError

KINDS = {"abort_at", "no_answer", "fail_to_close", "fail"}


@dataclass(frozen=True)
class Fault:
    """One injected fault."""

    kind: str
    value: float = 0.0


class Faults:
    """The faults in force, by target name; thread-safe."""

    def __init__(self, initial: Mapping[str, Mapping] | None = None) -> None:
        self._lock = threading.Lock()
        self._faults: dict[str, Fault] = {}
        for target, data in (initial or {}).items():
            self.set(target, str(data.get("kind", "")), float(data.get("value", 0.0)))

    def set(self, target: str, kind: str, value: float = 0.0) -> None:
        """Injects a fault (`kind` "none" clears the target's); ConfigError on an unknown kind or value."""
        if kind == "none":
            with self._lock:
                self._faults.pop(target, None)
            return
        if kind not in KINDS:
            raise ConfigError(f"unknown fault {kind!r} for {target!r} (known: none, {', '.join(sorted(KINDS))})")
        if kind == "abort_at" and not 0.0 <= value <= 1.0:
            raise ConfigError(f"fault abort_at for {target!r}: the fraction must be in [0, 1], got {value}")
        with self._lock:
            self._faults[target] = Fault(kind, value)

    def get(self, target: str) -> Fault | None:
        """The fault injected into `target`, if any."""
        with self._lock:
            return self._faults.get(target)

    def clear(self) -> None:
        """Removes every fault."""
        with self._lock:
            self._faults.clear()
