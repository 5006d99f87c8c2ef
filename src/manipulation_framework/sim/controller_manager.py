"""A controller manager with ros_control's semantics over the simulated hardware.

Controllers are declared by name with their parameters (type, joints, ...), as on a real
robot's parameter server; `load` makes one, `unload` removes a stopped one, `switch` stops and
starts sets of them in one transaction between two control cycles. STRICT fails (changing
nothing) on any unknown, unloaded, already running or not running controller; BEST_EFFORT skips
those. Either way a switch that would leave two running controllers claiming one joint is refused.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from ..model.errors import ConfigError
from .controllers import CONTROLLER_TYPES, Controller, SimContext, make_controller

BEST_EFFORT, STRICT = 1, 2


@dataclass(frozen=True)
class ControllerInfo:
    """A loaded controller as controller_manager_msgs/ControllerState describes it."""

    name: str
    type: str
    state: str  # "running" | "stopped"
    hardware_interface: str
    resources: tuple[str, ...]


class ControllerManager:
    """Loads, unloads, switches and updates the simulated controllers; thread-safe."""

    def __init__(self, declared: Mapping[str, Mapping[str, Any]], context: SimContext) -> None:
        self.declared = {name: dict(params) for name, params in declared.items()}
        self.context = context
        self._loaded: dict[str, Controller] = {}
        self._lock = threading.RLock()

    # ---- the services ---------------------------------------------------------------------
    def load(self, name: str) -> tuple[bool, str]:
        """Loads a declared controller (stopped)."""
        with self._lock:
            if name in self._loaded:
                return False, f"controller {name!r} is already loaded"
            if name not in self.declared:
                return False, f"controller {name!r} is not declared (declared: {sorted(self.declared)})"
            try:
                self._loaded[name] = make_controller(name, self.declared[name], self.context)
            except ConfigError as exc:
                return False, str(exc)
            return True, f"loaded {name!r}"

    def unload(self, name: str) -> tuple[bool, str]:
        """Unloads a stopped controller."""
        with self._lock:
            controller = self._loaded.get(name)
            if controller is None:
                return False, f"controller {name!r} is not loaded"
            if controller.running:
                return False, f"controller {name!r} is running: stop it before unloading"
            del self._loaded[name]
            return True, f"unloaded {name!r}"

    def switch(self, start: Iterable[str], stop: Iterable[str], strictness: int) -> tuple[bool, str]:
        """Stops `stop` and starts `start` in one transaction (ros_control's switch_controller)."""
        start, stop = list(dict.fromkeys(start)), list(dict.fromkeys(stop))
        now = self.context.clock()
        if strictness not in (BEST_EFFORT, STRICT):
            return False, f"strictness must be BEST_EFFORT (1) or STRICT (2), got {strictness}"
        with self._lock:
            problems = []
            to_stop, to_start = [], []
            for name in stop:
                controller = self._loaded.get(name)
                if controller is None:
                    problems.append(f"cannot stop {name!r}: not loaded")
                elif not controller.running:
                    problems.append(f"cannot stop {name!r}: not running")
                else:
                    to_stop.append(controller)
            for name in start:
                controller = self._loaded.get(name)
                if controller is None:
                    problems.append(f"cannot start {name!r}: not loaded")
                elif controller.running and controller not in to_stop:
                    problems.append(f"cannot start {name!r}: already running")
                else:
                    to_start.append(controller)
            if problems and strictness == STRICT:
                return False, "STRICT switch refused, nothing changed: " + "; ".join(problems)
            conflict = self._conflict(to_start, to_stop)
            if conflict:
                return False, f"switch refused, nothing changed: {conflict}"
            for controller in to_stop:
                controller.stop(now)
            for controller in to_start:
                controller.start(now)
            done = [f"stopped {c.name!r}" for c in to_stop] + [f"started {c.name!r}" for c in to_start]
            skipped = f" (skipped: {'; '.join(problems)})" if problems else ""
            return True, (", ".join(done) or "nothing to switch") + skipped

    def _conflict(self, to_start: list[Controller], to_stop: list[Controller]) -> str | None:
        """Two controllers that would run together and claim one joint, named."""
        staying = [c for c in self._loaded.values() if c.running and c not in to_stop]
        owner: dict[str, str] = {}
        for controller in staying + [c for c in to_start if c not in staying]:
            for joint in controller.joints:
                if joint in owner:
                    return f"{controller.name!r} and {owner[joint]!r} would both claim {joint!r}"
                owner[joint] = controller.name
        return None

    def list(self) -> list[ControllerInfo]:
        """Every loaded controller, by name."""
        with self._lock:
            return [
                ControllerInfo(
                    c.name,
                    c.type_name,
                    "running" if c.running else "stopped",
                    c.hardware_interface,
                    c.joints,
                )
                for c in sorted(self._loaded.values(), key=lambda c: c.name)
            ]

    def types(self) -> list[str]:
        """The controller types this manager can load."""
        return CONTROLLER_TYPES.names()

    # ---- in the control loop --------------------------------------------------------------
    def controller(self, name: str) -> Controller | None:
        """The loaded controller `name`, if loaded."""
        with self._lock:
            return self._loaded.get(name)

    def update(self, now: float, dt: float) -> None:
        """One control cycle of every running controller (switches happen between cycles)."""
        with self._lock:
            running = [c for c in self._loaded.values() if c.running]
        for controller in running:
            controller.update(now, dt)
