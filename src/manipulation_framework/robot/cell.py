"""A robot cell composed into one URDF: fixtures, a robot mounted in the world, tools on its links."""

from __future__ import annotations

import dataclasses
import logging
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..model.errors import ConfigError, RobotModelError
from ..model.geometry import matrix_to_rpy, rpy_to_matrix, transform
from .resources import conventional_srdf, resolve_uri
from .srdf import disabled_pairs
from .urdf_model import RobotModel, parse_urdf

log = logging.getLogger(__name__)

#: primitive fixture shapes and how many dimensions each takes
_SHAPES = {"box": 3, "cylinder": 2, "sphere": 1}
#: the keys of a robot or tool part
_PART_KEYS = {"urdf", "srdf", "parent", "xyz", "rpy", "prefix"}


@dataclass(frozen=True)
class Mount:
    """Where a part is attached: a parent link and an origin (xyz, rpy) in it."""

    parent: str
    xyz: tuple[float, ...] = (0.0, 0.0, 0.0)
    rpy: tuple[float, ...] = (0.0, 0.0, 0.0)

    def matrix(self) -> np.ndarray:
        """The parent->part transform."""
        return transform(rpy_to_matrix(*self.rpy), self.xyz)


@dataclass(frozen=True)
class Fixture:
    """A fixed collision body of the cell (table, wall ...), one primitive shape."""

    name: str
    mount: Mount
    shape: str
    dimensions: tuple[float, ...]


@dataclass(frozen=True)
class Part:
    """A URDF (robot or tool) attached to the cell at `mount`, with its SRDF.

    `srdf` is a path or URI, False for none, or None for the one found next to the URDF
    (`<pkg>/srdf/<urdf stem>.srdf`) when there is one. `where` names the part in errors.
    """

    urdf: str
    mount: Mount
    srdf: str | bool | None = None
    where: str = field(default="", compare=False)
    prefix: str = ""  # put before every link, joint and material name of the part (and its SRDF's pairs)


@dataclass(frozen=True)
class PartSrdf:
    """The SRDF read for one part: its file, whether the cell named it, its disabled pairs in cell link names."""

    urdf: str
    path: Path
    explicit: bool
    disabled: frozenset[tuple[str, str]]


@dataclass
class CellConfig:
    """The parts of a cell, as read from the `cell:` section of a cell YAML file."""

    name: str
    robots: list[Part]
    world_link: str = "world"
    fixtures: list[Fixture] = field(default_factory=list)
    tools: list[Part] = field(default_factory=list)
    base_dir: Path | None = None

    @property
    def robot(self) -> Part:
        """The first robot (the only one of a one-arm cell)."""
        return self.robots[0]


def _vector(data: dict, key: str, size: int, where: str) -> tuple[float, ...]:
    value = data.get(key, [0.0] * size)
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise ConfigError(f"{where}.{key}: expected a list of {size} numbers, got {value!r}")
    try:
        return tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}.{key}: expected numbers, got {value!r}") from None


def _mount(data: dict, where: str, default_parent: str | None = None) -> Mount:
    parent = data.get("parent", default_parent)
    if not isinstance(parent, str) or not parent:
        raise ConfigError(f"{where}.parent: a parent link name is required")
    return Mount(parent, _vector(data, "xyz", 3, where), _vector(data, "rpy", 3, where))


def _part(data: Any, where: str, world: str) -> Part:
    if not isinstance(data, dict) or not isinstance(data.get("urdf"), str):
        raise ConfigError(f"{where}.urdf: a URDF path or package:// URI is required")
    unknown = set(data) - _PART_KEYS
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)} (known: {sorted(_PART_KEYS)})")
    srdf = data.get("srdf")
    if not (srdf is None or srdf is False or (isinstance(srdf, str) and srdf)):
        raise ConfigError(f"{where}.srdf: expected an SRDF path, package:// or file:// URI, or false; got {srdf!r}")
    prefix = data.get("prefix", "")
    if not isinstance(prefix, str) or (prefix and not all(c.isalnum() or c == "_" for c in prefix)):
        raise ConfigError(f"{where}.prefix: letters, digits and underscores (such as left_), got {prefix!r}")
    return Part(data["urdf"], _mount(data, where, world), srdf, where, prefix)


def _fixture(data: Any, where: str, world: str) -> Fixture:
    if not isinstance(data, dict) or not isinstance(data.get("name"), str):
        raise ConfigError(f"{where}.name: a fixture needs a name")
    shapes = [s for s in _SHAPES if s in data]
    if len(shapes) != 1:
        raise ConfigError(f"{where}: give exactly one of {sorted(_SHAPES)}")
    shape = shapes[0]
    size = _SHAPES[shape]
    dims = data[shape] if isinstance(data[shape], list) else [data[shape]]
    dims = _vector({shape: dims}, shape, size, where)
    if any(d <= 0 for d in dims):
        raise ConfigError(f"{where}.{shape}: dimensions must be positive, got {list(dims)}")
    return Fixture(data["name"], _mount(data, where, world), shape, dims)


def parse_cell(data: Any, base_dir: Path | None = None, where: str = "cell") -> CellConfig:
    """A CellConfig from the `cell:` mapping; raises ConfigError naming the key."""
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping")
    world = data.get("world_link", "world")
    if ("robot" in data) == ("robots" in data):
        raise ConfigError(
            f"{where}: give robot (one robot) or robots (a list, each with its prefix), not both or neither"
        )
    if "robot" in data:
        robots = [_part(data["robot"], f"{where}.robot", world)]
    else:
        if not isinstance(data["robots"], list) or not data["robots"]:
            raise ConfigError(f"{where}.robots: a list of robots ({{urdf, prefix, parent, xyz, rpy, srdf}})")
        robots = [_part(r, f"{where}.robots[{i}]", world) for i, r in enumerate(data["robots"])]
        prefixes = [r.prefix for r in robots]
        for i, r in enumerate(robots):
            if len(robots) > 1 and (not r.prefix or prefixes.count(r.prefix) > 1):
                shown = "no prefix" if not r.prefix else f"prefix {r.prefix!r}, as another robot has"
                raise ConfigError(
                    f"{where}.robots[{i}].prefix: {len(robots)} robots need a prefix each, different (such as "
                    f"left_ and right_); this one has {shown}"
                )
    fixtures = [_fixture(f, f"{where}.fixtures[{i}]", world) for i, f in enumerate(data.get("fixtures") or [])]
    tools = [_part(t, f"{where}.tools[{i}]", world) for i, t in enumerate(data.get("tools") or [])]
    return CellConfig(str(data.get("name", "cell")), robots, world, fixtures, tools, base_dir)


def _origin_element(matrix: np.ndarray) -> ET.Element:
    rpy = matrix_to_rpy(matrix[:3, :3])
    return ET.Element("origin", xyz=" ".join(repr(float(v)) for v in matrix[:3, 3]), rpy=" ".join(repr(v) for v in rpy))


def _fixed_joint(name: str, parent: str, child: str, matrix: np.ndarray) -> ET.Element:
    joint = ET.Element("joint", name=name, type="fixed")
    joint.append(_origin_element(matrix))
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    return joint


def _fixture_link(fixture: Fixture) -> ET.Element:
    link = ET.Element("link", name=fixture.name)
    for tag in ("visual", "collision"):
        body = ET.SubElement(link, tag)
        geometry = ET.SubElement(body, "geometry")
        if fixture.shape == "box":
            ET.SubElement(geometry, "box", size=" ".join(map(repr, fixture.dimensions)))
        elif fixture.shape == "cylinder":
            ET.SubElement(geometry, "cylinder", radius=repr(fixture.dimensions[0]), length=repr(fixture.dimensions[1]))
        else:
            ET.SubElement(geometry, "sphere", radius=repr(fixture.dimensions[0]))
        if tag == "visual":  # a neutral colour (RViz draws links without a material red)
            material = ET.SubElement(body, "material", name="fixture_grey")
            ET.SubElement(material, "color", rgba="0.55 0.55 0.58 1")
    return link


def _read_part(part: Part, base_dir: Path | None) -> tuple[ET.Element, Path]:
    path = resolve_uri(part.urdf, base_dir)
    try:
        root = ET.fromstring(path.read_text())
    except OSError as exc:
        raise RobotModelError(f"cannot read URDF {part.urdf!r} ({path}): {exc.strerror}") from None
    except ET.ParseError as exc:
        raise RobotModelError(f"{path}: malformed URDF XML: {exc}") from None
    return root, path


def _absolute_meshes(root: ET.Element, base_dir: Path) -> None:
    """Relative and package:// mesh paths become absolute file:// URIs, which survive composition and
    load in RViz even when the package is not on ROS_PACKAGE_PATH (example-robot-data from PyPI)."""
    for mesh in root.iter("mesh"):
        uri = mesh.get("filename", "")
        if uri and (uri.startswith("package://") or ("://" not in uri and not uri.startswith("/"))):
            mesh.set("filename", Path(os.path.abspath(resolve_uri(uri, base_dir))).as_uri())


def _prefixed(root: ET.Element, prefix: str, world: str) -> None:
    """Every link, joint and material name of a part, and every reference to one, with `prefix` (its
    own world link stays the cell's)."""
    if not prefix:
        return
    name = lambda value: value if value == world else prefix + value  # noqa: E731
    for elem in root.iter():
        if elem.tag in ("link", "joint") and elem.get("name") and elem in list(root):
            elem.set("name", name(elem.get("name")))
        elif elem.tag in ("parent", "child") and elem.get("link"):
            elem.set("link", name(elem.get("link")))
        elif elem.tag == "mimic" and elem.get("joint"):
            elem.set("joint", prefix + elem.get("joint"))
        elif elem.tag == "material" and elem.get("name"):
            elem.set("name", prefix + elem.get("name"))


def _merge(cell: ET.Element, names: set[str], part: ET.Element, mount: Mount, world: str, source: str) -> str:
    """Appends the part's links and joints to `cell`; returns the part's root link."""
    links = [e for e in part if e.tag == "link"]
    joints = [e for e in part if e.tag == "joint"]
    children = {j.find("child").get("link") for j in joints if j.find("child") is not None}
    roots = [link.get("name") for link in links if link.get("name") not in children]
    if len(roots) != 1:
        raise RobotModelError(f"{source}: expected one root link, found {roots}")
    root = roots[0]
    if root == world:
        # The part brings its own world link: its joints from it are re-rooted at the mount.
        for joint in joints:
            if joint.find("parent").get("link") == world:
                joint.find("parent").set("link", mount.parent)
                origin = joint.find("origin")
                xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
                rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
                combined = mount.matrix() @ transform(rpy_to_matrix(*rpy), xyz)
                if origin is not None:
                    joint.remove(origin)
                joint.insert(0, _origin_element(combined))
        links = [link for link in links if link.get("name") != world]
    for elem in links + joints:
        key = (elem.tag, elem.get("name"))
        if key in names:
            raise RobotModelError(f"{source}: {elem.tag} {elem.get('name')!r} already exists in the cell")
        names.add(key)
    for elem in part:
        if elem.tag in ("material",) or elem in links or elem in joints:
            cell.append(elem)
    if root != world:
        name = f"{mount.parent}_to_{root}"
        names.add(("joint", name))
        cell.append(_fixed_joint(name, mount.parent, root, mount.matrix()))
    return root


def _compose(config: CellConfig) -> tuple[str, list[tuple[Part, Path, str]]]:
    """The cell's URDF text, and each part with its URDF file and root link."""
    cell = ET.Element("robot", name=config.name)
    ET.SubElement(cell, "link", name=config.world_link)
    names: set[tuple[str, str]] = {("link", config.world_link)}
    for fixture in config.fixtures:
        names |= {("link", fixture.name), ("joint", f"{fixture.name}_joint")}
        cell.append(_fixture_link(fixture))
        cell.append(_fixed_joint(f"{fixture.name}_joint", fixture.mount.parent, fixture.name, fixture.mount.matrix()))
    parts = []
    for part in [*config.robots, *config.tools]:
        root, path = _read_part(part, config.base_dir)
        _absolute_meshes(root, path.parent)
        _prefixed(root, part.prefix, config.world_link)
        parts.append((part, path, _merge(cell, names, root, part.mount, config.world_link, str(path))))
    ET.indent(cell)
    return ET.tostring(cell, encoding="unicode"), parts


def compose_cell(config: CellConfig) -> str:
    """The URDF text of the whole cell."""
    return _compose(config)[0]


def _srdf_file(part: Part, urdf_path: Path, base_dir: Path | None) -> tuple[Path, str] | None:
    """The part's SRDF file and the key errors about it name; None when it has none."""
    if part.srdf is False:
        log.info("%s: no SRDF (srdf: false)", part.where or part.urdf)
        return None
    if part.srdf is None:
        path = conventional_srdf(urdf_path)
        if not path.is_file():
            log.info("%s: no SRDF for %s (none at %s; set srdf: to give one)", part.where or part.urdf, part.urdf, path)
            return None
        log.info("%s: SRDF %s found next to the URDF (srdf: false to ignore it)", part.where or part.urdf, path)
        return path, f"{part.where} (SRDF found next to the URDF; srdf: false ignores it): {path}"
    try:
        path = resolve_uri(part.srdf, base_dir)
    except RobotModelError as exc:
        raise ConfigError(f"{part.where}.srdf: {exc}") from None
    return path, f"{part.where}.srdf: {part.srdf!r} ({path})"


def _read_srdf(part: Part, urdf_path: Path, root: str, config: CellConfig) -> PartSrdf | None:
    """The part's SRDF and its disabled pairs, a re-rooted `world` renamed to the mount's parent."""
    found = _srdf_file(part, urdf_path, config.base_dir)
    if found is None:
        return None
    path, key = found
    # compose_cell drops a part's own world link and hangs its children on the mount's parent
    renamed = {config.world_link: part.mount.parent} if root == config.world_link else {}
    name = lambda link: renamed.get(link, link if link == config.world_link else part.prefix + link)  # noqa: E731
    pairs = {(name(a), name(b)) for a, b in disabled_pairs(path, key)}
    return PartSrdf(part.urdf, path, part.srdf is not None, frozenset(pairs))


@dataclass(frozen=True)
class ComposedCell:
    """A composed cell: its configuration, robot model, URDF text and the SRDFs of its parts."""

    config: CellConfig
    model: RobotModel
    urdf: str
    srdfs: tuple[PartSrdf, ...] = ()


def load_cell(config: CellConfig) -> ComposedCell:
    """The composed cell with its parts' SRDFs; SRDF pairs naming links the cell lacks are dropped, warned."""
    xml, parts = _compose(config)
    model = parse_urdf(xml, config.base_dir, source=f"cell {config.name!r}")
    srdfs = []
    for part, urdf_path, root in parts:
        srdf = _read_srdf(part, urdf_path, root, config)
        if srdf is None:
            continue
        absent = sorted(p for p in srdf.disabled if p[0] not in model.links or p[1] not in model.links)
        if absent:
            log.warning(
                "SRDF %s: %d disabled pair(s) name links the cell %r does not have, ignored: %s",
                srdf.path,
                len(absent),
                config.name,
                ", ".join(f"{a}-{b}" for a, b in absent),
            )
            srdf = dataclasses.replace(srdf, disabled=srdf.disabled - set(absent))
        srdfs.append(srdf)
    return ComposedCell(config, model, xml, tuple(srdfs))
