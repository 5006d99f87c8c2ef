"""Planning parameters, named as in MoveIt where MoveIt has a name for them."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from ..collision import REFINE_NEAR_CONTACT
from ..model.errors import ConfigError

#: keys that were parameters once, and what took their place
REMOVED = {
    "continuous_motion_check": "was removed (decision 96): edges are checked at longest_valid_segment, "
    "refined near contact, and the returned trajectory is re-checked at trajectory_check_resolution",
}


@dataclass(frozen=True)
class PlanningParams:
    """How one plan is made (YAML `planning:` section; see README)."""

    # the fastest configuration the benches prove safe (decision 48); OMPL's planners by name
    planner_id: str = "CompiledRRTConnect"
    planner_settings: dict = field(default_factory=dict)  # the planner's own, e.g. {range: 1.0}
    planning_time: float = 1.0  # s, per attempt
    num_planning_attempts: int = 1  # the shortest of the solved attempts is kept
    longest_valid_segment: float = 0.01  # rad (m for prismatic joints): edge check resolution
    # rounds of halved probes around edge samples not certified clear, before such a sample fails
    # its edge (decision 99)
    near_contact_refinement: int = REFINE_NEAR_CONTACT
    # rad (joint-space norm): how far the timed trajectory may cut a corner of the path (circular
    # blends, as MoveIt's time-optimal parameterization; decision 107); 0 stops at every corner
    path_tolerance: float = 0.05
    # rad: the trajectory's waypoints on a corner's blend, straight between each two, are certified
    # edges at this resolution (or longest_valid_segment when finer); elsewhere they lie on the
    # path's own certified edges (decisions 101 and 107)
    trajectory_check_resolution: float = 0.01
    goal_joint_tolerance: float = 1e-4  # rad
    start_state_max_bounds_error: float = 0.05  # rad past a limit a start is moved onto it (and said); beyond: refused
    simplify: bool = True
    simplify_time: float = 0.05  # s at most for shortcutting
    max_velocity_scaling_factor: float = 1.0
    max_acceleration_scaling_factor: float = 1.0
    default_acceleration_limit: float = 3.0  # rad/s^2 where the configuration gives none
    trajectory_sample_time: float = 0.01  # s between output waypoints
    random_seed: int | None = None

    def __post_init__(self) -> None:
        try:
            self._check()
        except TypeError as exc:  # a value of the wrong type (a string for a number, ...)
            raise ConfigError(f"planning parameters: a value has the wrong type ({exc})") from None

    def _check(self) -> None:
        checks = [
            (self.planning_time > 0, "planning_time must be > 0"),
            (self.num_planning_attempts >= 1, "num_planning_attempts must be >= 1"),
            (self.longest_valid_segment > 0, "longest_valid_segment must be > 0"),
            (self.trajectory_check_resolution > 0, "trajectory_check_resolution must be > 0"),
            (self.path_tolerance >= 0, "path_tolerance must be >= 0"),
            (0 <= self.near_contact_refinement <= 8, "near_contact_refinement must be in [0, 8]"),
            (0 < self.max_velocity_scaling_factor <= 1, "max_velocity_scaling_factor must be in (0, 1]"),
            (0 < self.max_acceleration_scaling_factor <= 1, "max_acceleration_scaling_factor must be in (0, 1]"),
            (self.trajectory_sample_time > 0, "trajectory_sample_time must be > 0"),
        ]
        problems = [msg for ok, msg in checks if not ok]
        if problems:
            raise ConfigError("planning parameters: " + "; ".join(problems))

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None, where: str = "planning") -> PlanningParams:
        """Parameters from a YAML mapping; unknown keys are an error naming them."""
        data = dict(data or {})
        gone = sorted(set(data) & set(REMOVED))
        if gone:
            raise ConfigError(f"{where}: " + "; ".join(f"{key!r} {REMOVED[key]}" for key in gone))
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)} (known: {sorted(known)})")
        return cls(**data)
