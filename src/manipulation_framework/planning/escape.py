"""Starts and goals the compiled edge check cannot leave, left by an edge FCL certifies.

The kernel certifies an edge's sample when every checked pair's bound clears the sample's margin
(decision 99). A pair whose sphere leaves touch, or a leaf and a primitive (leaves are a few
millimetres wide), has no bound: FCL says whether it touches, not how far apart it is, and such a
suspect is never certified. A start or goal that FCL finds free but that lies within a leaf of
contact (on MotionBenchMaker's Fetch problems the arm 2 to 6 mm from its head's or its torso's
sphere, or from its base) has a suspect in every sample near it: no edge from it passes, and the
search ends in a timeout. Such an endpoint is left by a short edge certified by the rounds of
edges.py over FCL's distances alone (the certificate of a checker without its kernel: exact
distances where the trees' bounds fail), towards uniform samples, to a state the kernel certifies.
The search plans from (or to) that state, and the edge joins its path (the plan's memory of
checked edges holds it as free, so the final check and the shortcutter take it as it is).
"""

from __future__ import annotations

import random
import time

import numpy as np

from .validity import Certifying, MotionValidator

#: rad (joints weighted as the search's distance): the lengths tried towards each sample, in order;
#: a state within a leaf of contact is certifiable a few centimetres of motion away
LENGTHS = (0.1, 0.05, 0.2)
#: samples tried per endpoint
TRIES = 32
#: the share of the planning time the escapes of one plan may take
TIME_SHARE = 0.25
#: m: a state the kernel cannot certify this far from contact is one no certified edge leaves (the
#: last refinement round of an edge of a few hundredths of a radian asks about a third of a mm)
CLEARANCE = 1e-4


def stuck(checker: Certifying, states: np.ndarray) -> np.ndarray:
    """Per state (S, dof): free, but the kernel does not certify it CLEARANCE apart from contact
    (its leaves touch there, or a leaf and a primitive), so that the samples of an edge near it
    are not certified either: no edge the kernel passes leaves it. All False with FCL alone (its
    rounds certify by distances)."""
    states = np.asarray(states, dtype=float).reshape(-1, checker.chain.dof)
    if not checker.uses_kernel or not len(states):
        return np.zeros(len(states), dtype=bool)
    free, certified = checker.clear_of(states, CLEARANCE)
    return free & ~certified


def escape(
    checker: Certifying,
    q: np.ndarray,
    limits: np.ndarray,
    weights: np.ndarray,
    rng: random.Random,
    exact: MotionValidator,
    deadline: float,
) -> np.ndarray | None:
    """A state near `q` (a free state the kernel cannot leave) that it can leave, joined to `q` by
    an edge `exact` certifies (`checker.exact_edge_check`): towards uniform samples within
    `limits` (2, dof), LENGTHS long (weighted by `weights`); None when none is found in TRIES
    samples or by `deadline`."""
    lower, upper = limits
    for _ in range(TRIES):
        if time.perf_counter() >= deadline:
            break
        target = lower + (upper - lower) * np.array([rng.random() for _ in range(len(q))])
        step = target - q
        distance = float(np.linalg.norm(step * weights))
        if distance <= 0.0:
            continue
        ends = np.array([q + step * min(1.0, length / distance) for length in LENGTHS])
        free, certified = checker.clear_of(ends, CLEARANCE)
        for end in ends[free & certified]:
            if exact(q, end):
                return end
            if time.perf_counter() >= deadline:
                break
    return None
