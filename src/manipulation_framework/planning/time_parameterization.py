"""Timing a joint path within velocity and acceleration limits (TOPP-RA, rest to rest).

TOPP-RA runs along the path's own edges, blended at each corner within `tolerance`
(`blended_path.py`, decision 107), with its reachability passes compiled (`reachability.py`;
toppra's own where the library cannot be built) and its constant-acceleration sampling vectorized
(`_sampled`). The path's edges are certified free when it comes here (the planner's, the
shortcutter's and Cartesian lines' edge check), so the trajectory's waypoints leave certified
ground only on the blends: `certified_time_optimal` checks those alone, and a corner whose blend
fails is narrowed, then taken sharp, at rest, exactly on the path.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable

import numpy as np

from ..runtime.native import NativeBuildError
from . import reachability
from .blended_path import BlendedPath
from .params import PlanningParams
from .result import Trajectory
from .validity import MotionValidator, StateValidity

log = logging.getLogger(__name__)

#: toppra enforces limits at its grid points only: the limits are shrunk by these factors in
#: turn until every output sample is within the real limits
_MARGINS = (0.97, 0.9, 0.75)


#: a blend that fails its check is narrowed by these factors of `tolerance` in turn; past the
#: last, its corner is taken sharp (at rest)
_NARROWING = (1.0, 0.25)


def trajectory_edges(checker: StateValidity, params: PlanningParams) -> MotionValidator:
    """The edge check of timed waypoints: at trajectory_check_resolution (or longest_valid_segment
    when finer). The caller closes it."""
    resolution = min(params.trajectory_check_resolution, params.longest_valid_segment)
    return checker.edge_check(resolution, params.near_contact_refinement)


def trajectory_free(checker: StateValidity, positions: np.ndarray, params: PlanningParams) -> bool:
    """Are a timed trajectory's waypoints (M, dof), straight between each two, certified free?
    (Sampling its states alone would be a guess.)"""
    edges = trajectory_edges(checker, params)
    try:
        return edges.path(np.asarray(positions, dtype=float))
    finally:
        edges.close()


def _rest_to_rest_segment(a: np.ndarray, b: np.ndarray, vmax: np.ndarray, amax: np.ndarray):
    """Trapezoidal timing of the straight segment a -> b: (duration, s(t), s'(t), s''(t)) in path units."""
    d = b - a
    moving = np.abs(d) > 1e-12
    if not moving.any():
        return 0.0, None
    v = float(np.min(vmax[moving] / np.abs(d[moving])))  # path parameter s in [0, 1]
    acc = float(np.min(amax[moving] / np.abs(d[moving])))
    t_acc = v / acc
    if acc * t_acc * t_acc >= 1.0:  # triangular: never reaches v
        t_acc = math.sqrt(1.0 / acc)
        v = acc * t_acc
        duration = 2.0 * t_acc
    else:
        duration = 2.0 * t_acc + (1.0 - acc * t_acc * t_acc) / v

    def profile(t: np.ndarray):
        t = np.clip(t, 0.0, duration)
        s = np.where(t < t_acc, 0.5 * acc * t * t, 0.0)
        sd = np.where(t < t_acc, acc * t, v)
        sdd = np.where(t < t_acc, acc, 0.0)
        cruise = (t >= t_acc) & (t <= duration - t_acc)
        s = np.where(cruise, 0.5 * acc * t_acc * t_acc + v * (t - t_acc), s)
        tail = t > duration - t_acc
        tr = duration - t
        s = np.where(tail, 1.0 - 0.5 * acc * tr * tr, s)
        sd = np.where(tail, acc * tr, sd)
        sdd = np.where(tail, -acc, np.where(cruise, 0.0, sdd))
        return s, sd, sdd

    return duration, profile


def rest_to_rest(path: np.ndarray, names: list[str], vmax: np.ndarray, amax: np.ndarray, dt: float) -> Trajectory:
    """Straight segments exactly as checked, each timed rest to rest (stops at every waypoint)."""
    times, pos, vel, acc = [np.zeros(1)], [path[:1]], [np.zeros((1, path.shape[1]))], [np.zeros((1, path.shape[1]))]
    offset = 0.0
    for a, b in zip(path[:-1], path[1:]):
        duration, profile = _rest_to_rest_segment(a, b, vmax, amax)
        if profile is None:
            continue
        t = np.append(np.arange(dt, duration, dt), duration)
        s, sd, sdd = profile(t)
        d = b - a
        times.append(offset + t)
        pos.append(a + s[:, None] * d)
        vel.append(sd[:, None] * d)
        acc.append(sdd[:, None] * d)
        offset += duration
    return Trajectory(names, np.concatenate(times), np.concatenate(pos), np.concatenate(vel), np.concatenate(acc))


def grid(path: BlendedPath, max_error: float = 1e-3, min_points: int = 100) -> np.ndarray:
    """TOPP-RA's grid over a blended path: every knot, each piece cut into equal intervals of at
    most 1 / `min_points` of the path, and on arcs short enough that the interpolation error
    0.5 |p''| d^2 stays within `max_error` (toppra's own rule)."""
    knots = path.knots()
    lengths = np.diff(knots)
    curvature = np.linalg.norm(path(0.5 * (knots[:-1] + knots[1:]), 2), axis=1)
    longest = np.minimum(path.length / min_points, np.sqrt(2.0 * max_error / np.maximum(curvature, 1e-300)))
    counts = np.maximum(1, np.ceil(lengths / longest - 1e-9)).astype(int)
    fractions = [np.arange(n) / n for n in counts]
    points = np.concatenate([a + f * d for a, f, d in zip(knots[:-1], fractions, lengths)] + [[path.length]])
    return points


def _sampled(spline, grid: np.ndarray, sd: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """Times (every dt, and the end), positions, velocities, accelerations and path parameters of
    the path timed by TOPP-RA's path velocities `sd` at `grid`, the path acceleration constant
    between grid points: toppra's ParametrizeConstAccel, all samples at once (it loops over them
    in Python)."""
    ds = np.diff(grid)
    u = 0.5 * np.diff(sd**2) / ds  # path acceleration per interval
    starts = np.concatenate([[0.0], np.cumsum(2.0 * ds / (sd[:-1] + sd[1:]))])
    t = np.append(np.arange(0.0, starts[-1], dt), starts[-1])
    k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(u) - 1)
    tau, uk = t - starts[k], u[k]
    v = sd[k] + tau * uk
    s = grid[k] + tau * sd[k] + 0.5 * tau**2 * uk
    first = spline(s, 1)
    return t, spline(s), first * v[:, None], spline(s, 2) * v[:, None] ** 2 + first * uk[:, None], s


def _toppra_velocities(spline, grid: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> np.ndarray | None:
    """toppra's own reachability passes (where reachability.c cannot be built): the same
    velocities, ~20x slower; None when it cannot time the path."""
    import toppra.algorithm as algo
    import toppra.constraint as constraint
    from toppra.algorithm.algorithm import ParameterizationReturnCode

    # toppra's own warnings (an uncontrollable instance) are expected here: the margins and the
    # caller's fallback handle them. Not ta.setup_logging(): it adds a handler per call.
    logging.getLogger("toppra").setLevel(logging.ERROR)
    instance = algo.TOPPRA(
        [
            constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1)),
            constraint.JointAccelerationConstraint(np.stack([-amax, amax], axis=1)),
        ],
        spline,
        gridpoints=grid,
        parametrizer="ParametrizeConstAccel",
    )
    instance.compute_parameterization(0.0, 0.0)
    if instance.problem_data.return_code != ParameterizationReturnCode.Ok:
        return None
    return instance.problem_data.sd_vec


def path_velocities(
    spline, grid: np.ndarray, derivatives: tuple[np.ndarray, np.ndarray], vmax: np.ndarray, amax: np.ndarray
) -> np.ndarray | None:
    """TOPP-RA's time-optimal path velocities at `grid` from rest to rest, given the spline's first
    and second derivatives there (None: the path cannot be timed within the limits): the compiled
    passes, or toppra's where they cannot be built."""
    try:
        return reachability.path_velocities(grid, *derivatives, vmax, amax)
    except NativeBuildError:  # reported once where found
        return _toppra_velocities(spline, grid, vmax, amax)


def _distinct(path: np.ndarray) -> np.ndarray:
    """The path without waypoints that repeat the one before."""
    path = np.asarray(path, dtype=float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-9])
    return path[keep]


def _timed_part(path: BlendedPath, vmax: np.ndarray, amax: np.ndarray, dt: float) -> tuple[np.ndarray, ...] | None:
    """_sampled of one blended path from rest to rest, its limits shrunk by _MARGINS until every
    sample keeps the real ones (None: it cannot be timed)."""
    points = grid(path)
    derivatives = (path(points, 1), path(points, 2))  # one grid, and its derivatives, for every margin
    for margin in _MARGINS:
        sd = path_velocities(path, points, derivatives, vmax * margin, amax * margin)
        if sd is None:
            return None
        t, positions, velocities, accelerations, s = _sampled(path, points, sd, dt)
        positions[0], positions[-1] = path.waypoints[0], path.waypoints[-1]
        velocities[[0, -1]] = 0.0
        within = np.all(np.abs(velocities) <= vmax * (1 + 1e-9)) and np.all(np.abs(accelerations) <= amax * (1 + 1e-9))
        if within:
            return t, positions, velocities, accelerations, s
    return None


def _timed(
    path: np.ndarray, names: list[str], deviations: np.ndarray, vmax: np.ndarray, amax: np.ndarray, dt: float
) -> tuple[Trajectory, list[tuple[int, int, int]]] | None:
    """TOPP-RA along `path` (distinct waypoints) blended within `deviations` (one per interior
    waypoint; 0: sharp, at rest), and for every corner not sharp (waypoint, first, last) sample
    indices of the run of waypoints that leaves the path's edges there, with a waypoint on an edge
    at each end."""
    stops = [0, *(k + 1 for k in np.flatnonzero(deviations <= 0.0)), len(path) - 1]
    times, positions, velocities, accelerations, spans = [np.zeros(1)], [path[:1]], [], [], []
    velocities.append(np.zeros((1, path.shape[1])))
    accelerations.append(np.zeros((1, path.shape[1])))
    offset, first = 0.0, 0
    for a, b in zip(stops[:-1], stops[1:]):
        piece = BlendedPath(path[a : b + 1], deviations[a : b - 1])
        part = _timed_part(piece, vmax, amax, dt)
        if part is None:
            return None
        t, q, qd, qdd, s = part
        for corner in piece.corners:
            i0 = max(int(np.searchsorted(s, corner.start, side="left")) - 1, 0)
            i1 = min(int(np.searchsorted(s, corner.end, side="right")), len(s) - 1)
            spans.append((a + corner.waypoint, first + i0, first + i1))
        times.append(offset + t[1:])
        positions.append(q[1:])
        velocities.append(qd[1:])
        accelerations.append(qdd[1:])
        offset, first = offset + float(t[-1]), first + len(t) - 1
    trajectory = Trajectory(
        names,
        np.concatenate(times),
        np.concatenate(positions),
        np.concatenate(velocities),
        np.concatenate(accelerations),
    )
    return trajectory, spans


def time_optimal(
    path: np.ndarray, names: list[str], vmax: np.ndarray, amax: np.ndarray, dt: float, tolerance: float = 0.05
) -> Trajectory | None:
    """TOPP-RA along the path's edges, each corner blended within `tolerance` of its waypoint
    (joint-space norm), its blends not checked (None when it cannot be timed)."""
    path = _distinct(path)
    if len(path) < 2:
        return None
    timed = _timed(path, names, np.full(len(path) - 2, float(tolerance)), vmax, amax, dt)
    return None if timed is None else timed[0]


def certified_time_optimal(
    path: np.ndarray,
    names: list[str],
    vmax: np.ndarray,
    amax: np.ndarray,
    dt: float,
    tolerance: float,
    free: Callable[[np.ndarray], bool],
) -> Trajectory | None:
    """time_optimal of a path whose edges are certified free, with the waypoints on each corner's
    blend certified by `free` (a check of the straight edges between consecutive states); a blend
    that fails is narrowed (_NARROWING), then its corner is taken sharp, at rest, where the
    trajectory keeps to the certified edges. None when it cannot be timed."""
    path = _distinct(path)
    if len(path) < 2:
        return None
    narrowed = np.zeros(max(len(path) - 2, 0), dtype=int)  # per corner: how often its blend failed
    while True:
        deviations = np.array([tolerance * _NARROWING[n] if n < len(_NARROWING) else 0.0 for n in narrowed])
        timed = _timed(path, names, deviations, vmax, amax, dt)
        if timed is None:
            return None
        trajectory, spans = timed
        blocked = [k - 1 for k, i0, i1 in spans if not free(trajectory.positions[i0 : i1 + 1])]
        if not blocked:
            return trajectory
        narrowed[blocked] += 1
