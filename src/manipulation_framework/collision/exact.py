"""Exact answers from python-fcl for an assembly's pairs: contact, distance, and the whole check
when the kernel library is unavailable (FCL alone).

FCL alone: a pair whose bounding spheres (a body's tree root; a sphere around an obstacle's
parts) stay apart is clear; every other checked pair is decided by FCL as the kernel's suspects
are (`contact`). A state is near contact when some pair is at most the near margin apart by FCL
distance, after that of the pair's convex stand-ins (the hull of a mesh, a primitive itself: GJK
on hulls costs microseconds and settles most pairs).
"""

from __future__ import annotations

import contextlib
import threading

import fcl
import numpy as np

from .assembly import Assembly, Pair
from .fcl_shapes import fcl_transform

_REQUEST = fcl.CollisionRequest()
_DISTANCE = fcl.DistanceRequest()


def homogeneous(frames: np.ndarray) -> np.ndarray:
    """(..., 3, 4) affine frames as (..., 4, 4)."""
    out = np.zeros(frames.shape[:-2] + (4, 4))
    out[..., :3, :] = frames
    out[..., 3, 3] = 1.0
    return out


class ObjectPool:
    """FCL objects of moving bodies' shapes that no checker holds any more, by geometry: a new
    checker's first contact queries take them instead of making their own (a mesh object costs
    ~0.1 ms, and a world's new checker met 2-3 such bodies in its first UR5 cage plan)."""

    #: objects kept per geometry
    KEPT = 4

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._free: dict[int, list[tuple[fcl.CollisionGeometry, fcl.CollisionObject]]] = {}

    def take(self, geometry: fcl.CollisionGeometry) -> fcl.CollisionObject:
        """An object of `geometry`, at any pose."""
        with self._lock:
            free = self._free.get(id(geometry))
            if free:  # the entry holds its geometry: no other can take its id meanwhile
                return free.pop()[1]
        return fcl.CollisionObject(geometry, fcl.Transform())

    def give(self, geometry: fcl.CollisionGeometry, obj: fcl.CollisionObject) -> None:
        """Takes back an object of `geometry` that its holder no longer uses."""
        with self._lock:
            free = self._free.setdefault(id(geometry), [])
            if len(free) < self.KEPT:
                free.append((geometry, obj))


#: the process's pool of body objects
OBJECTS = ObjectPool()


class ExactQueries:
    """FCL objects of an assembly's moving bodies, and the exact queries over its pairs."""

    def __init__(self, assembly: Assembly) -> None:
        self.assembly = assembly
        # made when a body first reaches FCL (most never do in a plan; a mesh object costs ~0.1 ms)
        self._made: list[tuple[list, list] | None] = [None] * len(assembly.bodies)
        # per body, the frames its objects and its hulls were last placed at: the same frames (the
        # same array object, kept here so that no other takes its identity) need no new placing
        self._at: list[list] = [[None, None] for _ in assembly.bodies]
        self._bounds: tuple[np.ndarray, ...] | None = None

    def _fcl(self, index: int) -> tuple[list, list]:
        """Body `index`'s FCL objects and hull objects (None for primitives)."""
        made = self._made[index]
        if made is None:
            body = self.assembly.bodies[index]
            objects = [OBJECTS.take(g) for g, _ in body.shapes]
            hulls = [h and OBJECTS.take(h) for h in body.hulls]
            made = self._made[index] = (objects, hulls)
        return made

    def prepare(self) -> None:
        """Makes every body's FCL objects now (a node's warm-up), not when a query first needs them."""
        for index in range(len(self.assembly.bodies)):
            self._fcl(index)

    def release(self) -> None:
        """Gives the bodies' FCL objects back to the pool (`OBJECTS`); they are made anew if asked for again."""
        for index, (body, made) in enumerate(zip(self.assembly.bodies, self._made)):
            if made is not None:
                self._made[index], self._at[index] = None, [None, None]
                for (g, _), obj in zip(body.shapes, made[0]):
                    OBJECTS.give(g, obj)
                for h, obj in zip(body.hulls, made[1]):
                    if h is not None:
                        OBJECTS.give(h, obj)

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # at interpreter exit the pool may be gone already
            self.release()

    def body_objects(self, index: int, frames: np.ndarray | None, hulls: bool = False) -> list:
        """FCL objects (or convex hulls, None for primitives) of body `index`, moved to the state
        `frames` (None: where `place_bodies` put them)."""
        body = self.assembly.bodies[index]
        objects = self._fcl(index)[1 if hulls else 0]
        if frames is None or self._at[index][hulls] is frames:
            return objects
        self._at[index][hulls] = frames
        frame = frames[body.joint]
        for obj, (_, offset) in zip(objects, body.shapes):
            if obj is not None:
                obj.setTransform(fcl_transform(frame @ offset))
        return objects

    def place_bodies(self, frames: np.ndarray) -> None:
        """Moves every body's FCL objects and hulls to the state `frames`."""
        for index in range(len(self.assembly.bodies)):
            self.body_objects(index, frames)
            self.body_objects(index, frames, hulls=True)

    def _others(self, pair: Pair, frames: np.ndarray | None) -> list:
        i, j, other_is_body = pair
        return self.body_objects(j, frames) if other_is_body else self.assembly.obstacles[j].objects

    def contact(self, pair: Pair, frames: np.ndarray | None) -> bool:
        """True when the pair is in contact; `frames` None: the bodies are placed already.

        Against obstacles, convex hulls (which contain their meshes) are tried first: shape pairs
        whose hulls are apart are apart; only the others are asked of the meshes. Two moving
        bodies that reach FCL are near each other (their pair table and sphere trees could not
        clear them): their hulls overlap in ~98 % of cases on the UR5, so they go to the meshes.
        """
        i, j, other_is_body = pair
        mine = self.body_objects(i, frames)
        others = self._others(pair, frames)
        if other_is_body:
            return any(fcl.collide(a, b, _REQUEST, fcl.CollisionResult()) > 0 for a in mine for b in others)
        my_hulls = self.body_objects(i, frames, hulls=True)
        other_hulls = self.assembly.obstacles[j].hulls
        for a, ha in zip(mine, my_hulls, strict=True):
            for b, hb in zip(others, other_hulls, strict=True):
                if ha is None and hb is None:
                    if fcl.collide(a, b, _REQUEST, fcl.CollisionResult()) > 0:
                        return True
                elif fcl.collide(ha or a, hb or b, _REQUEST, fcl.CollisionResult()) > 0:
                    if fcl.collide(a, b, _REQUEST, fcl.CollisionResult()) > 0:
                        return True
        return False

    def any_contact(self, frames: np.ndarray, suspects: np.ndarray) -> bool:
        """Is some suspect row (state, body, other, is_body) a contact, `frames` (S, dof, 3, 4)?"""
        current, placed = -1, None
        for s, i, j, is_body in suspects.tolist():
            if s != current:
                current, placed = s, homogeneous(frames[s])
            if self.contact((i, j, bool(is_body)), placed):
                return True
        return False

    def within(self, pair: Pair, distance: float) -> bool:
        """Is the pair (bodies placed) at most `distance` apart? Shape pairs whose convex stand-ins
        (hulls of meshes, primitives themselves) are farther are not; only the others are asked of
        the shapes."""
        i, j, other_is_body = pair
        mine = zip(*self._fcl(i))
        if other_is_body:
            others = list(zip(*self._fcl(j)))
        else:
            others = list(zip(self.assembly.obstacles[j].objects, self.assembly.obstacles[j].hulls))
        for a, ha in mine:
            for b, hb in others:
                if fcl.distance(ha or a, hb or b, _DISTANCE, fcl.DistanceResult()) > distance:
                    continue
                if (ha is None and hb is None) or fcl.distance(a, b, _DISTANCE, fcl.DistanceResult()) <= distance:
                    return True
        return False

    def distances(self, pair: Pair, states: np.ndarray) -> np.ndarray:
        """The pair's FCL distance at each of the states (in contact: 0 for meshes, -1 for primitives)."""
        out = np.empty(len(states))
        for s, frames in enumerate(self.assembly.joint_frames(states)):
            mine = self.body_objects(pair[0], frames)
            others = self._others(pair, frames)
            out[s] = min(fcl.distance(a, b, _DISTANCE, fcl.DistanceResult()) for a in mine for b in others)
        return out

    # ---- FCL alone (no kernel library) ----------------------------------------------------------
    def _bounding_spheres(self) -> tuple[np.ndarray, ...]:
        """Centre (joint frame) and radius of each body's tree root; centre and radius of a sphere
        around each obstacle's parts (infinite for the OctoMap, whose part the kernel model makes)."""
        bodies, obstacles = self.assembly.bodies, self.assembly.obstacles
        body_c = np.array([b.tree.centers[b.tree.root] for b in bodies]).reshape(-1, 3)
        body_r = np.array([b.tree.radii[b.tree.root] for b in bodies])
        obs_c, obs_r = np.zeros((len(obstacles), 3)), np.full(len(obstacles), np.inf)
        for o, obs in enumerate(obstacles):
            if obs.parts:
                bounds = np.array([part.bound for part in obs.parts])
                obs_c[o] = bounds[:, :3].mean(axis=0)
                obs_r[o] = float(np.max(np.linalg.norm(bounds[:, :3] - obs_c[o], axis=1) + bounds[:, 3]))
        return body_c, body_r, obs_c, obs_r

    def _pair_values(self, per_body: np.ndarray | None, per_pair: np.ndarray | None) -> np.ndarray:
        """Per checked pair, the body's value (against obstacles) or the body pair's; zeros without."""
        pairs = self.assembly.pairs
        if per_body is None:
            return np.zeros(len(pairs))
        index = self.assembly.pair_index
        return np.array([per_pair[index[(i, j)]] if b else per_body[i] for i, j, b in pairs])

    def classify(
        self, states: np.ndarray, stop_at_first: bool, spacing: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The checker's classification by FCL alone: each pair within reach of its bounding spheres
        is decided by FCL; near contact: some pair is within the near margin (module docstring)."""
        pairs, assembly = self.assembly.pairs, self.assembly
        valid, near = np.ones(len(states), dtype=bool), np.zeros(len(states), dtype=bool)
        if not len(states) or not pairs:
            return valid, near
        if self._bounds is None:
            self._bounds = self._bounding_spheres()
        near_margin = self._pair_values(*assembly.margins(spacing))
        frames = assembly.joint_frames(states)
        body_c, body_r, obs_c, obs_r = self._bounds
        at = frames[:, [b.joint for b in assembly.bodies]]  # (S, B, 4, 4)
        centres = np.einsum("sbij,bj->sbi", at[..., :3, :3], body_c) + at[..., :3, 3]
        i, j, is_body = (np.array(column) for column in zip(*pairs))
        other_c, other_r = np.empty((len(states), len(pairs), 3)), np.empty(len(pairs))
        other_c[:, ~is_body], other_r[~is_body] = obs_c[j[~is_body]], obs_r[j[~is_body]]
        other_c[:, is_body], other_r[is_body] = centres[:, j[is_body]], body_r[j[is_body]]
        gap = np.linalg.norm(centres[:, i] - other_c, axis=2) - body_r[i] - other_r  # (S, P), at most the distance
        for s in range(len(states)):
            reach = np.nonzero(gap[s] <= near_margin)[0].tolist()
            if reach:
                self.place_bodies(frames[s])
            for p in reach:
                pair = pairs[p]
                if gap[s, p] <= 0.0 and self.contact(pair, None):
                    valid[s] = False
                    break
                if not near[s] and gap[s, p] <= near_margin[p] and near_margin[p] > 0:
                    near[s] = self.within(pair, float(near_margin[p]))
            if stop_at_first and not valid[s]:
                valid[s + 1 :] = False  # not examined: the caller only needs the first failure
                break
        return valid, near
