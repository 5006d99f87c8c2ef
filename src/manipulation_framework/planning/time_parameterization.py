"""Timing a joint path within velocity and acceleration limits (TOPP-RA, rest to rest).

TOPP-RA runs along toppra's spline through the waypoints, on a grid made as toppra makes it
(`gridpoints`), with its reachability passes compiled (`reachability.py`; toppra's own where the
library cannot be built) and its constant-acceleration sampling vectorized (`_sampled`)."""

from __future__ import annotations

import logging
import math

import numpy as np

from ..collision import CollisionChecker
from ..model.native import NativeBuildError
from . import reachability
from .params import PlanningParams
from .result import Trajectory

log = logging.getLogger(__name__)

#: toppra enforces limits at its grid points only: the limits are shrunk by these factors in
#: turn until every output sample is within the real limits
_MARGINS = (0.97, 0.9, 0.75)


def trajectory_free(checker: CollisionChecker, positions: np.ndarray, params: PlanningParams) -> bool:
    """Are a timed trajectory's waypoints (M, dof), straight between each two, certified free? The
    edge check at trajectory_check_resolution (or longest_valid_segment when finer): a time-optimal
    spline leaves the path's certified edges, and sampling its states alone would be a guess."""
    resolution = min(params.trajectory_check_resolution, params.longest_valid_segment)
    edges = checker.edge_check(resolution, params.near_contact_refinement)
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


def gridpoints(
    spline, max_error: float = 1e-3, max_segment: float = 0.05, min_points: int = 100, max_passes: int = 100
) -> np.ndarray:
    """TOPP-RA's grid over a path on [0, 1], as toppra's `propose_gridpoints` makes it (the
    defaults `TOPPRA` passes), each pass over all segments at once: halve the segments longer than
    `max_segment` or whose interpolation error 0.5 |p''| d^2 exceeds `max_error`, then every
    segment until there are `min_points`."""
    grid = np.array([0.0, 1.0])
    for _ in range(max_passes):
        mids, lengths = 0.5 * (grid[:-1] + grid[1:]), np.diff(grid)
        error = np.max(np.abs(0.5 * spline(mids, 2) * lengths[:, None] ** 2), axis=1)
        split = (lengths > max_segment) | (error > max_error)
        if not split.any():
            break
        grid = np.sort(np.concatenate([grid, mids[split]]))
    else:
        raise ValueError("no TOPP-RA grid within its passes")
    while len(grid) < min_points:
        grid = np.sort(np.concatenate([grid, 0.5 * (grid[:-1] + grid[1:])]))
    return grid


def _sampled(spline, grid: np.ndarray, sd: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """Times (every dt, and the end), positions, velocities and accelerations of the path timed by
    TOPP-RA's path velocities `sd` at `grid`, the path acceleration constant between grid points:
    toppra's ParametrizeConstAccel, all samples at once (it loops over them in Python)."""
    ds = np.diff(grid)
    u = 0.5 * np.diff(sd**2) / ds  # path acceleration per interval
    starts = np.concatenate([[0.0], np.cumsum(2.0 * ds / (sd[:-1] + sd[1:]))])
    t = np.append(np.arange(0.0, starts[-1], dt), starts[-1])
    k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(u) - 1)
    tau, uk = t - starts[k], u[k]
    v = sd[k] + tau * uk
    s = grid[k] + tau * sd[k] + 0.5 * tau**2 * uk
    first = spline(s, 1)
    return t, spline(s), first * v[:, None], spline(s, 2) * v[:, None] ** 2 + first * uk[:, None]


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


def time_optimal(
    path: np.ndarray, names: list[str], vmax: np.ndarray, amax: np.ndarray, dt: float
) -> Trajectory | None:
    """TOPP-RA along a spline through the waypoints (None when it cannot be timed)."""
    import toppra as ta

    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-9])
    path = path[keep]
    if len(path) < 2:
        return None
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    spline = ta.SplineInterpolator(s / s[-1], path, bc_type="clamped")
    grid = gridpoints(spline)  # one grid, and its derivatives, for every margin
    derivatives = (spline(grid, 1), spline(grid, 2))
    for margin in _MARGINS:
        sd = path_velocities(spline, grid, derivatives, vmax * margin, amax * margin)
        if sd is None:
            return None
        t, positions, velocities, accelerations = _sampled(spline, grid, sd, dt)
        positions[0], positions[-1] = path[0], path[-1]
        velocities[[0, -1]] = 0.0
        within = np.all(np.abs(velocities) <= vmax * (1 + 1e-9)) and np.all(np.abs(accelerations) <= amax * (1 + 1e-9))
        if within:
            return Trajectory(names, t, positions, velocities, accelerations)
    return None
