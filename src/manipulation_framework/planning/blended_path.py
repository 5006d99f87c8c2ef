"""A joint path of straight edges joined by circular blends, by arc length (Kunz and Stilman,
"Time-optimal trajectory generation for path following with bounded acceleration and velocity",
RSS 2012, as MoveIt's time-optimal parameterization builds it).

Every point off a blend lies on one of the path's own edges, so a timed trajectory of this path
leaves the path's certified edges only at its corners, within `deviation` of each corner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: a blend may take this share of each of its two edges (below one half, so that a straight piece
#: always parts two blends: its zero curvature keeps the blends' curvature at their own ends)
EDGE_SHARE = 0.45
#: rad: corners straighter than this are not blended (the edges meet in a line)
STRAIGHT = 1e-9


@dataclass(frozen=True)
class Corner:
    """Where the path leaves its edges at one interior waypoint: arc lengths [start, end]."""

    waypoint: int
    start: float
    end: float


class BlendedPath:
    """Straight pieces and circular arcs through `waypoints` (M, dof), each arc within
    `deviations[k]` (joint-space norm) of interior waypoint k + 1; 0 leaves that corner sharp,
    which only a path timed to rest there can follow. Callable as toppra's paths are:
    `path(s, order)` for arc lengths s in [0, length]."""

    def __init__(self, waypoints: np.ndarray, deviations: np.ndarray) -> None:
        q = np.asarray(waypoints, dtype=float)
        edges = np.diff(q, axis=0)
        lengths = np.linalg.norm(edges, axis=1)
        if len(q) < 2 or np.any(lengths <= 0.0):
            raise ValueError("a blended path needs two or more distinct consecutive waypoints")
        units = edges / lengths[:, None]
        turns = [_turn(units[k], units[k + 1]) for k in range(len(q) - 2)]
        trims = [_trim(a, lengths[k], lengths[k + 1], float(deviations[k])) for k, a in enumerate(turns)]
        lead, trail = [0.0, *trims], [*trims, 0.0]  # what the corners take of each edge's two ends
        self.dof = q.shape[1]
        # per piece: start arc length, arc or straight, origin (an arc's center), x, y, radius
        starts, arcs, origins, xs, ys, radii, corners = [], [], [], [], [], [], []
        s = 0.0
        for k in range(len(q) - 1):
            starts.append(s)
            arcs.append(False)
            origins.append(q[k] + lead[k] * units[k])
            xs.append(np.zeros(self.dof))
            ys.append(units[k])
            radii.append(0.0)
            s += lengths[k] - lead[k] - trail[k]
            if k + 1 == len(q) - 1:
                break
            corner_start, trim, alpha = s, trims[k], turns[k]
            if trim > 0.0:
                radius = trim / np.tan(alpha / 2)
                inward = (units[k + 1] - units[k]) / np.linalg.norm(units[k + 1] - units[k])
                center = q[k + 1] + inward * (radius / np.cos(alpha / 2))
                x = q[k + 1] - trim * units[k] - center
                starts.append(s)
                arcs.append(True)
                origins.append(center)
                xs.append(x / np.linalg.norm(x))
                ys.append(units[k])
                radii.append(radius)
                s += alpha * radius
            corners.append(Corner(k + 1, corner_start, s))
        self.length = s
        self.corners = corners
        self.waypoints = q
        self._starts = np.array(starts)
        self._arc = np.array(arcs)
        self._origin, self._x, self._y = np.array(origins), np.array(xs), np.array(ys)
        self._radius = np.array(radii)

    @property
    def path_interval(self) -> np.ndarray:
        """[0, length], as toppra's paths give it."""
        return np.array([0.0, self.length])

    def knots(self) -> np.ndarray:
        """Arc lengths where one piece ends and the next begins, with both ends."""
        return np.concatenate([self._starts, [self.length]])

    def __call__(self, s: np.ndarray, order: int = 0) -> np.ndarray:
        """Positions (order 0), unit tangents (1) or curvature vectors (2) at arc lengths s (N,);
        at a knot, order 2 is the arc's side (the larger curvature)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        right = self._evaluate(s, np.searchsorted(self._starts, s, side="right") - 1, order)
        if order < 2:
            return right
        left = self._evaluate(s, np.searchsorted(self._starts, s, side="left") - 1, order)
        use_left = np.linalg.norm(left, axis=1) > np.linalg.norm(right, axis=1)
        return np.where(use_left[:, None], left, right)

    def _evaluate(self, s: np.ndarray, piece: np.ndarray, order: int) -> np.ndarray:
        piece = np.clip(piece, 0, len(self._starts) - 1)
        u = (s - self._starts[piece])[:, None]
        arc, r = self._arc[piece][:, None], self._radius[piece][:, None]
        o, x, y = self._origin[piece], self._x[piece], self._y[piece]
        theta = np.where(arc, u / np.where(arc, r, 1.0), 0.0)
        cos, sin = np.cos(theta), np.sin(theta)
        if order == 0:
            return np.where(arc, o + r * np.where(arc, x * cos + y * sin, 0.0), o + u * y)
        if order == 1:
            return np.where(arc, -x * sin + y * cos, y)
        if order == 2:
            return np.where(arc, -(x * cos + y * sin) / np.where(arc, r, 1.0), 0.0)
        raise ValueError(f"order {order}: only positions, tangents and curvature (0-2)")


def _turn(y0: np.ndarray, y1: np.ndarray) -> float:
    """The angle between two unit directions (accurate near 0, unlike arccos of the dot product)."""
    return 2.0 * float(np.arcsin(min(0.5 * float(np.linalg.norm(y1 - y0)), 1.0)))


def _trim(alpha: float, l0: float, l1: float, deviation: float) -> float:
    """How much of each of its two edges a corner's blend takes: the largest blend within
    `deviation` of the corner (Kunz and Stilman eq. 3, 1 - cos written as 2 sin^2), 0 for a sharp
    corner."""
    if deviation <= 0.0 or not STRAIGHT < alpha < np.pi - STRAIGHT:
        return 0.0
    within = deviation * np.sin(alpha / 2) / (2.0 * np.sin(alpha / 4) ** 2)
    return float(min(EDGE_SHARE * l0, EDGE_SHARE * l1, within))
