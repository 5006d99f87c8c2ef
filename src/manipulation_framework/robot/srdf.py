"""SRDF files: the link pairs they disable collision checking for (`<disable_collisions>`), and their
groups, named states and end effectors (what `make_cell` reads of a robot's semantics)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from ..model.errors import ConfigError


def _root(path: str | Path, where: str) -> ET.Element:
    """An SRDF's XML root; ConfigError naming `where` when it cannot be read or parsed."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ConfigError(f"{where}: cannot read the SRDF: {exc.strerror}") from None
    return _parsed(text, where)


def _parsed(text: str, where: str) -> ET.Element:
    try:
        return ET.fromstring(text)
    except ET.ParseError as exc:
        raise ConfigError(f"{where}: malformed SRDF XML: {exc}") from None


def disabled_pairs(path: str | Path, where: str = "") -> set[tuple[str, str]]:
    """The (link1, link2) pairs of an SRDF's `<disable_collisions>` elements; ConfigError names
    `where` (default: the file) and what is wrong."""
    where = where or str(path)
    root = _root(path, where)
    pairs = set()
    for i, element in enumerate(root.iter("disable_collisions")):
        a, b = element.get("link1"), element.get("link2")
        if not a or not b:
            raise ConfigError(f"{where}: disable_collisions #{i}: link1 and link2 are required")
        pairs.add((a, b))
    return pairs


@dataclass(frozen=True)
class SrdfGroup:
    """A planning group of an SRDF: its joints, its chain (base, tip) and the groups it includes."""

    name: str
    joints: tuple[str, ...] = ()
    chain: tuple[str, str] | None = None
    subgroups: tuple[str, ...] = ()


@dataclass(frozen=True)
class Semantics:
    """What an SRDF says of a robot beyond collisions: its groups, named states and end effectors."""

    groups: dict[str, SrdfGroup] = field(default_factory=dict)
    states: dict[str, tuple[str, dict[str, float]]] = field(default_factory=dict)  # name -> (group, values)
    end_effectors: dict[str, tuple[str, str]] = field(default_factory=dict)  # name -> (parent_link, group)
    #: name -> (type, parent_frame, child_link): how the robot's root is placed in the world
    virtual_joints: dict[str, tuple[str, str, str]] = field(default_factory=dict)
    passive_joints: tuple[str, ...] = ()


def semantics(path: str | Path) -> Semantics:
    """The groups, group states and end effectors of an SRDF; ConfigError names what is wrong."""
    return semantics_of(_root(path, str(path)), str(path))


def semantics_of_text(text: str, where: str) -> Semantics:
    """`semantics` of an SRDF's text (robot_description_semantic); ConfigError naming `where`."""
    return semantics_of(_parsed(text, where), where)


def semantics_of(root: ET.Element, path: str) -> Semantics:
    """The semantics of a parsed SRDF (`path` names it in errors)."""
    groups = {}
    for g in root.findall("group"):
        chain = g.find("chain")
        groups[g.get("name", "")] = SrdfGroup(
            g.get("name", ""),
            tuple(j.get("name", "") for j in g.findall("joint")),
            (chain.get("base_link", ""), chain.get("tip_link", "")) if chain is not None else None,
            tuple(s.get("name", "") for s in g.findall("group")),
        )
    states = {}
    for s in root.findall("group_state"):
        try:
            values = {j.get("name", ""): float(j.get("value", "nan")) for j in s.findall("joint")}
        except ValueError as exc:
            raise ConfigError(f"{path}: group_state {s.get('name')!r}: {exc}") from None
        states[s.get("name", "")] = (s.get("group", ""), values)
    effectors = {
        e.get("name", ""): (e.get("parent_link", ""), e.get("group", "")) for e in root.findall("end_effector")
    }
    virtual = {
        v.get("name", ""): (v.get("type", ""), v.get("parent_frame", ""), v.get("child_link", ""))
        for v in root.findall("virtual_joint")
    }
    passive = tuple(p.get("name", "") for p in root.findall("passive_joint"))
    return Semantics(groups, states, effectors, virtual, passive)
