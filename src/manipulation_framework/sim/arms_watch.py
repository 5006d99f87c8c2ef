"""The simulated cell's ground truth of several arms: at every control cycle, whether links of two arms
touch (exact), and how near they come: measured wherever they are not certified farther apart than NEAR,
and every MEASURE_EVERY-th new position besides (so that a figure stands when they never come near)."""

from __future__ import annotations

import logging
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..collision import CollisionChecker
from ..collision.crossing import CrossingCheck
from ..robot.body import RobotBody
from ..robot.chain import KinematicChain
from ..robot.config import Robot

log = logging.getLogger(__name__)

#: m: cycles whose arms are certified farther apart than this need no exact distance
NEAR = 0.05
#: of the cycles that are, every this many-th new position is measured too (10 Hz at 500 Hz)
MEASURE_EVERY = 50
#: cycles kept for the checking thread at most (a minute at 500 Hz); beyond, the oldest go unchecked
BACKLOG = 30000
#: m: the other joints (fingers) are rounded to this for the checker they are built into
OTHERS_STEP = 0.001


@dataclass(frozen=True)
class _CrossArms:
    """Allowed collisions where only links of two different arms are checked."""

    sides: tuple[frozenset[str], ...]

    def allowed(self, a: str, b: str) -> bool:
        side_a = next((k for k, s in enumerate(self.sides) if a in s), None)
        side_b = next((k for k, s in enumerate(self.sides) if b in s), None)
        return side_a is None or side_b is None or side_a == side_b


@dataclass(frozen=True)
class _Arms:
    """The world the watch checks: the robot alone, only two arms' link pairs (the collision World)."""

    allowed: _CrossArms
    robot_state: Mapping[str, float]
    world: Mapping = field(default_factory=dict)
    attached: Mapping = field(default_factory=dict)
    octomap: None = None


@dataclass(frozen=True)
class ArmsClearance:
    """What the watch saw: control cycles checked, those with two arms in contact, the smallest
    distance between two arms' links over them (m; inf before any) and its two links, cycles waiting,
    and cycles left unchecked (the checking thread fell a whole BACKLOG behind)."""

    ticks: int
    contacts: int
    closest: float
    links: tuple[str, str]
    pending: int
    dropped: int = 0


class ArmsWatch:
    """Checks every recorded control cycle of several arms in a thread of its own (`record` is called
    by the control loop and only copies the joints)."""

    def __init__(self, robot: Robot, groups: Sequence[str], names: Sequence[str]) -> None:
        """`groups`: the arms; `names`: the hardware's joint names, the order of `record`'s positions."""
        model = robot.model
        self._body = RobotBody(model)
        chains = [robot.group(g).chain for g in groups]
        self.chain = KinematicChain.joined(model, model.root, chains)
        self._crossing = CrossingCheck(self._body, {g: robot.group(g).joint_names for g in groups})
        self._allowed = _CrossArms(tuple(frozenset(self._crossing.links[g]) for g in groups))
        index = {n: i for i, n in enumerate(names)}
        self._arm = [index[n] for n in self.chain.joint_names]
        self._others = [(n, i) for n, i in index.items() if n not in set(self.chain.joint_names)]
        self._names = list(names)
        self._lock = threading.Lock()
        self._queue: list[tuple[np.ndarray, int]] = []  # positions, and how many cycles in a row had them
        self._last: np.ndarray | None = None
        self._ticks = self._contacts = self._dropped = self._seen = 0
        self._in_contact = False  # the last position checked
        self._closest, self._links = np.inf, ("", "")
        self._checkers: dict[tuple, CollisionChecker] = {}
        self._wake = threading.Condition(self._lock)
        self._stop = False
        self._busy = False
        self._thread = threading.Thread(target=self._run, name="arms_watch", daemon=True)
        self._thread.start()

    def record(self, q: np.ndarray) -> None:
        """One control cycle's joint positions (every joint of the hardware, in its order)."""
        with self._lock:
            if self._last is not None and np.array_equal(q, self._last):  # still: the same answer
                if self._queue:
                    positions, count = self._queue[-1]
                    self._queue[-1] = (positions, count + 1)
                else:
                    self._ticks += 1
                    self._contacts += self._in_contact
            else:
                self._last = np.array(q, dtype=float)
                self._queue.append((self._last, 1))
                if len(self._queue) > BACKLOG:
                    if not self._dropped:
                        log.warning("arms watch: %d cycles behind, the oldest go unchecked", BACKLOG)
                    self._dropped += self._queue.pop(0)[1]
                self._wake.notify()

    def report(self) -> ArmsClearance:
        """What the watch has seen so far."""
        with self._lock:
            pending = sum(c for _, c in self._queue)
            closest = float(self._closest)
            return ArmsClearance(self._ticks, self._contacts, closest, self._links, pending, self._dropped)

    def settle(self, timeout: float = 10.0) -> ArmsClearance:
        """The report once every recorded cycle is checked (or `timeout` s have passed)."""
        with self._wake:
            self._wake.wait_for(lambda: not self._queue and not self._busy, timeout)
        return self.report()

    def close(self) -> None:
        """Stops the checking thread."""
        with self._wake:
            self._stop = True
            self._wake.notify_all()
        self._thread.join(timeout=5.0)

    def _run(self) -> None:
        while True:
            with self._wake:
                self._wake.wait_for(lambda: self._queue or self._stop)
                if self._stop:
                    return
                batch, self._queue, self._busy = self._queue, [], True
            try:
                self._check(batch)
            except Exception:  # noqa: BLE001 - the watch must not stop the cell; said once per batch
                log.exception("arms watch: a batch of %d cycles went unchecked", len(batch))
            with self._wake:
                self._busy = False
                self._wake.notify_all()

    def _check(self, batch: list[tuple[np.ndarray, int]]) -> None:
        by_others: dict[tuple, list[int]] = {}  # rows by the other joints' values (the fingers)
        for k, (q, _) in enumerate(batch):
            others = tuple((n, round(float(q[i]) / OTHERS_STEP) * OTHERS_STEP) for n, i in self._others)
            by_others.setdefault(others, []).append(k)
        valid, apart = np.ones(len(batch), dtype=bool), np.ones(len(batch), dtype=bool)
        for others, rows in by_others.items():
            states = np.array([batch[k][0][self._arm] for k in rows])
            valid[rows], apart[rows] = self._checker(others).clear_of(states, NEAR)
        sampled = (self._seen + np.arange(len(batch))) % MEASURE_EVERY == 0
        self._seen += len(batch)
        closest, links = np.inf, ("", "")
        for k in np.nonzero(~apart | sampled)[0]:  # not certified NEAR apart, or sampled: measured
            distance, pair = self._crossing.clearance(dict(zip(self._names, batch[k][0].tolist())))
            distance = distance if valid[k] else 0.0
            if distance < closest:
                closest, links = distance, pair
        counts = np.array([c for _, c in batch])
        with self._lock:
            self._ticks += int(counts.sum())
            self._contacts += int(counts[~valid].sum())
            self._in_contact = not valid[-1]
            if closest < self._closest:
                self._closest, self._links = closest, links
        if not valid.all():
            log.error("arms watch: two arms in contact in %d control cycles (%s)", int(counts[~valid].sum()), links)

    def _checker(self, others: tuple) -> CollisionChecker:
        checker = self._checkers.get(others)
        if checker is None:
            state = {**dict(others), **dict.fromkeys(self.chain.joint_names, 0.0)}
            checker = CollisionChecker(self._body, _Arms(self._allowed, state), self.chain)
            self._checkers = {others: checker}  # fingers move now and then: the latest only
        return checker
