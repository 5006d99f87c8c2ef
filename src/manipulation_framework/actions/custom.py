"""Custom actions: sequences of skills declared in YAML, or Python classes named in the configuration.

actions:
  custom:
    screw:
      parameters: {location: required, property: M4, depth: 0.02}   # required: no default
      steps:
        - {phase: approaching, skill: move_to, params: {location: $location, phase: approach}}
        - {phase: screwing, skill: tool, params: {tool_id: screwdriver, action: start, property_id: $property}}
  python:
    my_action: my_package.my_module:MyAction    # an Action subclass

Everything is checked when the configuration is loaded (ConfigError with the file and key): every
step names a registered skill and only parameters it has, every `$name` is a declared parameter.
A request then gives parameter values by name (unknown or missing ones are refused). No code is
loaded from a request: Python actions come from the configuration only.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..model.errors import ConfigError
from ..model.names import shown
from ..model.params import Declaration, declared
from ..skills.base import SKILLS
from .base import ACTIONS, Action, ActionContext


@dataclass(frozen=True)
class Step:
    """One skill of a sequence, with its parameters (values or `$references`)."""

    phase: str
    skill: str
    params: Mapping[str, Any]


@dataclass(frozen=True)
class SequenceSpec:
    """A custom action declared in YAML: its parameters (`name: default`; `required` or null: none)."""

    name: str
    parameters: Declaration
    steps: tuple[Step, ...]


def _references(value: Any) -> list[str]:
    if isinstance(value, str) and value.startswith("$"):
        return [value[1:]]
    if isinstance(value, list):
        return [r for v in value for r in _references(v)]
    if isinstance(value, Mapping):
        return [r for v in value.values() for r in _references(v)]
    return []


def _resolve(value: Any, values: Mapping[str, Any]) -> Any:
    if isinstance(value, str) and value.startswith("$"):
        return values[value[1:]]
    if isinstance(value, list):
        return [_resolve(v, values) for v in value]
    if isinstance(value, Mapping):
        return {k: _resolve(v, values) for k, v in value.items()}
    return value


def parse_sequences(data: Mapping[str, Any] | None, where: str = "actions.custom") -> dict[str, SequenceSpec]:
    """The YAML-declared actions, checked against the skill registry."""
    out = {}
    for name, spec in (data or {}).items():
        at = f"{where}.{name}"
        if name in ACTIONS:
            raise ConfigError(f"{at}: {name!r} is a built-in action")
        if not isinstance(spec, Mapping):
            raise ConfigError(f"{at}: an action is a mapping {{parameters, steps}}")
        unknown = set(spec) - {"parameters", "steps", "description"}
        if unknown:
            raise ConfigError(f"{at}: unknown key(s) {sorted(unknown)}")
        parameters = Declaration.from_defaults(dict(spec.get("parameters") or {}))
        steps = []
        for i, step in enumerate(spec.get("steps") or []):
            sat = f"{at}.steps[{i}]"
            if not isinstance(step, Mapping) or "skill" not in step:
                raise ConfigError(f"{sat}: a step is a mapping with a skill")
            skill = str(step["skill"])
            if skill not in SKILLS:
                raise ConfigError(f"{sat}.skill: unknown skill {skill!r} (known: {', '.join(SKILLS.names())})")
            params = declared(SKILLS.get(skill).Params).parse(
                step.get("params"), f"{sat}.params: skill {skill!r}", ConfigError, partial=True
            )
            undeclared = sorted(set(_references(params)) - set(parameters.names()))
            if undeclared:
                raise ConfigError(f"{sat}.params: ${undeclared[0]} is not one of the action's parameters")
            steps.append(Step(str(step.get("phase", skill)), skill, params))
        if not steps:
            raise ConfigError(f"{at}: an action needs at least one step")
        out[str(name)] = SequenceSpec(str(name), parameters, tuple(steps))
    return out


def python_actions(data: Mapping[str, str] | None, where: str = "actions.python") -> dict[str, type[Action]]:
    """Action classes named `module:Class` in the configuration, imported now."""
    out = {}
    for name, target in (data or {}).items():
        at = f"{where}.{name}"
        if name in ACTIONS:
            raise ConfigError(f"{at}: {name!r} is a built-in action")
        module, _, cls = str(target).partition(":")
        try:
            action = getattr(importlib.import_module(module), cls)
        except (ImportError, AttributeError, ValueError) as exc:
            raise ConfigError(f"{at}: cannot load {target!r}: {exc}") from None
        if not (isinstance(action, type) and issubclass(action, Action)):
            raise ConfigError(f"{at}: {target!r} is not an Action subclass")
        out[str(name)] = action
    return out


class SequenceAction(Action):
    """Runs the steps of a YAML-declared action with the request's parameter values."""

    def __init__(self, spec: SequenceSpec, values: Mapping[str, Any], context: ActionContext) -> None:
        super().__init__(values, context)
        self.spec = spec
        self.name = spec.name
        self.values = spec.parameters.parse(values, f"action {shown(spec.name)}")

    def execute(self) -> str:
        for step in self.spec.steps:
            self.skill(step.phase, step.skill, **_resolve(step.params, self.values))
        return f"{self.spec.name}: {len(self.spec.steps)} steps done"
