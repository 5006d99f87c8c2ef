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
    for key in ("base_link", "tip_link"):
        if not isinstance(data.get(key), str) or not data[key]:
            raise ConfigError(f"{where}.{key}: a link name is required")
    values = dict(data)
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
    groups = {}
    for name, group in groups_data.items():
        where = f"{source}: move_groups.{name}"
        try:
            groups[name] = MoveGroup(model, parse_group(name, group, where))
        except ConfigError:
            raise
        except ManipulationError as exc:
            raise ConfigError(f"{where}: {exc}") from exc
    return Robot(model, cell.urdf, groups, cell.config, cell.srdfs)


def load_robot(path: str | Path) -> Robot:
    """A Robot from a cell YAML file; errors name the file, the line and column, and the key."""
    path = Path(path)
    document = load_yaml(path, "cell file")
    return document.parse(lambda: build_robot(document.data, path.parent, str(path)), prefix=f"{path}: ")
