"""OMPL geometric planners by name (MoveIt's planner_id, with or without 'kConfigDefault')."""

from __future__ import annotations

from collections.abc import Callable

from ompl import geometric as og

from ..model.errors import ConfigError
from ..model.registry import Registry

PLANNERS: Registry[Callable] = Registry("planner")

for _name, _cls in {
    "RRTConnect": og.RRTConnect,
    "RRT": og.RRT,
    "RRTstar": og.RRTstar,
    "InformedRRTstar": og.InformedRRTstar,
    "PRM": og.PRM,
    "PRMstar": og.PRMstar,
    "BITstar": og.BITstar,
    "KPIECE": og.KPIECE1,
    "BKPIECE": og.BKPIECE1,
    "LBKPIECE": og.LBKPIECE1,
}.items():
    PLANNERS.register(_name)(_cls)


#: planners that ask the motion validator for the last valid state of a failed edge; ours does
#: not report it, so these run with OMPL's own state-by-state motion validator
NEEDS_LAST_VALID = frozenset({"KPIECE", "BKPIECE", "LBKPIECE"})


def planner_name(planner_id: str) -> str:
    """The registry name of a MoveIt-style planner id."""
    return planner_id.removeprefix("geometric::").removesuffix("kConfigDefault")


def make_planner(planner_id: str, space_information, settings: dict | None = None):
    """An OMPL planner for `planner_id` ('RRTConnect', 'RRTConnectkConfigDefault', 'geometric::RRTConnect').

    `settings` are the planner's own parameters by their MoveIt / OMPL names (`range`,
    `goal_bias`, ...), applied through the planner's setters; an unknown name is an error.
    """
    planner = PLANNERS.get(planner_name(planner_id))(space_information)
    for key, value in (settings or {}).items():
        setter = getattr(planner, "set" + "".join(part.capitalize() for part in key.split("_")), None)
        if setter is None:
            raise ConfigError(f"planner {planner_id!r} has no parameter {key!r}")
        setter(value)
    return planner
