"""One parser of the parameters that skills, actions and the pipeline's heuristics take.

A Declaration lists a plug-in's parameters: each with its name, its default (REQUIRED: none) and,
where it is checked, its type. It is read off a parameter dataclass (`declared`: a skill's, an
action's or a heuristic's `Params`) or off a mapping name -> default (`Declaration.from_defaults`:
a YAML-declared action's `parameters:`). `Declaration.parse` checks a mapping against it, and `build`
makes the dataclass of the checked values (its own checks, `__post_init__`, run then).

Every refusal starts with `where` (what the caller names: `skill 'wait'`, `p.yaml: pipeline[2]
(Planning)`), says what is wrong in one wording, and is raised as the caller's error type
(InvalidRequestError for a request, ConfigError or PipelineConfigError for a file):

    {where}: parameters are a mapping, got 3
    {where}: unknown parameter(s) ['speed'] (known: location, phase)
    {where}.planning_time: expected float, got 'fast'
    {where}: missing parameter(s) ['location']
    {where}: <what the dataclass's own checks raised>

A required parameter given as null is missing (the ROS parameter server has no null). Types are
checked where the declaration is `typed` (the pipeline's files), for bool, int, float (an int is
taken as a float) and str parameters.
"""

from __future__ import annotations

import typing
from collections.abc import Callable, Mapping
from dataclasses import MISSING, dataclass, fields
from functools import cache
from typing import Any, TypeVar

from .errors import InvalidRequestError, ManipulationError

T = TypeVar("T")
ErrorType = Callable[[str], ManipulationError]


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: the default of a parameter that has none
REQUIRED: Any = _Required()

#: the types a typed declaration checks (other hints are not checked)
_CHECKED = (bool, int, float, str)


@dataclass(frozen=True)
class Param:
    """One parameter: its name, its default (or a factory of it; REQUIRED: none) and the type a
    value given must have (None: any)."""

    name: str
    default: Any = REQUIRED
    factory: Callable[[], Any] | None = None
    type: type | None = None

    @property
    def required(self) -> bool:
        return self.default is REQUIRED and self.factory is None

    def default_value(self) -> Any:
        return self.factory() if self.factory is not None else self.default

    def checked(self, value: Any, where: str, error: ErrorType) -> Any:
        """`value` as this parameter's type (an int where a float goes is a float); else `error`."""
        kind = self.type
        if kind is None:
            return value
        if kind is bool and isinstance(value, bool):
            return value
        if kind is int and isinstance(value, int) and not isinstance(value, bool):
            return value
        if kind is float and isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        if kind is str and isinstance(value, str):
            return value
        raise error(f"{where}.{self.name}: expected {kind.__name__}, got {value!r}")


@dataclass(frozen=True)
class Declaration:
    """The parameters a plug-in takes, in the order it declares them."""

    params: tuple[Param, ...]

    @classmethod
    def from_defaults(cls, defaults: Mapping[str, Any], required: str = "required") -> Declaration:
        """Parameters of a mapping name -> default; a default of None or `required` marks one required."""
        return cls(tuple(Param(str(k), REQUIRED if v is None or v == required else v) for k, v in defaults.items()))

    def names(self) -> list[str]:
        return [p.name for p in self.params]

    def parse(
        self, data: object, where: str, error: ErrorType = InvalidRequestError, partial: bool = False
    ) -> dict[str, Any]:
        """The values of `data` checked against the declaration, with the defaults of those not given.
        `partial`: only the names are checked (the values are references filled in later), no defaults."""
        data = {} if data is None else data
        if not isinstance(data, Mapping):
            raise error(f"{where}: parameters are a mapping, got {data!r}")
        known = {p.name: p for p in self.params}
        unknown = sorted((k for k in data if k not in known), key=str)
        if unknown:
            raise error(f"{where}: unknown parameter(s) {unknown} (known: {', '.join(sorted(known)) or 'none'})")
        if partial:
            return dict(data)
        values = {k: known[k].checked(v, where, error) for k, v in data.items()}
        missing = [p.name for p in self.params if p.required and values.get(p.name) is None]
        if missing:
            raise error(f"{where}: missing parameter(s) {missing}")
        for p in self.params:
            if p.name not in values:
                values[p.name] = p.default_value()
        return values


@cache
def declared(cls: type, typed: bool = False) -> Declaration:
    """The declaration of a parameter dataclass: its fields, their defaults and (`typed`) their types."""
    hints = typing.get_type_hints(cls) if typed else {}
    return Declaration(
        tuple(
            Param(
                f.name,
                REQUIRED if f.default is MISSING else f.default,
                None if f.default_factory is MISSING else f.default_factory,
                hints[f.name] if hints.get(f.name) in _CHECKED else None,
            )
            for f in fields(cls)
            if f.init
        )
    )


def build(cls: type[T], data: object, where: str, error: ErrorType = InvalidRequestError, typed: bool = False) -> T:
    """The parameter dataclass `cls` of a mapping, checked (see the module's docstring)."""
    values = declared(cls, typed).parse(data, where, error)
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        raise error(f"{where}: {exc}") from None
