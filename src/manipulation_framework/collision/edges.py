"""The edge check: is the straight joint-space edge a -> b free in the continuum, not only at its
samples? One object per plan, the only thing the OMPL motion validator, the compiled planner, the
shortcutter and Cartesian lines call.

An edge is sampled at most `resolution` apart in every joint (`sample_steps`). A sample is
certified when every checked pair is farther apart than its margin: half of what the joint step
to the next sample can move the pair (the lever arms). No point of the pair then comes closer
before halfway to each neighbour, since a distance changes at most as fast as the motion: an
edge whose samples are all certified is free all along. A sample that is free but not certified
is replaced by two probes a quarter of its spacing to each side, certified at half its margin,
and so on for `refine` rounds; a sample not certified in the last round fails the edge (it passes
within a sixteenth of the first margin of contact, by default). Edges of at least
SPLIT_EDGES_FROM steps check the end and every eighth sample first: most blocked edges fail
there, at a fraction of the cost of the batch. With the kernel these rounds run in C
(sphere_kernel.c, mf_edge); with FCL alone (no kernel library) `sampled_rounds` runs the same
rounds over the checker's states, with FCL's distances.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..runtime.native import NativeBuildError
from .compiled_edges import CompiledEdges

#: halvings of a sample's spacing and margin before a sample not certified fails its edge
REFINE_NEAR_CONTACT = 4
#: edges of at least this many steps check the end and every eighth sample first
SPLIT_EDGES_FROM = 24

#: states (S, dof) and the joint spacing of their neighbours -> (collision-free mask, not certified mask)
Classify = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def sample_steps(longest: float, resolution: float) -> int:
    """The intervals an edge is sampled in when its largest joint move is `longest` (rad or m)."""
    return max(1, math.ceil(longest / resolution))


def sampled_rounds(classify: Classify, a: np.ndarray, b: np.ndarray, resolution: float, refine: int) -> bool:
    """mf_edge's rounds in Python: the samples (end and every eighth first on long edges), then
    `refine` rounds of probes around those not certified; False at the first colliding state, or
    when a state of the last round is not certified."""
    steps = sample_steps(float(np.max(np.abs(b - a))), resolution)
    t = np.arange(steps + 1) / steps
    if steps < SPLIT_EDGES_FROM:
        parts = [t[::-1]]  # one batch costs less than two calls
    else:
        first = np.zeros(steps + 1, dtype=bool)
        first[::-8] = True
        parts = [t[first], t[~first]]
    spacing = (b - a) / steps
    near_t = []
    for part in parts:
        valid, near = classify(a + part[:, None] * (b - a), spacing)
        if not np.all(valid):
            return False
        near_t.append(part[near])
    near_t = np.concatenate(near_t)
    for level in range(1, refine + 1):
        if not len(near_t):
            break
        quarter = 1.0 / (steps * 2 ** (level + 1))  # of the previous round's spacing
        probe = np.unique(np.concatenate([near_t - quarter, near_t + quarter]))
        probe = probe[(probe > 0.0) & (probe < 1.0)]
        valid, near = classify(a + probe[:, None] * (b - a), spacing / 2**level)
        if not np.all(valid):
            return False
        near_t = probe[near]
    return not len(near_t)


def path_free(valid: Callable[[np.ndarray, np.ndarray], bool], states: np.ndarray) -> bool:
    """Does every straight edge between consecutive `states` (M, dof) pass the motion check `valid`?"""
    return all(valid(a, b) for a, b in zip(states[:-1], states[1:]))


class EdgeCheck:
    """The edge check at one resolution and refinement (module docstring): compiled when the
    kernel is available, FCL alone otherwise. Not to be shared between threads; `close()` frees
    its C side."""

    def __init__(
        self,
        resolution: float,
        refine: int,
        compiled: CompiledEdges | None,
        classify: Classify,
        unavailable: str = "",
    ) -> None:
        if not resolution > 0:
            raise ValueError(f"edge resolution must be > 0, not {resolution}")
        self.resolution, self.refine = float(resolution), int(refine)
        self._compiled, self._classify, self._unavailable = compiled, classify, unavailable

    def __call__(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Is the straight joint-space edge a -> b free?"""
        if self._compiled is not None:
            return self._compiled(a, b)
        return sampled_rounds(self._classify, np.asarray(a, float), np.asarray(b, float), self.resolution, self.refine)

    def path(self, states: np.ndarray) -> bool:
        """Is every straight edge between consecutive states (M, dof) free? (Compiled: one call into
        C for the whole path, where a long timed trajectory paid ~2.5 us of Python per edge.)"""
        if self._compiled is not None:
            return self._compiled.path(states)
        return path_free(self, states)

    @property
    def triage(self) -> Callable[[np.ndarray, np.ndarray], int] | None:
        """The compiled triage of an edge (`CompiledEdges.triaged`), None with FCL alone."""
        return None if self._compiled is None else self._compiled.triaged

    @property
    def compiled(self) -> CompiledEdges:
        """The C check for compiled planners (`function(pointer, a, b)`); NativeBuildError with FCL alone."""
        if self._compiled is None:
            raise NativeBuildError(f"no compiled edge check: {self._unavailable}")
        return self._compiled

    def steps(self, a: np.ndarray, b: np.ndarray) -> int:
        """How many intervals the edge a -> b is sampled in."""
        return sample_steps(float(np.max(np.abs(np.asarray(b) - np.asarray(a)))), self.resolution)

    def stats(self) -> dict[str, int]:
        """Edges and states the compiled check examined so far, how often suspects went to FCL and
        how many edges it refused only for want of a certificate (empty with FCL alone)."""
        return self._compiled.stats() if self._compiled is not None else {}

    def close(self) -> None:
        """Frees the compiled check's C context (idempotent)."""
        if self._compiled is not None:
            self._compiled.close()
