"""What `make_cell` reads from a composed cell's URDF (and its SRDF): the arm's chain, the gripper's
finger joints, tool centre point, closing and approach axes, opening map and contact region, home."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..model.errors import ConfigError
from ..robot.body import collision_points
from ..robot.srdf import Semantics
from ..robot.tree import TreeKinematics
from ..robot.urdf_model import Joint, RobotModel

log = logging.getLogger(__name__)

#: words that mark a leaf joint as a finger when nothing else says so
FINGER_WORDS = ("finger", "knuckle", "jaw", "gripper")
#: axes within this angle (rad) of a principal axis are snapped onto it
SNAP = np.radians(5.0)


@dataclass(frozen=True)
class Arm:
    """The arm's move group: its name, joints, chain from base_link to tip_link."""

    name: str
    joints: tuple[str, ...]
    base_link: str
    tip_link: str


@dataclass(frozen=True)
class Gripper:
    """A parallel gripper: its driven finger joints (one or two; mimic joints follow), the links that
    touch a held object, its tool centre point (the hand link and the TCP's pose in it, when the URDF has
    no TCP link), axes in the TCP frame and its opening = offset + scale * the first joint."""

    joints: tuple[str, ...]
    finger_links: tuple[str, ...]
    hand_link: str
    tcp_link: str
    tcp_in_hand: np.ndarray | None  # hand -> TCP, when the TCP link is to be made
    closing_axis: tuple[float, float, float]
    approach_axis: tuple[float, float, float]
    scale: float
    offset: float
    min_opening: float
    max_opening: float
    depth: float
    reach: tuple[float, float]
    max_speed: float
    effort: float

    def position(self, opening: float) -> float:
        """The finger joints' position at an opening (m)."""
        return (opening - self.offset) / self.scale


def _children(model: RobotModel) -> dict[str, list[Joint]]:
    out: dict[str, list[Joint]] = {}
    for joint in model.joints.values():
        out.setdefault(joint.parent, []).append(joint)
    return out


def _below(model: RobotModel, link: str) -> list[Joint]:
    """Every joint below a link."""
    children, out, stack = _children(model), [], [link]
    while stack:
        for joint in children.get(stack.pop(), []):
            out.append(joint)
            stack.append(joint.child)
    return out


def finger_joints(model: RobotModel, semantics: Semantics | None, given: list[str] | None) -> list[str]:
    """The driven finger joints: as given, else the SRDF end effector's group, else the actuated leaf
    joints that are prismatic, lead a mimic joint or are named like fingers."""
    if given:
        for name in given:
            if name not in model.joints:
                raise ConfigError(f"--fingers: no joint {name!r} in the cell (joints: {sorted(model.joints)})")
            if not model.joints[name].actuated:
                raise ConfigError(f"--fingers: joint {name!r} is {model.joints[name].type} or a mimic joint")
        return list(given)
    if semantics is not None:
        for _, (_, group) in sorted(semantics.end_effectors.items()):
            g = semantics.groups.get(group)
            hand = [j for j in (g.joints if g else ()) if j in model.joints and model.joints[j].actuated]
            if g is not None and hand and not g.chain:
                # an end effector's group of the arm (MoveIt's Panda names the arm) is not a hand
                if all(not any(x.actuated for x in _below(model, model.joints[j].child)) for j in hand):
                    return hand
    leaders = {j.mimic.joint for j in model.joints.values() if j.mimic is not None}
    leaves = [j for j in model.joints.values() if j.actuated and not any(x.actuated for x in _below(model, j.child))]
    fingers = [
        j.name
        for j in leaves
        if j.type == "prismatic" or j.name in leaders or any(w in j.name.lower() for w in FINGER_WORDS)
    ]
    return sorted(fingers)


def _ancestors(model: RobotModel, link: str) -> list[str]:
    out = [link]
    while (joint := model.parent_joint(out[-1])) is not None:
        out.append(joint.parent)
    return out


def hand_link(model: RobotModel, fingers: list[str]) -> str:
    """The deepest link above every finger joint."""
    paths = [_ancestors(model, model.joints[f].parent) for f in fingers]
    common = [link for link in paths[0] if all(link in p for p in paths[1:])]
    return common[0]


def tcp_of(model: RobotModel, hand: str, semantics: Semantics | None, given: str | None) -> str | None:
    """The tool centre point link: as given, else an SRDF end effector's parent link fixed to the hand,
    else a link fixed to the hand named like a TCP; None when there is none (one is to be made)."""
    if given:
        return given
    fixed = [hand]
    for joint in _below(model, hand):
        if joint.type == "fixed" and joint.parent in fixed:
            fixed.append(joint.child)
    if semantics is not None:
        for _, (parent, _) in sorted(semantics.end_effectors.items()):
            if parent in fixed[1:]:
                return parent
    named = [link for link in fixed[1:] if "tcp" in link.lower()]
    return named[0] if named else None


def arm_of(model: RobotModel, hand: str, semantics: Semantics | None, name: str | None) -> Arm:
    """The actuated joints from the root to the hand: the arm (named as the SRDF's group of them)."""
    chain = [
        model.parent_joint(link) for link in reversed(_ancestors(model, hand)) if model.parent_joint(link) is not None
    ]
    actuated = [j for j in chain if j.actuated]
    if not actuated:
        raise ConfigError(f"no actuated joint between the root {model.root!r} and the hand {hand!r}: no arm")
    joints = tuple(j.name for j in actuated)
    group = name
    if group is None and semantics is not None:
        for g in semantics.groups.values():
            named = set(g.joints)
            if g.chain and g.chain[1] in model.links:
                named = {j.name for j in model.chain(g.chain[0], g.chain[1]) if j.actuated}
            if named and named == set(joints):
                group = g.name
                break
    return Arm(group or "arm", joints, actuated[0].parent, actuated[-1].child)


def _snap(axis: np.ndarray) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    k = int(np.argmax(np.abs(axis)))
    principal = np.zeros(3)
    principal[k] = np.sign(axis[k])
    return principal if np.arccos(min(1.0, abs(float(axis[k])))) < SNAP else axis


def gripper_of(model: RobotModel, fingers: list[str], tcp: str | None) -> Gripper:
    """The gripper the finger joints make: axes, opening map and contact region in the TCP frame."""
    if len(fingers) not in (1, 2):
        raise ConfigError(f"a gripper has one or two driven finger joints (--fingers), found {fingers or 'none'}")
    hand = hand_link(model, fingers)
    moving = {j.name for j in model.joints.values() if j.name in fingers or (j.mimic and j.mimic.joint in fingers)}
    finger_links = sorted(
        {model.joints[j].child for j in moving}
        | {x.child for j in moving for x in _below(model, model.joints[j].child)}
    )
    kinematics = TreeKinematics(model)
    lead = model.joints[fingers[0]]
    lower, upper = lead.limits.lower, lead.limits.upper
    if not (np.isfinite(lower) and np.isfinite(upper) and upper > lower):
        raise ConfigError(f"finger joint {lead.name!r} needs finite limits, got [{lower}, {upper}]")

    def cloud(q: float, frame: np.ndarray) -> dict[str, np.ndarray]:
        """Each finger link's points in `frame` (root -> frame) with every finger joint at q."""
        poses = kinematics.link_poses(dict.fromkeys(fingers, q))
        inverse = np.linalg.inv(frame)
        out = {}
        for link in finger_links:
            pts = collision_points(model, link)
            if len(pts):
                world = pts @ poses[link][:3, :3].T + poses[link][:3, 3]
                out[link] = world @ inverse[:3, :3].T + inverse[:3, 3]
        return out

    hand_pose = kinematics.link_poses({})[hand]
    closed, opened = cloud(lower, hand_pose), cloud(upper, hand_pose)
    if not closed:
        raise ConfigError(f"the finger links {finger_links} have no collision geometry: the gripper cannot be measured")
    # the fingers open along the first moving finger's motion; its centroid moves from closed to open
    first = next(link for link in finger_links if link in closed)
    motion = opened[first].mean(axis=0) - closed[first].mean(axis=0)
    if np.linalg.norm(motion) < 1e-6:
        raise ConfigError(f"finger joint {lead.name!r}: its finger does not move between its limits")
    every = np.vstack(list(opened.values()))
    tips_mid = every.mean(axis=0)
    tcp_in_hand = None
    if tcp is None:  # no TCP link: one between the fingertips, z along the approach
        approach_h = _snap(tips_mid)  # from the hand's origin out to the fingers
        closing_h = motion - (motion @ approach_h) * approach_h
        closing_h = _snap(closing_h / np.linalg.norm(closing_h))
        tip = float(np.max(every @ approach_h))
        rotation = np.column_stack([closing_h, np.cross(approach_h, closing_h), approach_h])
        tcp_in_hand = np.eye(4)
        tcp_in_hand[:3, :3] = rotation
        tcp_in_hand[:3, 3] = approach_h * (tip - 0.02)  # 2 cm in from the tips: the pads' middle
        tcp_name = f"{hand}_tcp"
        to_tcp = tcp_in_hand
    else:
        if tcp not in model.links:
            raise ConfigError(f"--tcp: no link {tcp!r} in the cell")
        tcp_name = tcp
        to_tcp = model.rigid_transform(hand, tcp)
    frame = hand_pose @ to_tcp
    closed, opened = cloud(lower, frame), cloud(upper, frame)
    # the approach: from the hand's origin out through the TCP (through the fingers when they coincide)
    outward = to_tcp[:3, :3].T @ to_tcp[:3, 3]
    if np.linalg.norm(outward) < 1e-6:
        outward = np.vstack(list(opened.values())).mean(axis=0)
    approach = _snap(outward)
    motion_tcp = to_tcp[:3, :3].T @ motion
    closing = motion_tcp - (motion_tcp @ approach) * approach
    closing = _snap(closing / np.linalg.norm(closing))

    def gap(points: dict[str, np.ndarray]) -> float:
        along = {link: p @ closing for link, p in points.items()}
        plus = [a for a in along.values() if a.mean() > 0]
        minus = [a for a in along.values() if a.mean() <= 0]
        if not plus or not minus:
            raise ConfigError(
                f"the fingers {sorted(points)} are not on both sides of the TCP along {closing.round(3).tolist()}: "
                "give --tcp"
            )
        return float(min(a.min() for a in plus) - max(a.max() for a in minus))

    g_low, g_high = gap(closed), gap(opened)
    scale = (g_high - g_low) / (upper - lower)
    if abs(scale - round(2 * scale) / 2) < 0.005 * abs(scale):  # meshes blur a 1:1 or 2:1 map: snap it
        scale = round(2 * scale) / 2
    offset = round(float(g_low - scale * lower) * 1e4) / 1e4 + 0.0  # to 0.1 mm
    middle = 0.5 * (lower + upper)
    bend = abs(gap(cloud(middle, frame)) - (offset + scale * middle))
    if bend > 0.002:
        log.warning(
            "the opening is not linear in %s (%.1f mm off at mid travel): a linear map is written",
            lead.name,
            1000 * bend,
        )
    pads = np.vstack(list(opened.values()))
    across = np.cross(approach, closing)
    depth = float(min(np.ptp(p @ across) for p in opened.values()))
    reach = (float((pads @ approach).min()), float((pads @ approach).max()))
    speed = min(abs(scale) * model.joints[f].limits.velocity for f in fingers)
    effort = min(model.joints[f].limits.effort for f in fingers)
    scale = float(scale)
    return Gripper(
        tuple(fingers),
        tuple(finger_links),
        hand,
        tcp_name,
        tcp_in_hand,
        tuple(float(v) for v in closing),
        tuple(float(v) for v in approach),
        float(scale),
        float(offset),
        max(0.0, float(np.ceil(min(g_low, g_high) * 1e4 - 1e-6)) / 1e4),  # within what the fingers reach, to 0.1 mm
        float(np.floor(max(g_low, g_high) * 1e4 + 1e-6)) / 1e4,
        depth,
        reach,
        float(speed if np.isfinite(speed) else 0.1),
        float(effort if np.isfinite(effort) else 100.0),
    )


def home_of(model: RobotModel, arm: Arm, semantics: Semantics | None) -> tuple[list[float], str]:
    """The home configuration and where it came from: the SRDF's home / ready / default state, else zero
    (moved into the limits)."""
    if semantics is not None:
        for name in ("home", "ready", "default", *sorted(semantics.states)):
            if name in semantics.states:
                values = semantics.states[name][1]
                if all(j in values for j in arm.joints):
                    return [float(values[j]) for j in arm.joints], f"the SRDF's group_state {name!r}"
    home = []
    for j in arm.joints:
        limits = model.joints[j].limits
        home.append(float(min(max(0.0, limits.lower), limits.upper)))
    return home, "zero (within the limits)"
