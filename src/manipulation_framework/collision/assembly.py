"""The engine's view of one move group in one world: the bodies the group moves, the obstacles
that stay put, which of their pairs are checked, and how far a joint's motion can move each."""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import fcl
import numpy as np

from ..model.shapes import Box, Cylinder, Geometry, Sphere
from ..robot.body import RobotBody
from ..robot.chain import KinematicChain
from .fcl_shapes import fcl_geometry, fcl_hull, fcl_transform, padded
from .kernel_bounds import holding_capsule
from .occupancy_grid import OccupancyGrid
from .scene_view import Allowed, SceneView
from .sphere_kernel import PartKind
from .sphere_trees import SphereTree, posed_tree, shapes_tree

OCTOMAP = "<octomap>"

#: a checked pair: (body, obstacle, False) or (body, body, True), by index
Pair = tuple[int, int, bool]


@dataclass
class Body:
    """A body moving with the group: a link, or an object attached to a moving link. Its FCL geometry
    (a mesh's BVH takes tens of ms to build) is made when an exact query first needs it."""

    name: str
    joint: int  # index of the last group joint upstream of it
    geometry: list[tuple[Geometry, np.ndarray]]  # our shapes, joint frame -> shape
    padding: float
    ignores: frozenset[str]  # names it may touch (its link and touch links, for attached objects)
    tree: SphereTree  # in the joint frame
    transient: bool = False  # at a pose that changes with every grasp (a finger, a held object)

    @functools.cached_property
    def shapes(self) -> list[tuple[fcl.CollisionGeometry, np.ndarray]]:
        """FCL geometry per shape, joint frame -> shape."""
        return [(fcl_geometry(g, self.padding), pose) for g, pose in self.geometry]

    @functools.cached_property
    def hulls(self) -> list[fcl.CollisionGeometry | None]:
        """The convex hull per shape (None: a primitive)."""
        return [fcl_hull(g, self.padding) for g, _ in self.geometry]


@dataclass
class Part:
    """One shape of an obstacle as the kernel sees it, in the planning frame."""

    kind: PartKind
    pose: np.ndarray
    size: np.ndarray  # box half extents; cylinder radius, half length; sphere radius
    bound: np.ndarray  # enclosing sphere: centre, radius
    tree: SphereTree | None = None  # static mesh, in the planning frame
    grid: OccupancyGrid | None = None  # OctoMap, in the part's frame (`pose`)


@dataclass
class Obstacle:
    """Something that does not move during the plan: world object, static link, attached-to-static."""

    name: str
    objects: list[fcl.CollisionObject] = field(default_factory=list)
    hulls: list[fcl.CollisionObject | None] = field(default_factory=list)  # convex hulls of mesh objects
    parts: list[Part] = field(default_factory=list)
    robot_link: bool = False  # a link the group does not move (its geometry is the robot's)
    transient: bool = False  # at a pose that will not come back (a held object, another arm's link)


def _part(shape: Geometry, pose: np.ndarray, padding: float, transient: bool, frame: np.ndarray | None = None) -> Part:
    """A shape at `pose` in the planning frame, or, with `frame` (planning frame <- its link), in the link's."""
    local, pose = pose, pose if frame is None else frame @ pose
    grown = padded(shape, padding)
    center = pose[:3, 3]
    if isinstance(grown, Box):
        half = 0.5 * np.asarray(grown.size, dtype=float)
        return Part(PartKind.BOX, pose, half, np.append(center, np.linalg.norm(half)))
    if isinstance(grown, Cylinder):
        size = np.array([grown.radius, 0.5 * grown.length, 0.0])
        return Part(PartKind.CYLINDER, pose, size, np.append(center, math.hypot(size[0], size[1])))
    if isinstance(grown, Sphere):
        return Part(PartKind.SPHERE, pose, np.array([grown.radius, 0.0, 0.0]), np.append(center, grown.radius))
    if frame is None:
        tree = shapes_tree([(shape, pose)], padding, transient)
    else:  # a link's shape, its tree kept in the link's frame and moved to where the link is now
        tree = posed_tree([(shape, local)], frame, padding)
    bound = np.append(tree.centers[tree.root], tree.radii[tree.root])
    return Part(PartKind.TREE, np.eye(4), np.zeros(3), bound, tree=tree)


def grid_part(grid: OccupancyGrid, pose: np.ndarray) -> Part:
    """The OctoMap's occupancy grid as a kernel part, at `pose` (planning frame <- grid frame)."""
    center, radius = grid.bound()
    return Part(PartKind.GRID, pose, np.zeros(3), np.append(pose[:3, :3] @ center + pose[:3, 3], radius), grid=grid)


def _obstacle(
    name: str,
    parts: list[tuple[Geometry, np.ndarray]],
    padding: float,
    transient: bool = False,
    frame: np.ndarray | None = None,
) -> Obstacle:
    """An obstacle from shapes posed in the planning frame (`transient`: at a pose that will not
    come back, as a held object's or a finger's), or, with `frame`, posed in the frame of the link they
    belong to (planning frame <- link), whose trees are kept in its frame and moved."""
    obs = Obstacle(name, transient=transient)
    for shape, pose in parts:
        placed = pose if frame is None else frame @ pose
        obs.objects.append(fcl.CollisionObject(fcl_geometry(shape, padding), fcl_transform(placed)))
        hull = fcl_hull(shape, padding)
        obs.hulls.append(None if hull is None else fcl.CollisionObject(hull, fcl_transform(placed)))
        obs.parts.append(_part(shape, pose, padding, transient, frame))
    return obs


def capsule(tree: SphereTree) -> np.ndarray:
    """A capsule holding every leaf of the tree: segment ends along its main axis and a radius (7,)."""
    return tree.derived("capsule", _capsule)


def _capsule(tree: SphereTree) -> np.ndarray:
    out = holding_capsule(tree.centers[tree.leaves], tree.radii[tree.leaves])
    out.setflags(write=False)
    return out


@dataclass
class Assembly:
    """The group's moving bodies and the world's obstacles, which pairs of them are checked, and
    lever arms: bounds on how far a joint's unit motion moves each body and each body pair apart."""

    chain: KinematicChain
    root_base: np.ndarray  # planning frame <- chain base, with the joints outside the group as they are
    ref_frames: list[np.ndarray]  # planning frame <- joint frames at the group's zero configuration
    bodies: list[Body]
    obstacles: list[Obstacle]
    octomap_index: int  # the OctoMap's obstacle, or -1
    check: np.ndarray  # (B, O) bool: the body / obstacle pairs checked
    body_pairs: list[tuple[int, int]]  # the body pairs checked
    # derived in __post_init__: each body's reach from its joint's origin, lever arms (B, dof) and
    # pair lever arms (pairs, dof)
    reach: list[float] = field(init=False)
    levers: np.ndarray = field(init=False)
    pair_levers: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.pair_index = {pair: p for p, pair in enumerate(self.body_pairs)}
        self.pairs: list[Pair] = [(int(i), int(o), False) for i, o in zip(*np.nonzero(self.check))]
        self.pairs += [(i, j, True) for i, j in self.body_pairs]
        self._lever_arms()

    def joint_frames(self, states: np.ndarray) -> np.ndarray:
        """Planning frame -> joint frames, (S, dof, 4, 4)."""
        frames = self.chain.fk_frames(states)[: self.chain.dof]
        return self.root_base @ np.stack(frames, axis=-3)

    def is_link(self, index: int) -> bool:
        """Body `index` is a robot link at a lasting pose: not an attached object or a finger, whose
        poses change with every grasp (a table for each would be built, and kept, per grasp)."""
        return not self.bodies[index].ignores and not self.bodies[index].transient

    def name(self, pair: Pair) -> tuple[str, str]:
        """The names of a pair's two members."""
        i, j, other_is_body = pair
        return self.bodies[i].name, (self.bodies[j] if other_is_body else self.obstacles[j]).name

    def margins(self, step: np.ndarray | None) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Half the largest relative displacement a joint step causes, per body (vs obstacles) and pair."""
        if step is None:
            return None, None
        step = np.abs(np.asarray(step, dtype=float))
        return 0.5 * self.levers @ step, 0.5 * self.pair_levers @ step

    def between(self, a: int, b: int) -> tuple[int, ...]:
        """The joints above `b` (with it) and below `a`, `a` one of those above `b` (or -1: all)."""
        return _after(self.chain, a, b)

    def span(self, a: int, b: int) -> float:
        """How far apart joint `a`'s origin and joint `b`'s can be: the segments between them, `a`
        one of the joints above `b` (a chain of several branches: on b's branch)."""
        return _span(self.chain, a, b)

    def workspace(self) -> tuple[np.ndarray, float] | None:
        """A sphere (planning frame) holding every moving body at every configuration of the group:
        around the first joint's origin of each branch, the segments after it, prismatic strokes and
        each body's reach (branches: one sphere holding theirs); None when a stroke is unbounded."""
        if not self.bodies:
            return (self.root_base @ self.chain.joints[0].pre)[:3, 3], 0.0
        stroke = _strokes(self.chain.joints)
        spheres = []
        for b, reach in zip(self.bodies, self.reach):
            path = self.chain.ancestors(b.joint)
            centre = (self.root_base @ self.chain.joints[path[0]].pre)[:3, 3]
            spheres.append((centre, self.span(path[0], b.joint) + sum(stroke[k] for k in path) + reach))
        centres = np.array([c for c, _ in spheres])
        centre = 0.5 * (centres.min(axis=0) + centres.max(axis=0))
        radius = max(float(np.linalg.norm(c - centre)) + r for c, r in spheres)
        return (centre, radius) if np.isfinite(radius) else None

    def _lever_arms(self) -> None:
        self.reach = [b.tree.derived("reach", _reach) for b in self.bodies]
        self.levers = np.zeros((len(self.bodies), self.chain.dof))
        for b, body in enumerate(self.bodies):
            self.levers[b] = _lever_row(self.chain, body.joint, self.reach[b])
        # a pair's relative pose changes with the joints above one of its bodies and not the other
        self.pair_levers = np.zeros((len(self.body_pairs), self.chain.dof))
        for p, (i, j) in enumerate(self.body_pairs):
            above_i = set(self.chain.ancestors(self.bodies[i].joint))
            above_j = set(self.chain.ancestors(self.bodies[j].joint))
            for k in above_i - above_j:
                self.pair_levers[p, k] = self.levers[i, k]
            for k in above_j - above_i:
                self.pair_levers[p, k] = self.levers[j, k]


@functools.lru_cache(maxsize=16)
def _lengths(chain: KinematicChain) -> tuple[float, ...]:
    """Per joint, the distance of its origin from its parent joint's (from the base for the first)."""
    return tuple(float(np.linalg.norm(j.pre[:3, 3])) for j in chain.joints)


def _after(chain: KinematicChain, a: int, b: int) -> tuple[int, ...]:
    """The joints above `b` (with it) that are below `a` (all of them for a = -1)."""
    path = chain.ancestors(b)
    return path if a < 0 else path[path.index(a) + 1 :]


def _span(chain: KinematicChain, a: int, b: int) -> float:
    lengths = _lengths(chain)
    return sum(lengths[k] for k in _after(chain, a, b))


@functools.lru_cache(maxsize=1024)
def _lever_row(chain: KinematicChain, joint: int, reach: float) -> tuple[float, ...]:
    """How far a unit motion of each joint can move a body below `joint` reaching `reach` from its
    origin, the arm stretched out: a point is at most this far from joint m's axis (a prismatic
    joint moves every point by its own travel: 1 m per m)."""
    joints, stroke = chain.joints, _strokes(chain.joints)
    row = [0.0] * len(joints)
    for m in chain.ancestors(joint):
        far = _span(chain, m, joint) + sum(stroke[k] for k in _after(chain, m, joint)) + reach
        row[m] = far if joints[m].type != "prismatic" else 1.0
    return tuple(row)


def _strokes(joints) -> list[float]:
    """How far each joint can carry what follows it along its axis: a prismatic joint's largest
    travel from zero, 0 for a revolute one."""
    return [max(abs(j.lower), abs(j.upper)) if j.type == "prismatic" else 0.0 for j in joints]


def _reach(tree: SphereTree) -> float:
    """How far the tree's leaves reach from its frame's origin."""
    return float(np.max(np.linalg.norm(tree.centers[tree.leaves], axis=1) + tree.radii[tree.leaves]))


def outside_joints(state: SceneView, chain: KinematicChain) -> tuple[tuple[str, float], ...]:
    """The values of the joints outside the group in `state` (name, value), sorted by name."""
    group = set(chain.joint_names)
    return tuple(sorted((name, float(value)) for name, value in state.robot_state.items() if name not in group))


@dataclass(frozen=True)
class RobotPart:
    """What an assembly takes from the robot alone, with the joints outside the group at given
    values: the links' poses at the group's zero configuration, the frames, the bodies of the
    links the group moves and the obstacles of those it does not. Shared by every assembly of
    those joint values (`robot_part`), so nothing here is changed after it is made."""

    poses: Mapping[str, np.ndarray]
    root_base: np.ndarray
    ref_frames: tuple[np.ndarray, ...]
    to_ref: tuple[np.ndarray, ...]  # joint frames <- planning frame
    bodies: tuple[Body, ...]
    static: tuple[Obstacle, ...]


def _moving(name: str, joint: int, offset: np.ndarray, shapes, padding: float, ignores, transient: bool) -> Body:
    """A body moving with group joint `joint`, its shapes placed by `offset` (joint frame <- body)."""
    placed = [(g, offset @ o) for g, o in shapes]
    return Body(name, joint, placed, padding, ignores, shapes_tree(placed, padding, transient), transient)


# a checker's build paid ~0.55 of its ~0.7 ms for these (UR5); few kept, since joints outside the
# group that change with every grasp (the fingers) make a new part each time, trees and all
@functools.lru_cache(maxsize=4)
def robot_part(body: RobotBody, chain: KinematicChain, outside: tuple[tuple[str, float], ...]) -> RobotPart:
    """The robot's part of every assembly of `chain` with the joints outside it at `outside`."""
    values = dict(outside)
    values.update(dict.fromkeys(chain.joint_names, 0.0))
    poses = body.tree.link_poses(values)
    root_base = poses[chain.base]
    ref_frames = tuple(root_base @ f for f in chain.fk_frames(np.zeros(chain.dof))[: chain.dof])
    to_ref = tuple(np.linalg.inv(f) for f in ref_frames)
    depends, loose = _dependencies(body, chain), _loose_links(body, chain)
    bodies, static = [], []
    for name, link in body.links.items():
        k = depends.get(name, -1)
        if k >= 0:
            offset = to_ref[k] @ poses[name]
            bodies.append(_moving(name, k, offset, link.shapes, link.padding, frozenset(), name in loose))
        else:
            loose_link = name in loose  # another arm's: its trees kept in its frame, moved to its pose
            parts = list(link.shapes) if loose_link else [(g, poses[name] @ o) for g, o in link.shapes]
            obstacle = _obstacle(name, parts, link.padding, loose_link, poses[name] if loose_link else None)
            obstacle.robot_link = True
            static.append(obstacle)
    for frame in (root_base, *ref_frames, *to_ref, *poses.values()):
        frame.setflags(write=False)
    return RobotPart(MappingProxyType(poses), root_base, ref_frames, to_ref, tuple(bodies), tuple(static))


def assemble(body: RobotBody, state: SceneView, chain: KinematicChain) -> Assembly:
    """The bodies `chain` moves and the obstacles of `state`, with the joints outside the group at
    the state's values."""
    robot = robot_part(body, chain, outside_joints(state, chain))
    poses, depends = robot.poses, _dependencies(body, chain)
    bodies: list[Body] = list(robot.bodies)
    obstacles: list[Obstacle] = list(robot.static)
    for oid, att in state.attached.items():
        k = depends.get(att.link, -1)
        at = poses[att.link] @ att.object.pose
        if k >= 0:
            offset = robot.to_ref[k] @ at
            bodies.append(_moving(oid, k, offset, att.object.shapes, 0.0, att.touch_links | {att.link}, True))
        else:
            obstacles.append(_obstacle(oid, [(g, at @ o) for g, o in att.object.shapes], 0.0, True))
    for oid, obj in state.world.items():
        obstacles.append(_obstacle(oid, [(g, obj.pose @ o) for g, o in obj.shapes], 0.0))
    octomap_index = -1
    if state.octomap is not None and state.octomap.fcl_object is not None:
        octomap_index = len(obstacles)
        obstacles.append(Obstacle(OCTOMAP, [state.octomap.fcl_object], [None]))

    check, body_pairs = _checked_pairs(
        tuple((b.name, b.ignores) for b in bodies), tuple(o.name for o in obstacles), state.allowed
    )
    return Assembly(
        chain,
        robot.root_base,
        list(robot.ref_frames),
        bodies,
        obstacles,
        octomap_index,
        check,
        body_pairs,
    )


@functools.lru_cache(maxsize=16)  # of the robot alone: the same for every world's checker
def _dependencies(body: RobotBody, chain: KinematicChain) -> Mapping[str, int]:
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
    return MappingProxyType(out)  # cached: shared by every checker, so read-only


@functools.lru_cache(maxsize=16)
def _loose_links(body: RobotBody, chain: KinematicChain) -> frozenset[str]:
    """Links that joints outside the group move (fingers, another arm): their poses in the
    group's frames change with every grasp."""
    group = set(chain.joint_names)
    out = set()
    for link in body.model.links:
        joint = body.model.parent_joint(link)
        while joint is not None:
            if joint.type != "fixed" and joint.name not in group:
                out.add(link)
                break
            joint = body.model.parent_joint(joint.parent)
    return frozenset(out)


def _checked_pairs(
    bodies: tuple[tuple[str, frozenset[str]], ...], obstacles: tuple[str, ...], allowed: Allowed
) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Which body / obstacle pairs (B, O) and which body pairs are checked, for bodies given as
    (name, names it may touch); kept per ACM when the ACM is hashable (a frozen one is: every
    world's checker asks again, ~300 lookups on the UR5 with its gripper)."""
    try:
        hash(allowed)
    except TypeError:  # an ACM that cannot be hashed: asked every time
        return _checked_pairs_of(bodies, obstacles, allowed)
    check, pairs = _checked_pairs_kept(bodies, obstacles, allowed)
    return check, list(pairs)


def _checked_pairs_of(
    bodies: tuple[tuple[str, frozenset[str]], ...], obstacles: tuple[str, ...], allowed: Allowed
) -> tuple[np.ndarray, list[tuple[int, int]]]:
    def checked(body: tuple[str, frozenset[str]], other: str) -> bool:
        return other not in body[1] and not allowed.allowed(body[0], other)

    check = np.array([[checked(b, o) for o in obstacles] for b in bodies], dtype=bool).reshape(len(bodies), -1)
    check.setflags(write=False)
    pairs = [
        (i, j)
        for i in range(len(bodies))
        for j in range(i + 1, len(bodies))
        if checked(bodies[i], bodies[j][0]) and checked(bodies[j], bodies[i][0])
    ]
    return check, pairs


_checked_pairs_kept = functools.lru_cache(maxsize=64)(_checked_pairs_of)
