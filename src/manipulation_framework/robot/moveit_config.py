"""A MoveIt config package (the Setup Assistant's layout and formats) as our cell: the URDF and SRDF of
`robot_description` and `robot_description_semantic`, kinematics.yaml, joint_limits.yaml,
ompl_planning.yaml and the controllers file, as the parameter server holds them after the package's
planning_context.launch. What they hold that we do not use is named in `ignored` (logged once).

- SRDF groups as chains or joint lists become move groups (a group of groups: its subgroups); groups with
  no chain of two actuated joints (a hand's) are named in `ignored`; group states are named targets and
  the first of home / ready / default (else the first) is the group's preferred configuration; the
  virtual joint places the robot in its parent frame; disabled collisions are the ACM's.
- kinematics.yaml: `kinematics_solver_timeout` per group; our solver is chosen per group (`auto`).
- joint_limits.yaml: velocity and acceleration limits over the URDF's; the default scaling factors.
- ompl_planning.yaml: planner configurations by name (a request may name them); the certified edges
  need no `longest_valid_segment_fraction`, and no planner here projects (`projection_evaluator`).
- controllers: FollowJointTrajectory controllers execute the groups whose joints they drive;
  GripperCommand controllers are kept for the grippers.
"""

from __future__ import annotations

import hashlib
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..model.errors import ConfigError
from .srdf import Semantics, SrdfGroup, semantics_of_text
from .urdf_model import RobotModel, parse_urdf

#: the group state that becomes a group's preferred configuration (and the simulation's start)
HOME_STATES = ("home", "ready", "default")
#: kinematics.yaml keys per group we read (the others are read past, named)
KINEMATICS_USED = {"kinematics_solver_timeout"}
CONTROLLER_TYPES = ("FollowJointTrajectory", "GripperCommand")


@dataclass(frozen=True)
class MoveItConfig:
    """The parameters a MoveIt config package puts on the parameter server."""

    urdf: str  # robot_description
    srdf: str  # robot_description_semantic
    kinematics: Mapping[str, Any] = field(default_factory=dict)  # robot_description_kinematics
    planning: Mapping[str, Any] = field(default_factory=dict)  # robot_description_planning (joint_limits.yaml)
    ompl: Mapping[str, Any] = field(default_factory=dict)  # move_group's namespace: planner_configs, groups
    controllers: list = field(default_factory=list)  # controller_list
    source: str = "the MoveIt config"


@dataclass(frozen=True)
class DeclaredController:
    """A controller of the controllers file: its action (`<name>/<action_ns>`), type and joints."""

    name: str
    action_ns: str
    type: str
    joints: tuple[str, ...]
    default: bool = False

    @property
    def action(self) -> str:
        return f"{self.name}/{self.action_ns}".strip("/")


@dataclass
class LoadedConfig:
    """Our configuration of a MoveIt config: the cell document (build_robot's), the planning parameters,
    the planner configurations by name ((planner type, settings)), named targets by group, controllers,
    the start of the simulation, and what was read past."""

    cell: dict
    planning: dict
    planner_configs: dict[str, tuple[str, dict]]
    named_targets: dict[str, dict[str, list[float]]]
    controllers: dict[str, DeclaredController]
    initial_positions: dict[str, float]
    ignored: list[str]


def load_moveit_config(config: MoveItConfig, folder: Path) -> LoadedConfig:
    """Our configuration of `config`, its URDF and SRDF written into `folder` (on this host); ConfigError
    naming what is wrong."""
    semantics = semantics_of_text(config.srdf, f"{config.source}: robot_description_semantic")
    limits = _joint_limits(config.planning, config.source)
    urdf = _with_limits(config.urdf, limits, config.source)
    model = parse_urdf(urdf, None, source=f"{config.source}: robot_description")
    ignored: list[str] = []
    world = _placement(semantics, model, ignored)
    files = _written(folder, urdf, config.srdf)
    groups, targets = _groups(semantics, model, config, ignored)
    if not groups:
        raise ConfigError(
            f"{config.source}: robot_description_semantic has no group with a chain of two actuated joints "
            f"(groups: {sorted(semantics.groups)})"
        )
    planning = {}
    for key in ("default_velocity_scaling_factor", "default_acceleration_scaling_factor"):
        if key in config.planning:
            value = float(config.planning[key])
            if not 0.0 < value <= 1.0:
                raise ConfigError(
                    f"{config.source}: robot_description_planning/{key} must be within (0, 1], got {value}"
                )
            planning[key.replace("default_", "max_")] = value
    read = {"joint_limits", "default_velocity_scaling_factor", "default_acceleration_scaling_factor"}
    ignored.extend(f"robot_description_planning/{key}" for key in sorted(set(config.planning) - read))
    cell = {
        "cell": {
            "name": model.name,
            "world_link": world,
            "robot": {"urdf": str(files[0]), "srdf": str(files[1]), "parent": world},
        },
        "move_groups": groups,
    }
    return LoadedConfig(
        cell,
        planning,
        _planner_configs(config.ompl, groups, ignored, config.source),
        targets,
        _controllers(config.controllers, config.source),
        _initial_positions(model, semantics),
        ignored,
    )


def _placement(semantics: Semantics, model: RobotModel, ignored: list[str]) -> str:
    """The cell's world link: the virtual joint's parent frame when there is one (a fixed one: a floating
    or planar base does not move here), else the URDF's root."""
    fixed = [(name, v) for name, v in semantics.virtual_joints.items() if v[0] == "fixed"]
    for name, (kind, _, _) in semantics.virtual_joints.items():
        if kind != "fixed":
            ignored.append(f"virtual_joint {name} (type {kind}: the base is taken as fixed)")
    if fixed:
        _, (_, parent, child) = fixed[0]
        if child != model.root and parent != model.root:
            raise ConfigError(
                f"virtual_joint {fixed[0][0]}: child_link {child!r} is not the URDF's root {model.root!r}"
            )
        return parent or "world"
    return model.root


def _written(folder: Path, urdf: str, srdf: str) -> tuple[Path, Path]:
    """The URDF and SRDF as files named by their content (a second start finds them)."""
    folder.mkdir(parents=True, exist_ok=True)
    key = hashlib.sha256((urdf + "\0" + srdf).encode()).hexdigest()[:16]
    paths = (folder / f"{key}.urdf", folder / f"{key}.srdf")
    for path, text in zip(paths, (urdf, srdf)):
        if not path.is_file() or path.read_text() != text:
            partial = path.with_suffix(path.suffix + ".partial")
            partial.write_text(text)
            partial.replace(path)
    return paths


def _joint_limits(planning: Mapping[str, Any], source: str) -> dict[str, dict[str, float]]:
    """Velocity and acceleration limits by joint from joint_limits.yaml (those it marks as given)."""
    out: dict[str, dict[str, float]] = {}
    for joint, entry in dict(planning.get("joint_limits") or {}).items():
        if not isinstance(entry, dict):
            raise ConfigError(f"{source}: joint_limits/{joint}: expected a mapping")
        values = {}
        for kind in ("velocity", "acceleration"):
            if entry.get(f"has_{kind}_limits"):
                value = float(entry.get(f"max_{kind}", math.nan))
                if not (math.isfinite(value) and value > 0):
                    raise ConfigError(f"{source}: joint_limits/{joint}/max_{kind} must be > 0, got {value}")
                values[kind] = value
        out[joint] = values
    return out


def _with_limits(urdf: str, limits: dict[str, dict[str, float]], source: str) -> str:
    """The URDF with joint_limits.yaml's velocities over its own and its accelerations as `acceleration`
    attributes of `<limit>` (what our URDF reader takes)."""
    if not any(limits.values()):
        return urdf
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as exc:
        raise ConfigError(f"{source}: robot_description is not XML: {exc}") from None
    joints = {j.get("name"): j for j in root.findall("joint")}
    for name, values in limits.items():
        if name not in joints:
            raise ConfigError(f"{source}: joint_limits/{name}: no joint of that name in the URDF")
        limit = joints[name].find("limit")
        if limit is None:
            limit = ET.SubElement(joints[name], "limit")
        for kind, value in values.items():
            limit.set(kind, repr(value))
    return ET.tostring(root, encoding="unicode")


def _chain_of(group: SrdfGroup, model: RobotModel) -> tuple[str, str] | None:
    """The (base, tip) of a group given as a chain or as joints along one; None when it is no chain of
    at least two actuated joints."""
    if group.chain:
        base, tip = group.chain
        joints = model.chain(base, tip) if base in model.links and tip in model.links else []
    else:
        named = [model.joints[n] for n in group.joints if n in model.joints]
        children = {j.child for j in named}
        tops = [j for j in named if j.parent not in children]
        if len(tops) != 1:
            return None
        by_parent = {j.parent: j for j in named}
        walk, link = [], tops[0].parent
        while link in by_parent:
            walk.append(by_parent[link])
            link = by_parent[link].child
        if len(walk) != len(named):
            return None  # not one chain
        base, tip, joints = tops[0].parent, link, walk
    if sum(1 for j in joints if j.actuated) < 2:
        return None
    return base, tip


def _groups(semantics: Semantics, model: RobotModel, config: MoveItConfig, ignored: list[str]):
    groups: dict[str, dict] = {}
    targets: dict[str, dict[str, list[float]]] = {}
    kinematics = dict(config.kinematics or {})
    for name, group in semantics.groups.items():
        if group.subgroups and not group.joints and not group.chain:
            continue
        chain = _chain_of(group, model)
        if chain is None:
            ignored.append(f"group {name} (no chain of two actuated joints: a hand or a set of links)")
            continue
        entry: dict[str, Any] = {"base_link": chain[0], "tip_link": chain[1]}
        joints = [j.name for j in model.chain(*chain) if j.actuated]
        states = {s: v for s, (g, v) in semantics.states.items() if g == name}
        for state, values in states.items():
            missing = [j for j in joints if j not in values]
            if missing:
                raise ConfigError(f"{config.source}: group_state {state} of group {name} lacks {missing}")
            targets.setdefault(name, {})[state] = [float(values[j]) for j in joints]
        home = next((s for s in (*HOME_STATES, *sorted(states)) if s in states), None)
        if home is not None:
            entry["preferred_configuration"] = targets[name][home]
        solver = dict(kinematics.get(name) or {})
        if "kinematics_solver_timeout" in solver:
            timeout = float(solver["kinematics_solver_timeout"])
            if not (math.isfinite(timeout) and timeout > 0):
                raise ConfigError(f"{config.source}: kinematics/{name}/kinematics_solver_timeout must be > 0")
            entry["ik_timeout"] = min(timeout, 0.1)
        for key in sorted(set(solver) - KINEMATICS_USED):
            why = " (our solver is chosen per group)" if key == "kinematics_solver" else ""
            ignored.append(f"kinematics/{name}/{key}{why}")
        groups[name] = entry
    for name, group in semantics.groups.items():
        if group.subgroups and not group.joints and not group.chain:
            members = [g for g in group.subgroups if g in groups]
            if len(members) == len(group.subgroups) and len(members) >= 2:
                groups[name] = {"groups": members}
            else:
                ignored.append(f"group {name} (its subgroups {list(group.subgroups)} are not all arms)")
    for name in sorted(set(kinematics) - set(groups)):
        ignored.append(f"kinematics/{name} (no such move group)")
    for effector in sorted(semantics.end_effectors):
        ignored.append(f"end_effector {effector} (the group's tip link is its end; grippers are the controllers')")
    for joint in semantics.passive_joints:
        ignored.append(f"passive_joint {joint}")
    return groups, targets


def _planner_configs(ompl: Mapping[str, Any], groups: dict, ignored: list[str], source: str):
    """MoveIt's planner configurations by name: (planner type, its settings)."""
    configs = {}
    for name, entry in dict(ompl.get("planner_configs") or {}).items():
        if not isinstance(entry, dict) or not isinstance(entry.get("type"), str):
            raise ConfigError(
                f"{source}: planner_configs/{name}: a mapping with a type (such as geometric::RRTConnect)"
            )
        settings = {k: v for k, v in entry.items() if k != "type"}
        configs[name] = (entry["type"], settings)
    for group in groups:  # every planner serves every group; none projects, every edge is certified
        ignored.extend(f"ompl_planning/{group}/{key}" for key in sorted(dict(ompl.get(group) or {})))
    others = {k for k, v in ompl.items() if isinstance(v, dict) and "planner_configs" in v} - set(groups)
    ignored.extend(f"ompl_planning/{name} (no such move group)" for name in sorted(others))
    return configs


def _controllers(entries: list, source: str) -> dict[str, DeclaredController]:
    out = {}
    for i, entry in enumerate(entries or []):
        where = f"{source}: controller_list[{i}]"
        if not isinstance(entry, dict) or not entry.get("name"):
            raise ConfigError(f"{where}: a mapping with a name")
        kind = str(entry.get("type", ""))
        if kind not in CONTROLLER_TYPES:
            raise ConfigError(f"{where} ({entry['name']}): type {kind!r} is not one of {list(CONTROLLER_TYPES)}")
        joints = entry.get("joints") or []
        if not isinstance(joints, list) or not joints:
            raise ConfigError(f"{where} ({entry['name']}): joints: a list of joint names")
        default_ns = "follow_joint_trajectory" if kind == "FollowJointTrajectory" else "gripper_cmd"
        out[entry["name"]] = DeclaredController(
            str(entry["name"]), str(entry.get("action_ns", default_ns)), kind, tuple(joints), bool(entry.get("default"))
        )
    return out


def _initial_positions(model: RobotModel, semantics: Semantics) -> dict[str, float]:
    """Where a simulation of the robot starts: every actuated joint at the first home-like group state
    that gives it, else at zero moved into its limits."""
    values: dict[str, float] = {}
    ordered = sorted(semantics.states.items(), key=lambda s: (s[0] not in HOME_STATES, s[0]))
    for _, (_, state) in ordered:
        for joint, value in state.items():
            values.setdefault(joint, float(value))
    out = {}
    for name, joint in model.joints.items():
        if joint.actuated:
            default = min(max(0.0, joint.limits.lower), joint.limits.upper)
            out[name] = values.get(name, default)
    return out
