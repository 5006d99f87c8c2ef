"""Collision checking of one move group's states against one scene snapshot.

Exact answers come from python-fcl. Two conservative sphere levels come first, vectorised
over many states: coarse spheres enclosing every moving shape are tested against boxes
enclosing every obstacle (and a distance grid of the OctoMap); where nothing touches, the
state is free for certain. Body pairs whose coarse spheres touched are re-tested with fine
spheres against the obstacles' exact primitives; only pairs still touching go to FCL.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, field

import fcl
import numpy as np

from ..model.shapes import Box, Cylinder, Geometry, Sphere
from ..robot.chain import KinematicChain
from .fcl_shapes import fcl_geometry, fcl_hull, fcl_transform, padded
from .planning_scene import SceneState
from .robot_body import RobotBody
from .spheres import shape_spheres

OCTOMAP = "<octomap>"
_FINE_TRIAL = 64  # states a pair's fine test is tried on before its usefulness is judged
_FINE_WORTH = 0.25  # the fine test is kept for a pair while it clears at least this share
_REQUEST = fcl.CollisionRequest()
_DISTANCE = fcl.DistanceRequest()


@dataclass
class _Body:
    """A body moving with the group: a link, or an object attached to a moving link."""

    name: str
    joint: int  # index of the last group joint upstream of it
    shapes: list[tuple[fcl.CollisionGeometry, np.ndarray]]  # geometry, joint frame -> shape
    ignores: frozenset[str]  # names it may touch (its link and touch links, for attached objects)
    hulls: list[fcl.CollisionGeometry | None]  # convex hull per shape (None: a primitive)
    fine_centers: np.ndarray  # (k, 3) in the joint frame
    fine_radii: np.ndarray


@dataclass
class _Obstacle:
    """Something that does not move during the plan: world object, static link, attached-to-static."""

    name: str
    objects: list[fcl.CollisionObject] = field(default_factory=list)
    hulls: list[fcl.CollisionObject | None] = field(default_factory=list)  # convex hulls of mesh objects
    boxes: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)  # exact: pose, half extents
    cylinders: list[tuple[np.ndarray, float, float]] = field(default_factory=list)  # pose, radius, half length
    sphere_centers: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # exact spheres, mesh covers
    sphere_radii: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass(frozen=True)
class Contact:
    """Two named bodies in contact."""

    a: str
    b: str


def _obstacle(name: str, parts: list[tuple[Geometry, np.ndarray]], padding: float) -> _Obstacle:
    """An obstacle from shapes posed in the planning frame."""
    obs = _Obstacle(name)
    centers, radii = [], []
    for shape, pose in parts:
        obs.objects.append(fcl.CollisionObject(fcl_geometry(shape, padding), fcl_transform(pose)))
        hull = fcl_hull(shape, padding)
        obs.hulls.append(None if hull is None else fcl.CollisionObject(hull, fcl_transform(pose)))
        grown = padded(shape, padding)
        if isinstance(grown, Box):
            obs.boxes.append((pose, 0.5 * np.asarray(grown.size, dtype=float)))
        elif isinstance(grown, Cylinder):
            obs.cylinders.append((pose, grown.radius, 0.5 * grown.length))
        elif isinstance(grown, Sphere):
            centers.append(pose[:3, 3][None])
            radii.append(np.array([grown.radius]))
        else:
            c, r = shape_spheres(shape, pose, padding, fine=True)
            centers.append(c)
            radii.append(r)
    if centers:
        obs.sphere_centers, obs.sphere_radii = np.concatenate(centers), np.concatenate(radii)
    return obs


def _box_hits(centers: np.ndarray, radii: np.ndarray, pose: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Which spheres (..., 3) with radii (...,) touch the box."""
    local = np.abs((centers - pose[:3, 3]) @ pose[:3, :3])
    excess = np.maximum(local - half, 0.0)
    return np.einsum("...j,...j->...", excess, excess) < radii * radii


def _cylinder_hits(centers: np.ndarray, radii: np.ndarray, pose: np.ndarray, radius: float, half: float) -> np.ndarray:
    local = (centers - pose[:3, 3]) @ pose[:3, :3]
    radial = np.maximum(np.hypot(local[..., 0], local[..., 1]) - radius, 0.0)
    axial = np.maximum(np.abs(local[..., 2]) - half, 0.0)
    return radial * radial + axial * axial < radii * radii


def _sphere_hits(centers: np.ndarray, radii: np.ndarray, others: np.ndarray, other_radii: np.ndarray) -> np.ndarray:
    """(..., k) spheres vs (m,) spheres: which of the first touch any of the second."""
    d = centers[..., :, None, :] - others
    reach = radii[:, None] + other_radii
    return np.any(np.einsum("...kmj,...kmj->...km", d, d) < reach * reach, axis=-1)


class CollisionChecker:
    """Checks configurations of `chain` (the move group) in `state`; not shared between threads."""

    def __init__(self, body: RobotBody, state: SceneState, chain: KinematicChain) -> None:
        self.chain = chain
        self.state = state
        values = dict(state.robot_state)
        values.update(dict.fromkeys(chain.joint_names, 0.0))
        poses = body.tree.link_poses(values)
        self._root_base = poses[chain.base]
        ref_frames = [self._root_base @ f for f in chain.fk_frames(np.zeros(chain.dof))[:-1]]
        depends = self._dependencies(body, chain)
        self.bodies: list[_Body] = []
        self.obstacles: list[_Obstacle] = []
        coarse: list[tuple[int, np.ndarray, np.ndarray]] = []  # body index, centres in joint frame, radii

        def add_moving(name, joint, offset, shapes, padding, ignores):
            fine = [shape_spheres(g, offset @ o, padding, fine=True) for g, o in shapes]
            self.bodies.append(
                _Body(
                    name,
                    joint,
                    [(fcl_geometry(g, padding), offset @ o) for g, o in shapes],
                    ignores,
                    [fcl_hull(g, padding) for g, _ in shapes],
                    np.concatenate([c for c, _ in fine]),
                    np.concatenate([r for _, r in fine]),
                )
            )
            for g, o in shapes:
                coarse.append((len(self.bodies) - 1, *shape_spheres(g, offset @ o, padding)))

        for name, link in body.links.items():
            k = depends.get(name, -1)
            if k >= 0:
                add_moving(name, k, np.linalg.inv(ref_frames[k]) @ poses[name], link.shapes, link.padding, frozenset())
            else:
                self.obstacles.append(_obstacle(name, [(g, poses[name] @ o) for g, o in link.shapes], link.padding))
        for oid, att in state.attached.items():
            k = depends.get(att.link, -1)
            at = poses[att.link] @ att.object.pose
            if k >= 0:
                add_moving(
                    oid, k, np.linalg.inv(ref_frames[k]) @ at, att.object.shapes, 0.0, att.touch_links | {att.link}
                )
            else:
                self.obstacles.append(_obstacle(oid, [(g, at @ o) for g, o in att.object.shapes], 0.0))
        for oid, obj in state.world.items():
            self.obstacles.append(_obstacle(oid, [(g, obj.pose @ o) for g, o in obj.shapes], 0.0))
        self._octomap_index = -1
        if state.octomap is not None and state.octomap.fcl_object is not None:
            self._octomap_index = len(self.obstacles)
            self.obstacles.append(_Obstacle(OCTOMAP, [state.octomap.fcl_object], [None]))

        allowed = state.allowed
        self._check = np.array(
            [[self._checked(b, o.name, allowed) for o in self.obstacles] for b in self.bodies], dtype=bool
        ).reshape(len(self.bodies), len(self.obstacles))
        self._body_pairs = [
            (i, j)
            for i in range(len(self.bodies))
            for j in range(i + 1, len(self.bodies))
            if self._checked(self.bodies[i], self.bodies[j].name, allowed)
            and self._checked(self.bodies[j], self.bodies[i].name, allowed)
        ]
        self._build_coarse(coarse)
        if self._octomap_index >= 0:
            # the grid reaches a sphere radius beyond the voxels: centres outside it are then clear
            reach = max(float(self._sph_radius.max(initial=0.0)), max(float(b.fine_radii.max()) for b in self.bodies))
            self._grid = state.octomap.distance_grid(margin=reach + 0.01)
        self._pair_index = {pair: p for p, pair in enumerate(self._body_pairs)}
        self._lever_arms()
        # Pairs that are always near (a link and its neighbour's housing) rarely clear at the fine
        # level; after a trial the fine test is skipped for them and FCL answers directly.
        self._fine_stats: dict[tuple[int, int, bool], tuple[int, int]] = defaultdict(lambda: (0, 0))
        self._fcl_bodies = [[fcl.CollisionObject(g, fcl.Transform()) for g, _ in b.shapes] for b in self.bodies]
        self._fcl_hulls = [[h and fcl.CollisionObject(h, fcl.Transform()) for h in b.hulls] for b in self.bodies]

    def _build_coarse(self, coarse: list[tuple[int, np.ndarray, np.ndarray]]) -> None:
        """Flat arrays of the coarse spheres, the obstacles' enclosing boxes and the sphere pairs."""
        owners = [np.full(len(r), i) for i, _, r in coarse]
        self._sph_owner = np.concatenate(owners).astype(int) if owners else np.zeros(0, int)
        self._sph_local = np.concatenate([c for _, c, _ in coarse]) if coarse else np.zeros((0, 3))
        self._sph_radius = np.concatenate([r for _, _, r in coarse]) if coarse else np.zeros(0)
        self._sph_joint = np.array([self.bodies[i].joint for i in self._sph_owner], dtype=int)
        box_pose, box_half, box_owner = [], [], []
        for index, obs in enumerate(self.obstacles):
            if index == self._octomap_index:
                continue
            for pose, half in obs.boxes:
                box_pose.append(pose), box_half.append(half), box_owner.append(index)
            for pose, radius, half in obs.cylinders:
                box_pose.append(pose), box_half.append(np.array([radius, radius, half])), box_owner.append(index)
            if len(obs.sphere_radii):  # one enclosing box of its spheres, axis-aligned
                lo = (obs.sphere_centers - obs.sphere_radii[:, None]).min(axis=0)
                hi = (obs.sphere_centers + obs.sphere_radii[:, None]).max(axis=0)
                pose = np.eye(4)
                pose[:3, 3] = 0.5 * (lo + hi)
                box_pose.append(pose), box_half.append(0.5 * (hi - lo)), box_owner.append(index)
        self._box_pose = np.array(box_pose).reshape(-1, 4, 4)
        self._box_half = np.array(box_half).reshape(-1, 3)
        self._box_owner = np.array(box_owner, dtype=int)
        self._box_center = self._box_pose[:, :3, 3]
        self._box_reach = np.linalg.norm(self._box_half, axis=1)
        self._owner_spheres = [np.nonzero(self._sph_owner == i)[0] for i in range(len(self.bodies))]
        self._body_joint = np.array([b.joint for b in self.bodies], dtype=int)
        local, reach = [], []
        for idx in self._owner_spheres:
            c = self._sph_local[idx]
            mid = 0.5 * (c.min(axis=0) + c.max(axis=0)) if len(c) else np.zeros(3)
            local.append(mid)
            reach.append(float(np.max(np.linalg.norm(c - mid, axis=1) + self._sph_radius[idx])) if len(c) else 0.0)
        self._body_local = np.array(local).reshape(-1, 3)
        self._body_radius = np.array(reach)
        self._sph_count = np.array([len(idx) for idx in self._owner_spheres], dtype=int)
        # a body's coarse spheres are contiguous (added body by body): its first index and count
        self._sph_start = np.array([idx[0] if len(idx) else 0 for idx in self._owner_spheres], dtype=int)
        self._body_box_check = self._check[:, self._box_owner][None]
        self._body_reach = np.array([reach[i] + reach[j] for i, j in self._body_pairs])
        self._pair_a = np.array([i for i, _ in self._body_pairs], dtype=int)
        self._pair_b = np.array([j for _, j in self._body_pairs], dtype=int)

    def _lever_arms(self) -> None:
        """Bounds on how far a joint's unit motion moves each body (vs obstacles) and each pair apart."""
        joints = self.chain.joints
        seg = [float(np.linalg.norm(joints[m + 1].pre[:3, 3])) for m in range(len(joints) - 1)]
        self._levers = np.zeros((len(self.bodies), len(joints)))
        for b, body in enumerate(self.bodies):
            reach = float(np.max(np.linalg.norm(body.fine_centers, axis=1) + body.fine_radii))
            for m in range(body.joint + 1):
                # a point of the body is at most this far from joint m's axis
                revolute = joints[m].type != "prismatic"
                self._levers[b, m] = sum(seg[m : body.joint]) + reach if revolute else 1.0
        self._pair_levers = np.zeros((len(self._body_pairs), len(joints)))
        for p, (i, j) in enumerate(self._body_pairs):
            inner, outer = sorted((i, j), key=lambda k: self.bodies[k].joint)
            between = slice(self.bodies[inner].joint + 1, self.bodies[outer].joint + 1)
            self._pair_levers[p, between] = self._levers[outer, between]

    @staticmethod
    def _dependencies(body: RobotBody, chain: KinematicChain) -> dict[str, int]:
        """For each link moved by the group, the index of the last group joint above it."""
        index = {name: i for i, name in enumerate(chain.joint_names)}
        out = {}
        for link in body.model.links:
            joint = body.model.parent_joint(link)
            last = -1
            while joint is not None:
                last = max(last, index.get(joint.name, -1))
                joint = body.model.parent_joint(joint.parent)
            if last >= 0:
                out[link] = last
        return out

    @staticmethod
    def _checked(body: _Body, other: str, allowed) -> bool:
        return other not in body.ignores and not allowed.allowed(body.name, other)

    # ---- geometry of states --------------------------------------------------------------
    def joint_frames(self, states: np.ndarray) -> np.ndarray:
        """Planning frame -> joint frames, (S, dof, 4, 4)."""
        frames = self.chain.fk_frames(states)[:-1]
        return self._root_base @ np.stack(frames, axis=-3)

    def sphere_centers(self, frames: np.ndarray) -> np.ndarray:
        """Centres (S, Nsph, 3) of the coarse moving spheres."""
        f = frames[:, self._sph_joint]
        return np.einsum("snij,nj->sni", f[..., :3, :3], self._sph_local) + f[..., :3, 3]

    def _fine_centers(self, index: int, frames: np.ndarray) -> np.ndarray:
        body = self.bodies[index]
        f = frames[:, body.joint]
        return np.einsum("sij,kj->ski", f[:, :3, :3], body.fine_centers) + f[:, None, :3, 3]

    # ---- level 1: coarse spheres -----------------------------------------------------------
    def _coarse(
        self, centers: np.ndarray, frames: np.ndarray, body_margin: np.ndarray, pair_margin: np.ndarray
    ) -> dict[tuple[int, int, bool], np.ndarray]:
        """The states (index arrays) at which each (body, other, other_is_body) pair may touch."""
        r = self._sph_radius + body_margin[self._sph_owner]  # against obstacles
        rs = self._sph_radius  # between bodies: the pair's margin is added per pair
        groups: dict[tuple[int, int, bool], list[np.ndarray]] = defaultdict(list)
        bc = self._body_centers(frames)
        if len(self._box_owner):
            # body bounding spheres against box bounding spheres, then each sphere of a near body
            # against the box itself
            d = bc[:, :, None, :] - self._box_center[None, None]
            reach = self._body_radius[:, None] + body_margin[:, None] + self._box_reach[None, :]
            near = (np.einsum("sboj,sboj->sbo", d, d) < reach * reach) & self._body_box_check
            s, b, o = np.nonzero(near)
            if len(s):
                counts = self._sph_count[b]
                s, o = np.repeat(s, counts), np.repeat(o, counts)
                first = np.repeat(self._sph_start[b], counts)
                n = first + np.arange(len(first)) - np.repeat(np.cumsum(counts) - counts, counts)
                local = np.abs(
                    np.einsum("pk,pkj->pj", centers[s, n] - self._box_pose[o, :3, 3], self._box_pose[o, :3, :3])
                )
                excess = np.maximum(local - self._box_half[o], 0.0)
                hit = (excess * excess).sum(1) < r[n] ** 2
                self._group(groups, s[hit], self._sph_owner[n[hit]], self._box_owner[o[hit]], False)
        if self._body_pairs:
            # body bounding spheres first, all pairs at once; sphere pairs only where those touch
            dd = bc[:, self._pair_a] - bc[:, self._pair_b]
            near_all = np.einsum("spk,spk->sp", dd, dd) < (self._body_reach + pair_margin) ** 2
            for p in np.nonzero(near_all.any(axis=0))[0].tolist():
                i, j = self._body_pairs[p]
                near = np.nonzero(near_all[:, p])[0]
                a = centers[near][:, self._owner_spheres[i]]
                b = centers[near][:, self._owner_spheres[j]]
                d = a[:, :, None, :] - b[:, None, :, :]
                rr = rs[self._owner_spheres[i]][:, None] + rs[self._owner_spheres[j]][None, :] + pair_margin[p]
                hit = np.any(((d * d).sum(-1) < rr * rr).reshape(len(near), -1), axis=1)
                if hit.any():
                    groups[(i, j, True)].append(near[hit])
        if self._octomap_index >= 0:
            s, n = np.nonzero(self._voxel_hits(centers, r) & self._check[self._sph_owner, self._octomap_index][None])
            self._group(groups, s, self._sph_owner[n], np.full(len(n), self._octomap_index), False)
        return {pair: np.unique(np.concatenate(parts)) for pair, parts in groups.items()}

    @staticmethod
    def _group(groups, states: np.ndarray, bodies: np.ndarray, others: np.ndarray, other_is_body: bool) -> None:
        if len(states) == 0:
            return
        keys = np.unique(np.stack([bodies, others, states], axis=1), axis=0)
        splits = np.nonzero(np.any(np.diff(keys[:, :2], axis=0) != 0, axis=1))[0] + 1
        for chunk in np.split(keys, splits):
            groups[(int(chunk[0, 0]), int(chunk[0, 1]), other_is_body)].append(chunk[:, 2])

    def _body_centers(self, frames: np.ndarray) -> np.ndarray:
        """Centres (S, B, 3) of each moving body's bounding sphere."""
        f = frames[:, self._body_joint]
        return np.einsum("sbij,bj->sbi", f[..., :3, :3], self._body_local) + f[..., :3, 3]

    def _voxel_hits(self, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """Which spheres (S, k) may touch an occupied voxel, from the cached distance grid."""
        grid = self._grid
        cells = np.floor((centers - grid.origin) / grid.cell).astype(int)
        inside = np.all((cells >= 0) & (cells < grid.shape), axis=-1)
        clearance = np.full(centers.shape[:-1], grid.margin)  # outside the grid: at least the margin away
        idx = cells[inside]
        clearance[inside] = grid.distance[idx[:, 0], idx[:, 1], idx[:, 2]] - grid.slack
        return clearance < radii

    # ---- level 2: fine spheres against exact primitives ------------------------------------
    def _fine(self, pair: tuple[int, int, bool], states: np.ndarray, frames: np.ndarray, margin: float) -> np.ndarray:
        """The subset of `states` at which the pair's fine covers, grown by `margin`, still touch."""
        i, j, other_is_body = pair
        f = frames[states]
        a = self._fine_centers(i, f)
        ra = self.bodies[i].fine_radii + margin
        if other_is_body:
            b, rb = self._fine_centers(j, f), self.bodies[j].fine_radii
            d = a[:, :, None, :] - b[:, None, :, :]
            reach = ra[:, None] + rb[None, :]
            hit = np.einsum("skmj,skmj->skm", d, d) < reach * reach
            return states[np.any(hit, axis=(1, 2))]
        if j == self._octomap_index:
            return states[np.any(self._voxel_hits(a, ra), axis=1)]
        obs = self.obstacles[j]
        hit = np.zeros(a.shape[:2], dtype=bool)
        for pose, half in obs.boxes:
            hit |= _box_hits(a, ra, pose, half)
        for pose, radius, half in obs.cylinders:
            hit |= _cylinder_hits(a, ra, pose, radius, half)
        if len(obs.sphere_radii):
            hit |= _sphere_hits(a, ra, obs.sphere_centers, obs.sphere_radii)
        return states[np.any(hit, axis=1)]

    # ---- level 3: FCL ----------------------------------------------------------------------
    def _body_objects(self, index: int, frames: np.ndarray, hulls: bool = False) -> list:
        """FCL objects (or convex hulls, None for primitives) of body `index`, moved to the state `frames`."""
        body = self.bodies[index]
        frame = frames[body.joint]
        objects = self._fcl_hulls[index] if hulls else self._fcl_bodies[index]
        for obj, (_, offset) in zip(objects, body.shapes):
            if obj is not None:
                obj.setTransform(fcl_transform(frame @ offset))
        return objects

    def _exact_pair(self, pair: tuple[int, int, bool], frames: np.ndarray, margin: float = 0.0) -> bool:
        """FCL: True when the pair is in contact (or, with a margin, closer than it).

        Convex hulls (which contain their meshes) are tried first: shape pairs whose hulls are
        apart are apart; only the others are asked of the meshes.
        """
        i, j, other_is_body = pair
        mine = self._body_objects(i, frames)
        others = self._body_objects(j, frames) if other_is_body else self.obstacles[j].objects
        if margin > 0.0:  # distance is -1 in contact
            return any(fcl.distance(a, b, _DISTANCE, fcl.DistanceResult()) <= margin for a in mine for b in others)
        my_hulls = self._body_objects(i, frames, hulls=True)
        other_hulls = self._body_objects(j, frames, hulls=True) if other_is_body else self.obstacles[j].hulls
        for a, ha in zip(mine, my_hulls, strict=True):
            for b, hb in zip(others, other_hulls, strict=True):
                if ha is None and hb is None:
                    if fcl.collide(a, b, _REQUEST, fcl.CollisionResult()) > 0:
                        return True
                elif fcl.collide(ha or a, hb or b, _REQUEST, fcl.CollisionResult()) > 0:
                    if fcl.collide(a, b, _REQUEST, fcl.CollisionResult()) > 0:
                        return True
        return False

    def _name(self, pair: tuple[int, int, bool]) -> Contact:
        i, j, other_is_body = pair
        return Contact(self.bodies[i].name, (self.bodies[j] if other_is_body else self.obstacles[j]).name)

    # ---- public checks ---------------------------------------------------------------------
    def valid_states(
        self, states: np.ndarray, stop_at_first: bool = False, step: np.ndarray | None = None
    ) -> np.ndarray:
        """Collision-free mask (S,) for states (S, dof): exact, accelerated by the sphere levels.

        With `step` (the largest joint change to the neighbouring states), each state must also
        keep every pair apart by half of what the step can move them relative to each other:
        then nothing can touch anywhere between neighbouring states either.
        """
        states = np.asarray(states, dtype=float).reshape(-1, self.chain.dof)
        body_margin, pair_margin = self._margins(step)
        frames = self.joint_frames(states)
        suspects: dict[int, list[tuple[tuple[int, int, bool], float]]] = defaultdict(list)
        for pair, at in self._coarse(self.sphere_centers(frames), frames, body_margin, pair_margin).items():
            margin = float(pair_margin[self._pair_index[pair[:2]]] if pair[2] else body_margin[pair[0]])
            tries, cleared = self._fine_stats[pair]
            if tries < _FINE_TRIAL or cleared >= _FINE_WORTH * tries:
                left = self._fine(pair, at, frames, margin)
                self._fine_stats[pair] = (tries + len(at), cleared + len(at) - len(left))
                at = left
            for s in at.tolist():
                suspects[s].append((pair, margin))
        valid = np.ones(len(states), dtype=bool)
        for s in sorted(suspects):
            if any(self._exact_pair(pair, frames[s], margin) for pair, margin in suspects[s]):
                valid[s] = False
                if stop_at_first:
                    valid[s + 1 :] = False  # not examined: the caller only needs the first failure
                    break
        return valid

    def _margins(self, step: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Half the largest relative displacement a joint step causes, per body (vs obstacles) and pair."""
        if step is None:
            return np.zeros(len(self.bodies)), np.zeros(len(self._body_pairs))
        step = np.abs(np.asarray(step, dtype=float))
        return 0.5 * self._levers @ step, 0.5 * self._pair_levers @ step

    def is_valid(self, q: np.ndarray) -> bool:
        """True when configuration q is collision-free."""
        return bool(self.valid_states(q)[0])

    def contacts(self, q: np.ndarray) -> list[Contact]:
        """Every contact at configuration q, from FCL on all checked pairs (no sphere shortcut)."""
        frames = self.joint_frames(np.asarray(q, dtype=float).reshape(1, -1))[0]
        pairs = [
            (i, o, False) for i in range(len(self.bodies)) for o in range(len(self.obstacles)) if self._check[i, o]
        ]
        pairs += [(i, j, True) for i, j in self._body_pairs]
        return [self._name(p) for p in pairs if self._exact_pair(p, frames)]

    def motion_valid(
        self, a: np.ndarray, b: np.ndarray, resolution: float, max_displacement: float | None = None
    ) -> bool:
        """True when the straight joint-space segment a -> b is free.

        Samples are at most `resolution` apart in every joint. With `max_displacement` (m) the
        whole motion is checked, not only its samples: samples then also move no point of the
        robot by more than that, and each is checked with the margin of `valid_states(step=...)`
        (at most half of it), which covers the motion between them. The end and every eighth
        sample go first: most blocked edges fail there, at a fraction of the cost of the batch.
        """
        delta = np.abs(b - a)
        steps = max(1, math.ceil(float(np.max(delta)) / resolution))
        if max_displacement is not None and len(self.bodies):
            steps = max(steps, math.ceil(float(np.max(self._levers @ delta)) / max_displacement))
        t = np.linspace(0.0, 1.0, steps + 1)
        step = (b - a) / steps if max_displacement is not None else None
        first = np.zeros(steps + 1, dtype=bool)
        first[::-8] = True
        for part in (t[first], t[~first]):
            states = a + part[:, None] * (b - a)
            if len(part) and not np.all(self.valid_states(states, stop_at_first=True, step=step)):
                return False
        return True
