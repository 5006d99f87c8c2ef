"""Simulated tools with named properties: the first paper's screwdriver (torque, rpm, on/off).

A tool is commanded by id: `start` (with a named property or explicit torque and rpm), `stop`, or
`set` (change the property while it runs). Every answer carries one of the tool's own codes.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ..model.errors import ConfigError
from .faults import Faults

# ToolCommand result codes (srv/ToolCommand.srv has the same values)
TOOL_SUCCESS, UNKNOWN_TOOL, UNKNOWN_PROPERTY, OUT_OF_RANGE, TOOL_FAULT, INVALID_COMMAND = 0, -1, -2, -3, -4, -5
ACTIONS = ("start", "stop", "set")


@dataclass(frozen=True)
class ToolProperty:
    """A named working point of a tool."""

    torque: float  # N m
    rpm: float


@dataclass
class SimTool:
    """One tool: its limits, named properties and state."""

    name: str
    torque_range: tuple[float, float] = (0.0, 10.0)
    rpm_range: tuple[float, float] = (0.0, 1200.0)
    properties: dict[str, ToolProperty] = field(default_factory=dict)
    running: bool = False
    torque: float = 0.0
    rpm: float = 0.0


@dataclass(frozen=True)
class ToolAnswer:
    """The outcome of a tool command."""

    code: int
    message: str
    running: bool = False
    torque: float = 0.0
    rpm: float = 0.0


def parse_tools(data: Mapping[str, Any] | None, where: str = "tools") -> dict[str, SimTool]:
    """Tools from `{<id>: {torque_range: [lo, hi], rpm_range: [lo, hi], properties: {<id>: {torque, rpm}}}}`."""
    tools = {}
    for name, spec in (data or {}).items():
        at = f"{where}.{name}"
        if not isinstance(spec, Mapping):
            raise ConfigError(f"{at}: a tool is a mapping")
        unknown = set(spec) - {"torque_range", "rpm_range", "properties"}
        if unknown:
            raise ConfigError(f"{at}: unknown key(s) {sorted(unknown)}")
        try:
            tool = SimTool(
                str(name),
                tuple(float(v) for v in spec.get("torque_range", (0.0, 10.0))),
                tuple(float(v) for v in spec.get("rpm_range", (0.0, 1200.0))),
                {
                    str(p): ToolProperty(float(v["torque"]), float(v["rpm"]))
                    for p, v in (spec.get("properties") or {}).items()
                },
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{at}: {exc}") from None
        for pid, prop in tool.properties.items():
            if _out_of_range(tool, prop.torque, prop.rpm):
                raise ConfigError(f"{at}.properties.{pid}: {_out_of_range(tool, prop.torque, prop.rpm)}")
        tools[tool.name] = tool
    return tools


def _items(mapping: Mapping | None) -> list:
    return list((mapping or {}).items())


def _out_of_range(tool: SimTool, torque: float, rpm: float) -> str | None:
    (t0, t1), (r0, r1) = tool.torque_range, tool.rpm_range
    if not (math.isfinite(torque) and t0 <= torque <= t1):
        return f"torque {torque} N m is outside [{t0:g}, {t1:g}]"
    if not (math.isfinite(rpm) and r0 <= rpm <= r1):
        return f"rpm {rpm} is outside [{r0:g}, {r1:g}]"
    return None


class ToolBox:
    """The cell's tools, commanded by id; thread-safe."""

    def __init__(self, tools: Mapping[str, SimTool], faults: Faults | None = None) -> None:
        self.tools = dict(tools)
        self.faults = faults or Faults()
        self._lock = threading.Lock()

    def command(
        self, tool_id: str, action: str, property_id: str = "", torque: float = math.nan, rpm: float = math.nan
    ) -> ToolAnswer:
        """Starts, stops or sets a tool; the answer's code says what went wrong, if anything."""
        with self._lock:
            tool = self.tools.get(tool_id)
            if tool is None:
                return ToolAnswer(UNKNOWN_TOOL, f"unknown tool {tool_id!r} (tools: {sorted(self.tools)})")
            if action not in ACTIONS:
                return ToolAnswer(
                    INVALID_COMMAND, f"tool {tool_id!r}: unknown action {action!r} (valid: {', '.join(ACTIONS)})"
                )
            fault = self.faults.get(tool_id)
            if fault is not None and fault.kind == "fail":
                tool.running = False
                return ToolAnswer(TOOL_FAULT, f"tool {tool_id!r}: injected fault: the tool reports an error")
            if action == "stop":
                tool.running, tool.torque, tool.rpm = False, 0.0, 0.0
                return ToolAnswer(TOOL_SUCCESS, f"tool {tool_id!r} stopped")
            if property_id:
                prop = tool.properties.get(property_id)
                if prop is None:
                    return ToolAnswer(
                        UNKNOWN_PROPERTY,
                        f"tool {tool_id!r} has no property {property_id!r} (properties: {sorted(tool.properties)})",
                    )
                torque, rpm = prop.torque, prop.rpm
            elif action == "set" or not (math.isnan(torque) and math.isnan(rpm)):
                torque = tool.torque if math.isnan(torque) else torque
                rpm = tool.rpm if math.isnan(rpm) else rpm
            else:
                return ToolAnswer(INVALID_COMMAND, f"tool {tool_id!r}: start needs a property or torque and rpm")
            problem = _out_of_range(tool, torque, rpm)
            if problem:
                return ToolAnswer(OUT_OF_RANGE, f"tool {tool_id!r}: {problem}")
            if action == "set" and not tool.running:
                return ToolAnswer(INVALID_COMMAND, f"tool {tool_id!r} is not running: start it first")
            tool.running, tool.torque, tool.rpm = True, torque, rpm
            verb = "running" if action == "start" else "set"
            return ToolAnswer(
                TOOL_SUCCESS, f"tool {tool_id!r} {verb} at {torque:g} N m, {rpm:g} rpm", True, torque, rpm
            )

    def state(self, tool_id: str) -> SimTool | None:
        """The tool `tool_id` (its state), if it exists."""
        with self._lock:
            return self.tools.get(tool_id)
