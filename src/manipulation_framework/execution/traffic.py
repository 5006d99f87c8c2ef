"""The arms' motions under way in one cell (several arms over one scene): a motion starts only when it
crosses none of the others' motions still under way (`collision.crossing`, time-indexed); one that would
waits until the motion it crosses has ended, and its arm plans again (the other arm stands elsewhere now)."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from ..collision.crossing import Crossing, CrossingCheck, Motion
from ..planning.result import Trajectory

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Entry:
    """What `Traffic.enter` decided: admitted (the motion is under way from now), or it waited for the
    motion it crossed (`crossing`) to end, `waited` seconds, and must be planned again."""

    admitted: bool
    waited: float = 0.0
    crossing: Crossing | None = None


class Traffic:
    """The motions under way, one per group, and the time-indexed check they are admitted by."""

    def __init__(self, check: CrossingCheck, clock: Callable[[], float] = time.monotonic) -> None:
        self.check = check
        self.clock = clock
        self._moving: dict[str, Motion] = {}
        self._changed = threading.Condition()

    def enter(
        self,
        group: str,
        trajectory: Trajectory,
        others: Mapping[str, float],
        cancel: threading.Event | None = None,
        timeout: float = 120.0,
    ) -> Entry:
        """Admits `trajectory` of `group` as starting now when it crosses no other group's motion under way
        (`others`: every joint's value now); else waits until the motion it crosses has ended (or `cancel`)."""
        with self._changed:
            now = self.clock()
            motion = Motion(
                group,
                tuple(trajectory.joint_names),
                trajectory.times,
                trajectory.positions,
                trajectory.velocities,
                now,
            )
            under_way = [m for g, m in self._moving.items() if g != group and m.end > now]
            crossing = self.check.first_crossing([motion, *under_way], others)
            if crossing is None:
                self._moving[group] = motion
                return Entry(True)
            other = crossing.groups[1] if crossing.groups[0] == group else crossing.groups[0]
            log.info(
                "%s waits for %s: their motions would come within %.3f m (%s and %s, %.2f s from now)",
                group,
                other,
                crossing.distance,
                crossing.links[0],
                crossing.links[1],
                crossing.time - now,
            )
            deadline = now + timeout
            while (m := self._moving.get(other)) is not None and m.end > self.clock() and self.clock() < deadline:
                if cancel is not None and cancel.is_set():
                    break
                self._changed.wait(timeout=min(0.05, max(0.0, m.end - self.clock())))
            return Entry(False, self.clock() - now, crossing)

    def leave(self, group: str) -> None:
        """The group's motion ended (or stopped)."""
        with self._changed:
            self._moving.pop(group, None)
            self._changed.notify_all()

    def under_way(self) -> dict[str, Motion]:
        """The motions under way now, by group."""
        with self._changed:
            now = self.clock()
            return {g: m for g, m in self._moving.items() if m.end > now}
