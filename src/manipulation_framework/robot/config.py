"""Loading a cell YAML file: the composed robot model and its move groups."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..model.errors import ConfigError, ManipulationError, UnknownGroupError
from ..model.names import check_name, shown
from ..model.yaml_file import load_yaml
from .cell import CellConfig, PartSrdf, load_cell, parse_cell
from .move_group import MoveGroup, MoveGroupConfig
from .urdf_model import RobotModel

_GROUP_KEYS = {f.name for f in dataclasses.fields(MoveGroupConfig)} - {"name"}
#: the keys a group of groups takes (its IK is its members')
_JOINED_KEYS = {"groups", "base_link", "preferred_configuration", "joint_weights", "planning_time"}


@dataclass
class Robot:
    """A composed cell: its model, its URDF text, its move groups by name, the SRDFs of its parts."""

    model: RobotModel
    urdf: str
    groups: dict[str, MoveGroup]
    cell: CellConfig | None = None
    srdfs: tuple[PartSrdf, ...] = ()

    @property
    def disabled_collisions(self) -> frozenset[tuple[str, str]]:
        """Every link pair the SRDFs of the cell's parts disable (for `default_allowed(srdf=...)`)."""
        return frozenset(p for srdf in self.srdfs for p in srdf.disabled)

    def group(self, name: str) -> MoveGroup:
        """The move group called `name`; raises UnknownGroupError listing the configured ones."""
        try:
            return self.groups[name]
        except (KeyError, TypeError):
            check_name(name, "group name")
            raise UnknownGroupError(f"unknown move group {shown(name)} (configured: {sorted(self.groups)})") from None


def parse_group(name: str, data: Any, where: str) -> MoveGroupConfig:
    """A MoveGroupConfig from its YAML mapping; unknown or missing keys are errors."""
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping")
    unknown = set(data) - _GROUP_KEYS
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)} (known: {sorted(_GROUP_KEYS)})")
    values = dict(data)
    if "groups" in data:
        members = data["groups"]
        if not isinstance(members, list) or len(members) < 2 or not all(isinstance(g, str) and g for g in members):
            raise ConfigError(f"{where}.groups: a list of at least two group names, got {members!r}")
        if len(set(members)) < len(members):
            raise ConfigError(f"{where}.groups: a group is listed twice in {members}")
        extra = set(data) - _JOINED_KEYS
        if extra:
            raise ConfigError(
                f"{where}: {sorted(extra)} do not apply to a group of groups (it takes {sorted(_JOINED_KEYS)}; "
                "its end links and IK are its members')"
            )
        values["groups"] = tuple(members)
    else:
        for key in ("base_link", "tip_link"):
            if not isinstance(data.get(key), str) or not data[key]:
                raise ConfigError(f"{where}.{key}: a link name is required")
    for key in ("preferred_configuration", "joint_weights"):
        if values.get(key) is not None:
            values[key] = tuple(values[key])
    return MoveGroupConfig(name=name, **values)


def build_robot(data: dict, base_dir: Path | None, source: str) -> Robot:
    """A Robot from a parsed cell document (`cell:` and `move_groups:` sections)."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level")
    cell = load_cell(parse_cell(data.get("cell"), base_dir, where=f"{source}: cell"))
    model = cell.model
    groups_data = data.get("move_groups")
    if not isinstance(groups_data, dict) or not groups_data:
        raise ConfigError(f"{source}: move_groups: at least one move group is required")
    configs = {name: parse_group(name, group, f"{source}: move_groups.{name}") for name, group in groups_data.items()}
    groups = {}
    for name, config in sorted(configs.items(), key=lambda item: bool(item[1].groups)):  # groups of groups last
        where = f"{source}: move_groups.{name}"
        try:
            groups[name] = MoveGroup(model, config, _members(config, groups, where))
        except ConfigError:
            raise
        except ManipulationError as exc:
            raise ConfigError(f"{where}: {exc}") from exc
    groups = {name: groups[name] for name in configs}  # in the file's order
    return Robot(model, cell.urdf, groups, cell.config, cell.srdfs)


def _members(config: MoveGroupConfig, groups: dict[str, MoveGroup], where: str) -> tuple[MoveGroup, ...]:
    """The groups a group of groups is made of (each a group of its own, not of groups)."""
    out = []
    for name in config.groups:
        group = groups.get(name)
        if group is None:
            known = sorted(g for g, x in groups.items() if not x.members)
            raise ConfigError(f"{where}.groups: {name!r} is not a move group of one chain (those: {known})")
        out.append(group)
    return tuple(out)


def load_robot(path: str | Path) -> Robot:
    """A Robot from a cell YAML file; errors name the file, the line and column, and the key."""
    path = Path(path)
    document = load_yaml(path, "cell file")
    return document.parse(lambda: build_robot(document.data, path.parent, str(path)), prefix=f"{path}: ")
