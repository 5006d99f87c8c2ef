"""Robot model parsed from URDF: links, joints, limits and per-link collision geometry."""

from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model.errors import ChainError, RobotModelError, UnknownLinkError
from ..model.geometry import rpy_to_matrix, transform
from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere
from .resources import resolve_uri

log = logging.getLogger(__name__)

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
ACTUATED = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class Collision:
    """One collision shape of a link, at `origin` in the link frame."""

    geometry: Geometry
    origin: np.ndarray = field(default_factory=lambda: np.eye(4))


@dataclass(frozen=True)
class Link:
    """A rigid body of the robot with its collision shapes."""

    name: str
    collisions: tuple[Collision, ...] = ()


@dataclass(frozen=True)
class JointLimits:
    """Position, velocity, effort and acceleration limits of a joint (infinite when not given). URDF has no
    acceleration: `<limit acceleration=...>` carries MoveIt's joint_limits.yaml value (moveit_config.py)."""

    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf
    effort: float = math.inf
    acceleration: float = math.inf


@dataclass(frozen=True)
class Mimic:
    """This joint follows `joint` as multiplier * q + offset."""

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class Joint:
    """A joint between two links, with its origin in the parent frame and its unit axis."""

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray = field(default_factory=lambda: np.eye(4))
    axis: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    limits: JointLimits = JointLimits()
    mimic: Mimic | None = None

    @property
    def actuated(self) -> bool:
        """True for a revolute, continuous or prismatic joint that mimics no other joint."""
        return self.type in ACTUATED and self.mimic is None


@dataclass
class RobotModel:
    """The links and joints of a robot, indexed by name, with the tree they form."""

    name: str
    links: dict[str, Link]
    joints: dict[str, Joint]
    root: str
    source: str = ""
    _parent_joint: dict[str, Joint] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self._parent_joint = {j.child: j for j in self.joints.values()}

    def link(self, name: str) -> Link:
        """The link called `name`; raises UnknownLinkError naming close matches."""
        try:
            return self.links[name]
        except KeyError:
            raise UnknownLinkError(
                f"link {name!r} is not in robot {self.name!r} (links: {sorted(self.links)})"
            ) from None

    def parent_joint(self, link: str) -> Joint | None:
        """The joint whose child is `link`, None for the root."""
        self.link(link)
        return self._parent_joint.get(link)

    def chain(self, base: str, tip: str) -> list[Joint]:
        """The joints from `base` down to `tip`; raises ChainError if tip does not descend from base."""
        self.link(base)
        self.link(tip)
        joints: list[Joint] = []
        current = tip
        while current != base:
            joint = self._parent_joint.get(current)
            if joint is None:
                raise ChainError(f"{base!r} -> {tip!r} is not a chain: {tip!r} does not descend from {base!r}")
            joints.append(joint)
            current = joint.parent
        return joints[::-1]

    def fixed_transform(self, base: str, tip: str) -> np.ndarray:
        """The constant transform base->tip when only fixed joints separate them."""
        out = np.eye(4)
        for joint in self.chain(base, tip):
            if joint.type != "fixed":
                raise ChainError(f"{base!r} -> {tip!r} is not rigid: joint {joint.name!r} is {joint.type}")
            out = out @ joint.origin
        return out

    def rigid_transform(self, frame_a: str, frame_b: str) -> np.ndarray:
        """The constant a->b transform when only fixed joints lie on the tree path between them."""
        ancestors_a = self._ancestors(frame_a)
        common = next(link for link in self._ancestors(frame_b) if link in ancestors_a)
        try:
            return np.linalg.inv(self.fixed_transform(common, frame_a)) @ self.fixed_transform(common, frame_b)
        except ChainError:
            raise ChainError(
                f"{frame_a!r} and {frame_b!r} are not rigidly connected (a joint between them moves)"
            ) from None

    def common_ancestor(self, links: list[str]) -> str:
        """The lowest link above (or one of) all `links`."""
        paths = [self._ancestors(link) for link in links]
        return next(link for link in paths[0] if all(link in path for path in paths[1:]))

    def _ancestors(self, link: str) -> list[str]:
        self.link(link)
        out = [link]
        while (joint := self._parent_joint.get(out[-1])) is not None:
            out.append(joint.parent)
        return out


def _floats(text: str | None, count: int, default: tuple[float, ...], where: str) -> tuple[float, ...]:
    if text is None:
        return default
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        raise RobotModelError(f"{where}: {text!r} is not a list of numbers") from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise RobotModelError(f"{where}: expected {count} finite numbers, got {text!r}")
    return values


def _origin(elem: ET.Element | None, where: str) -> np.ndarray:
    if elem is None:
        return np.eye(4)
    xyz = _floats(elem.get("xyz"), 3, (0.0, 0.0, 0.0), f"{where} origin xyz")
    rpy = _floats(elem.get("rpy"), 3, (0.0, 0.0, 0.0), f"{where} origin rpy")
    return transform(rpy_to_matrix(*rpy), xyz)


def _number(elem: ET.Element, key: str, default: float, where: str) -> float:
    return _floats(elem.get(key), 1, (default,), f"{where} {key}")[0]


def _geometry(elem: ET.Element | None, where: str, base_dir: Path | None, check_files: bool, packages) -> Geometry:
    if elem is None or len(elem) == 0:
        raise RobotModelError(f"{where}: <geometry> is missing or empty")
    shape = elem[0]
    if shape.tag == "box":
        return Box(_floats(shape.get("size"), 3, (), f"{where} box size"))
    if shape.tag == "cylinder":
        return Cylinder(_number(shape, "radius", math.nan, where), _number(shape, "length", math.nan, where))
    if shape.tag == "sphere":
        return Sphere(_number(shape, "radius", math.nan, where))
    if shape.tag == "mesh":
        uri = shape.get("filename")
        if not uri:
            raise RobotModelError(f"{where}: <mesh> has no filename")
        path = resolve_uri(uri, base_dir, packages)
        if check_files and not path.is_file():
            raise RobotModelError(f"{where}: mesh {uri!r} resolves to {path}, which does not exist")
        return Mesh(str(path), _floats(shape.get("scale"), 3, (1.0, 1.0, 1.0), f"{where} mesh scale"))
    raise RobotModelError(f"{where}: unknown geometry <{shape.tag}>")


def _link(elem: ET.Element, base_dir: Path | None, check_files: bool, packages) -> Link:
    name = elem.get("name")
    if not name:
        raise RobotModelError("a <link> has no name")
    collisions = []
    for i, col in enumerate(elem.findall("collision")):
        where = f"link {name!r} collision {i}"
        geometry = _geometry(col.find("geometry"), where, base_dir, check_files, packages)
        collisions.append(Collision(geometry, _origin(col.find("origin"), where)))
    return Link(name, tuple(collisions))


def _joint(elem: ET.Element) -> Joint:
    name = elem.get("name")
    if not name:
        raise RobotModelError("a <joint> has no name")
    where = f"joint {name!r}"
    jtype = elem.get("type")
    if jtype not in JOINT_TYPES:
        raise RobotModelError(f"{where}: unknown type {jtype!r} (expected one of {JOINT_TYPES})")
    parent, child = elem.find("parent"), elem.find("child")
    if parent is None or child is None or not parent.get("link") or not child.get("link"):
        raise RobotModelError(f"{where}: needs <parent link=...> and <child link=...>")
    axis_elem = elem.find("axis")
    axis_text = axis_elem.get("xyz") if axis_elem is not None else None
    axis = np.array(_floats(axis_text, 3, (1.0, 0.0, 0.0), f"{where} axis"))
    norm = float(np.linalg.norm(axis))
    if jtype in ACTUATED and norm < 1e-12:
        raise RobotModelError(f"{where}: axis is zero")
    limits = JointLimits()
    lim = elem.find("limit")
    if jtype in ("revolute", "prismatic"):
        if lim is None:
            raise RobotModelError(f"{where}: a {jtype} joint needs <limit lower upper velocity effort>")
        limits = JointLimits(
            _number(lim, "lower", 0.0, where),
            _number(lim, "upper", 0.0, where),
            _number(lim, "velocity", math.inf, where),
            _number(lim, "effort", math.inf, where),
            _number(lim, "acceleration", math.inf, where),
        )
        if limits.lower > limits.upper:
            raise RobotModelError(f"{where}: lower limit {limits.lower} > upper limit {limits.upper}")
    elif jtype == "continuous" and lim is not None:
        limits = JointLimits(
            velocity=_number(lim, "velocity", math.inf, where),
            effort=_number(lim, "effort", math.inf, where),
            acceleration=_number(lim, "acceleration", math.inf, where),
        )
    mimic = None
    mim = elem.find("mimic")
    if mim is not None:
        mimic = Mimic(mim.get("joint", ""), _number(mim, "multiplier", 1.0, where), _number(mim, "offset", 0.0, where))
    return Joint(
        name,
        jtype,
        parent.get("link"),
        child.get("link"),
        _origin(elem.find("origin"), where),
        axis / max(norm, 1e-300),
        limits,
        mimic,
    )


def parse_urdf(
    xml: str,
    base_dir: Path | None = None,
    check_files: bool = True,
    source: str = "<string>",
    packages: dict[str, str] | None = None,
) -> RobotModel:
    """A RobotModel from URDF text; raises RobotModelError naming what is wrong.

    Relative mesh paths resolve against `base_dir`; `packages` maps package names to folders
    for package:// URIs that ROS_PACKAGE_PATH does not know.
    """
    if not xml or not xml.strip():
        raise RobotModelError(f"{source}: the robot description is empty")
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        raise RobotModelError(f"{source}: malformed URDF XML: {exc}") from None
    if root.tag != "robot":
        raise RobotModelError(f"{source}: root element is <{root.tag}>, expected <robot>")
    links: dict[str, Link] = {}
    for elem in root.findall("link"):
        link = _link(elem, base_dir, check_files, packages)
        if link.name in links:
            raise RobotModelError(f"{source}: link {link.name!r} is defined twice")
        links[link.name] = link
    joints: dict[str, Joint] = {}
    children: set[str] = set()
    for elem in root.findall("joint"):
        joint = _joint(elem)
        if joint.name in joints:
            raise RobotModelError(f"{source}: joint {joint.name!r} is defined twice")
        for end in (joint.parent, joint.child):
            if end not in links:
                raise RobotModelError(f"{source}: joint {joint.name!r} names unknown link {end!r}")
        if joint.child in children:
            raise RobotModelError(f"{source}: link {joint.child!r} has two parent joints")
        children.add(joint.child)
        joints[joint.name] = joint
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise RobotModelError(f"{source}: a URDF needs exactly one root link, found {roots or 'none (a loop)'}")
    for joint in joints.values():
        if joint.mimic is not None and joint.mimic.joint not in joints:
            raise RobotModelError(f"{source}: joint {joint.name!r} mimics unknown joint {joint.mimic.joint!r}")
    model = RobotModel(root.get("name", "robot"), links, joints, roots[0], source)
    log.debug("loaded robot %s: %d links, %d joints", model.name, len(links), len(joints))
    return model


def load_urdf(uri: str, check_files: bool = True, packages: dict[str, str] | None = None) -> RobotModel:
    """A RobotModel from a URDF file path or package:// / file:// URI."""
    path = resolve_uri(uri, packages=packages)
    try:
        xml = path.read_text()
    except OSError as exc:
        raise RobotModelError(f"cannot read URDF {uri!r} ({path}): {exc.strerror}") from None
    return parse_urdf(xml, path.parent, check_files, source=str(path), packages=packages)
