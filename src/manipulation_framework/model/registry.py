"""Registries of plug-ins chosen by name from YAML (IK solvers, planners, skills, heuristics ...).

A plug-in says its name once, in its own attribute (`name`, or the attribute the registry reads),
and registers with the bare decorator:

    @SKILLS.register
    class Wait(Skill):
        name = "wait"

A function plug-in is registered under its function's name. `register("name")` is for what has no
name of its own (a planner's PlannerSpec); given to a class that has one, the two must agree.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterator
from typing import Generic, TypeVar, overload

from .errors import DuplicateNameError, InvalidNameError, UnknownNameError

T = TypeVar("T")


class Registry(Generic[T]):
    """Named plug-ins of one kind, filled by the `register` decorator; `key` is the attribute that
    holds a plug-in's name."""

    def __init__(self, kind: str, key: str = "name") -> None:
        self.kind = kind
        self.key = key
        self._entries: dict[str, T] = {}

    @overload
    def register(self, entry: str) -> Callable[[T], T]: ...

    @overload
    def register(self, entry: T) -> T: ...

    def register(self, entry):
        """`@register`: the plug-in under its own name; `register("name")(thing)`: a thing without a
        name of its own under `name`. Names are unique (DuplicateNameError)."""
        if isinstance(entry, str):
            name = entry
            return lambda thing: self._add(name, thing)
        return self._add(self.name_of(entry), entry)

    def name_of(self, entry: object) -> str:
        """The name a plug-in gives itself: its `key` attribute, else a function's name."""
        name = getattr(entry, self.key, None)
        if name is None and inspect.isfunction(entry):
            name = entry.__name__
        if not isinstance(name, str) or not name:
            raise InvalidNameError(
                f"{self.kind} {entry!r} has no {self.key} of its own: give it one, or register it with register('name')"
            )
        return name

    def _add(self, name: str, entry: T) -> T:
        own = getattr(entry, self.key, None)
        if isinstance(own, str) and own and own != name:
            raise InvalidNameError(f"{self.kind} {entry!r} is called {own!r}: it cannot be registered as {name!r}")
        if name in self._entries:
            raise DuplicateNameError(f"{self.kind} {name!r} is registered twice")
        self._entries[name] = entry
        return entry

    def get(self, name: str) -> T:
        """The plug-in called `name`; raises UnknownNameError listing the known names."""
        try:
            return self._entries[name]
        except KeyError:
            raise UnknownNameError(
                f"unknown {self.kind} {name!r} (known: {', '.join(sorted(self._entries))})"
            ) from None

    def names(self) -> list[str]:
        """Registered names, in registration order."""
        return list(self._entries)

    def __iter__(self) -> Iterator[tuple[str, T]]:
        return iter(self._entries.items())

    def __contains__(self, name: object) -> bool:
        return name in self._entries
