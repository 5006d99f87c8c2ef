"""A configuration manager in the style of cnr_ros_control (the controller switcher of the first paper).

A configuration is a named set of components (a hardware interface and a controller) and the
configurations it depends on (`control_configurations` on the parameter server). Starting one
is one SwitchController transaction: the controllers of the configuration that runs now and
not of the new one stop, the new one's start (loaded first when needed). Strictness, as cnr's
README: BEST_EFFORT (1) leaves a controller that is already running running, STRICT (2) is
ros_control's (asking to start a running controller fails), FORCE_RESTART (0) restarts the
running ones. Works over any controller manager: the simulated one or a real one's services.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from ..model.errors import ConfigError
from .controller_manager import ControllerInfo

FORCE_RESTART, BEST_EFFORT, STRICT = 0, 1, 2


class ControllerManagerClient(Protocol):
    """What the configuration manager needs of a controller manager."""

    def list(self) -> list[ControllerInfo]:
        """Loaded controllers and their states."""
        ...

    def load(self, name: str) -> tuple[bool, str]:
        """Loads a controller."""
        ...

    def switch(self, start: Sequence[str], stop: Sequence[str], strictness: int) -> tuple[bool, str]:
        """One switch transaction."""
        ...


@dataclass(frozen=True)
class Component:
    """A controller on a hardware interface."""

    hardware_interface: str
    controller: str
    description: str = ""


@dataclass(frozen=True)
class Configuration:
    """A named set of components, with the configurations it depends on; `hidden` ones are bases."""

    name: str
    components: tuple[Component, ...]
    depends: tuple[str, ...] = ()
    hidden: bool = False


@dataclass(frozen=True)
class ConfigurationState:
    """A configuration as configuration_msgs/ConfigurationComponent lists it."""

    name: str
    state: str  # "running" | "loaded" | "unloaded"
    hardware_interfaces: tuple[str, ...]
    controllers: tuple[str, ...]
    hidden: bool


def parse_configurations(data: Any, where: str = "control_configurations") -> list[Configuration]:
    """The configurations of the `control_configurations` parameter (a list); ConfigError names the entry."""
    if not isinstance(data, list) or not data:
        raise ConfigError(f"{where}: a non-empty list of configurations is required")
    out: list[Configuration] = []
    for i, entry in enumerate(data):
        at = f"{where}[{i}]"
        if not isinstance(entry, Mapping) or not isinstance(entry.get("name"), str) or not entry["name"]:
            raise ConfigError(f"{at}: a configuration is a mapping with a name")
        unknown = set(entry) - {"name", "components", "depends", "hidden"}
        if unknown:
            raise ConfigError(f"{at}: unknown key(s) {sorted(unknown)}")
        components = []
        for k, comp in enumerate(entry.get("components") or []):
            if not isinstance(comp, Mapping) or not comp.get("controller") or not comp.get("hardware_interface"):
                raise ConfigError(f"{at}.components[{k}]: hardware_interface and controller are required")
            components.append(
                Component(str(comp["hardware_interface"]), str(comp["controller"]), str(comp.get("description", "")))
            )
        out.append(
            Configuration(
                entry["name"], tuple(components), tuple(entry.get("depends") or ()), bool(entry.get("hidden", False))
            )
        )
    names = [c.name for c in out]
    for c in out:
        if names.count(c.name) > 1:
            raise ConfigError(f"{where}: configuration {c.name!r} is declared twice")
        for dep in c.depends:
            if dep not in names:
                raise ConfigError(f"{where}: configuration {c.name!r} depends on unknown {dep!r}")
    return out


class ConfigurationManager:
    """Starts, stops and lists configurations over a controller manager; thread-safe."""

    def __init__(self, configurations: Sequence[Configuration], controllers: ControllerManagerClient) -> None:
        self.configurations = {c.name: c for c in configurations}
        self.controllers = controllers
        self.active: str | None = None
        self._lock = threading.Lock()
        for name in self.configurations:
            self.members(name)  # dependency cycles are configuration errors

    def members(self, name: str, seen: tuple[str, ...] = ()) -> list[str]:
        """The controllers of a configuration and of those it depends on, in order."""
        if name in seen:
            raise ConfigError(f"control_configurations: dependency cycle {' -> '.join((*seen, name))}")
        config = self.configurations[name]
        out: list[str] = []
        for dep in config.depends:
            out += [c for c in self.members(dep, (*seen, name)) if c not in out]
        out += [comp.controller for comp in config.components if comp.controller not in out]
        return out

    def _all_members(self) -> set[str]:
        return {c for name in self.configurations for c in self.members(name)}

    def start(self, name: str, strictness: int) -> tuple[bool, str]:
        """Starts configuration `name` in one switch transaction (see the module docstring)."""
        if strictness not in (FORCE_RESTART, BEST_EFFORT, STRICT):
            return False, f"strictness must be 0 (FORCE_RESTART), 1 (BEST_EFFORT) or 2 (STRICT), got {strictness}"
        if name not in self.configurations:
            known = ", ".join(sorted(self.configurations))
            return False, f"unknown configuration {name!r} (known: {known})"
        with self._lock:
            wanted = self.members(name)
            states = {c.name: c.state for c in self.controllers.list()}
            for controller in wanted:
                if controller not in states:
                    ok, message = self.controllers.load(controller)
                    if not ok:
                        return False, f"configuration {name!r}: {message}"
                    states[controller] = "stopped"
            running = {c for c, s in states.items() if s == "running"}
            # what runs now of any configuration and is not wanted stops (the active one, or one
            # started before this manager was)
            stop = sorted((running & self._all_members()) - set(wanted))
            if strictness == FORCE_RESTART:
                stop += [c for c in wanted if c in running]
                start = list(wanted)
            elif strictness == BEST_EFFORT:
                start = [c for c in wanted if c not in running]
            else:
                start = list(wanted)
            ok, message = self.controllers.switch(start, stop, 2 if strictness == STRICT else 1)
            if not ok:
                return False, f"configuration {name!r}: {message}"
            self.active = name
            return True, f"configuration {name!r} running ({message})"

    def stop(self, strictness: int) -> tuple[bool, str]:
        """Stops the running configuration's controllers (those of the configurations it depends on too)."""
        with self._lock:
            if self.active is None:
                return True, "no configuration is running"
            running = {c.name for c in self.controllers.list() if c.state == "running"}
            stop = [c for c in self.members(self.active) if c in running]
            ok, message = self.controllers.switch([], stop, 2 if strictness == STRICT else 1)
            if not ok:
                return False, f"stopping {self.active!r}: {message}"
            stopped, self.active = self.active, None
            return True, f"configuration {stopped!r} stopped ({message})"

    def list(self) -> list[ConfigurationState]:
        """Every configuration and whether it runs (all its controllers running) or is loaded."""
        states = {c.name: c.state for c in self.controllers.list()}
        out = []
        for name, config in self.configurations.items():
            members = self.members(name)
            if all(states.get(c) == "running" for c in members) and self.active in (None, name):
                state = "running"
            elif all(c in states for c in members):
                state = "loaded"
            else:
                state = "unloaded"
            interfaces = tuple(dict.fromkeys(comp.hardware_interface for comp in config.components))
            out.append(ConfigurationState(name, state, interfaces, tuple(members), config.hidden))
        return out
