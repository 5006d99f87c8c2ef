"""`make_cell`: a cell's configuration folder from a robot's URDF (and SRDF), in the spirit of MoveIt's
setup assistant: cell.yaml (the robot on a table, its tool, its move group), sim.yaml (controllers,
gripper, configurations), skills.yaml, actions.yaml, world.yaml and a mission.yaml with a world to edit
(a box of cubes, a tray of single slots, all checked reachable). What it cannot infer it asks for by name
(--fingers, --tcp, --group)."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..collision import CollisionChecker
from ..model.errors import ConfigError
from ..model.geometry import matrix_to_quaternion, matrix_to_rpy
from ..robot.body import RobotBody
from ..robot.cell import load_cell, parse_cell
from ..robot.config import Robot, build_robot
from ..robot.resources import conventional_srdf, resolve_uri
from ..robot.srdf import Semantics, semantics
from ..scene.acm import default_allowed
from ..scene.planning_scene import PlanningScene
from .inference import Arm, Gripper, arm_of, finger_joints, gripper_of, hand_link, home_of, tcp_of

log = logging.getLogger(__name__)

#: the cube of the generated mission (m; smaller when the gripper opens less)
CUBE = 0.04
#: how far above a grasp or slot its approach and leave are (m, along the tool's approach axis)
APPROACH = 0.12
#: the table top's thickness (m)
TABLE = 0.04


@dataclass
class Request:
    """What the user asked for."""

    urdf: str
    srdf: str | None = None
    name: str = ""
    out: Path = Path(".")
    tool: str | None = None
    tool_parent: str | None = None
    fingers: list[str] | None = None
    tcp: str | None = None
    group: str | None = None


@dataclass
class Made:
    """What was inferred, where from, and the files written."""

    arm: Arm
    gripper: Gripper
    home: list[float]
    home_source: str
    files: dict[str, str] = field(default_factory=dict)  # file name -> text
    notes: list[str] = field(default_factory=list)


def _ref(value: str, out: Path) -> str:
    """A URDF or SRDF reference as the cell file keeps it: URIs as given, paths relative to the folder."""
    if "://" in value:
        return value
    path = Path(value).resolve()
    try:
        return str(path.relative_to(out.resolve()))
    except ValueError:
        return str(path)


def _round(values, digits: int = 6) -> list[float]:
    return [round(float(v), digits) + 0.0 for v in values]  # + 0.0: no -0.0 written


def _cell(request: Request, extra_tools: list[dict], table: dict | None) -> dict:
    robot: dict[str, Any] = {"urdf": _ref(request.urdf, request.out), "parent": "world"}
    if request.srdf:
        robot["srdf"] = _ref(request.srdf, request.out)
    cell: dict[str, Any] = {"name": request.name, "world_link": "world"}
    if table:
        cell["fixtures"] = [table]
    cell["robot"] = robot
    tools = []
    if request.tool:
        if not request.tool_parent:
            raise ConfigError("--tool-parent: the link the tool is mounted on is required with --tool")
        tools.append({"urdf": _ref(request.tool, request.out), "parent": request.tool_parent})
    tools += extra_tools
    if tools:
        cell["tools"] = tools
    return cell


def _semantics(request: Request) -> Semantics | None:
    if request.srdf:
        return semantics(resolve_uri(request.srdf, request.out))
    found = conventional_srdf(resolve_uri(request.urdf, request.out))
    return semantics(found) if found.is_file() else None


def _down(gripper: Gripper, yaw: float) -> np.ndarray:
    """World rotation of the TCP pointing down (approach -z), fingers closing along x turned by yaw."""
    a, c = np.asarray(gripper.approach_axis), np.asarray(gripper.closing_axis)
    source = np.column_stack([c, np.cross(a, c), a])
    target = np.column_stack([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])
    target[:, 1] = np.cross(target[:, 2], target[:, 0])
    yaw_m = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
    return yaw_m @ target @ source.T


def _quaternion(rotation: np.ndarray) -> list[float]:
    return _round(matrix_to_quaternion(rotation), 9)


def reach(robot: Robot, arm: str) -> float:
    """How far the tool reaches from the arm's base, across (m): the 90th percentile over random states."""
    group = robot.group(arm)
    low, high = np.maximum(group.chain.lower, -math.pi), np.minimum(group.chain.upper, math.pi)
    tcp = group.fk(np.random.default_rng(0).uniform(low, high, size=(2000, len(low))))[:, :3, 3]
    return float(np.percentile(np.linalg.norm(tcp[:, :2], axis=1), 90))


class _Layout:
    """Where the generated mission's box and tray go: spots the arm reaches from above, collision-free."""

    def __init__(self, robot: Robot, arm: str, gripper: Gripper, home: list[float]) -> None:
        self.robot, self.gripper = robot, gripper
        self.group = robot.group(arm)
        body = RobotBody(robot.model)
        allowed = default_allowed(body, robot.urdf, srdf=robot.disabled_collisions, samples=2000)
        scene = PlanningScene(body, allowed)
        scene.set_robot_state(dict.fromkeys(gripper.joints, gripper.position(gripper.max_opening)))
        self.checker = CollisionChecker(body, scene.snapshot(), self.group.chain)
        self.home_free = bool(self.checker.is_valid(np.asarray(home)))
        self.base = robot.model.rigid_transform("world", self.group.config.base_link)
        self.reach = reach(robot, arm)

    def ready(self) -> list[float] | None:
        """A collision-free configuration with the tool pointing down over the table ahead (half the reach
        out, 40 % of it up), nearest the group's preferred configuration; None when there is none."""
        base = self.base[:3, 3]
        for up in (0.4, 0.3, 0.5, 0.2):
            pose = np.eye(4)
            pose[:3, :3] = _down(self.gripper, 0.0)
            pose[:3, 3] = base + (0.5 * self.reach, 0.0, up * self.reach)
            free = [q for q in self.group.ik(pose, frame="world").solutions if self.checker.is_valid(q)]
            if free:
                return _round(free[0])
        return None

    def reachable(self, xyz: np.ndarray) -> bool:
        """Can the tool reach xyz (world) from above, and APPROACH above it, collision-free, at some yaw?"""
        for yaw in (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi):
            ok = True
            for lift in (0.0, APPROACH):
                pose = np.eye(4)
                pose[:3, :3] = _down(self.gripper, yaw)
                pose[:3, 3] = xyz + (0.0, 0.0, lift)
                result = self.group.ik(pose, frame="world")
                if not any(self.checker.is_valid(q) for q in result.solutions):
                    ok = False
                    break
            if ok:
                return True
        return False

    def spots(self, offsets: list[tuple[float, float]], side: float, z: float) -> tuple[np.ndarray, list[np.ndarray]]:
        """A centre on the `side` (+1 left, -1 right) and its offsets, every one reachable; the nearest
        to 55 % of the reach that works."""
        base = self.base[:3, 3]
        for fraction in (0.55, 0.5, 0.6, 0.45, 0.65, 0.4, 0.7, 0.35):
            for angle in (40.0, 30.0, 50.0, 20.0, 60.0):
                r, t = fraction * self.reach, math.radians(angle) * side
                centre = base + np.array([r * math.cos(t), r * math.sin(t), 0.0])
                centre[2] = z
                points = [centre + (dx, dy, 0.0) for dx, dy in offsets]
                if all(self.reachable(p) for p in points):
                    return centre, points
        raise ConfigError(
            f"no spot on the {'left' if side > 0 else 'right'} the arm reaches from above (reach "
            f"{self.reach:.2f} m): write the mission's world by hand"
        )


def _location(xyz, rotation: np.ndarray, approach: list[float]) -> dict:
    return {
        "frame": "world",
        "pose": _round(xyz, 4) + _quaternion(rotation),
        "approach": approach,
        "leave": approach,
    }


def make(request: Request) -> Made:
    """Infers the cell and renders its files (written by `write`)."""
    request.out = Path(request.out)
    request.name = request.name or Path(request.urdf).stem
    srdf = _semantics(request)
    bare = load_cell(parse_cell(_cell(request, [], None), request.out, "cell"))
    fingers = finger_joints(bare.model, srdf, request.fingers)
    if not fingers:
        raise ConfigError(
            "no finger joints found (actuated leaf joints that are prismatic, lead a mimic joint or are named "
            "finger/knuckle/jaw): name them with --fingers"
        )
    tcp = tcp_of(bare.model, hand_link(bare.model, fingers), srdf, request.tcp)
    gripper = gripper_of(bare.model, fingers, tcp)
    extra = []
    files: dict[str, str] = {}
    if gripper.tcp_in_hand is not None:  # a one-link URDF for the TCP, mounted on the hand
        files["tcp.urdf"] = (
            '<?xml version="1.0"?>\n<!-- The tool centre point make_cell placed between the fingertips '
            f'(z: approach, x: closing). -->\n<robot name="{gripper.tcp_link}">\n'
            f'  <link name="{gripper.tcp_link}"/>\n</robot>\n'
        )
        extra.append(
            {
                "urdf": "tcp.urdf",
                "parent": gripper.hand_link,
                "xyz": _round(gripper.tcp_in_hand[:3, 3]),
                "rpy": _round(matrix_to_rpy(gripper.tcp_in_hand[:3, :3])),
            }
        )
    hand = hand_link(bare.model, fingers)
    arm = arm_of(bare.model, hand, srdf, request.group)
    home, home_source = home_of(bare.model, arm, srdf)
    made = Made(arm, gripper, home, home_source, files)
    request.out.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (request.out / name).write_text(text)
    groups = {
        arm.name: {
            "base_link": arm.base_link,
            "tip_link": arm.tip_link,
            "tool_link": gripper.tcp_link,
            "preferred_configuration": _round(home),
            "ik_solver": "auto",
            "ik_timeout": 0.005,
            "max_ik_solutions": 8,
        }
    }
    draft = build_robot({"cell": _cell(request, extra, None), "move_groups": groups}, request.out, "make_cell")
    reach = _Layout(draft, arm.name, gripper, home).reach  # the table under the robot is sized by it
    size = round(2.0 * reach + 0.3, 2)
    table = {
        "name": "table",
        "parent": "world",
        "xyz": [round(0.3 * reach, 3), 0.0, -TABLE / 2],
        "box": [size, size, TABLE],
    }
    cell = {"cell": _cell(request, extra, table), "move_groups": groups}
    robot = build_robot(cell, request.out, "make_cell")
    layout = _Layout(robot, arm.name, gripper, home)
    if not layout.home_free:  # e.g. a UR at zero reaches into the table
        ready = layout.ready()
        if ready is None:
            made.notes.append(f"home ({home_source}) is in collision with the fingers open: set actions.home")
        else:
            made.home_source = f"{home_source} collides; the tool pointing down over the table, nearest it"
            made.home = home = ready
            groups[arm.name]["preferred_configuration"] = home
            robot = build_robot(cell, request.out, "make_cell")
            layout = _Layout(robot, arm.name, gripper, home)
    cube = round(min(CUBE, 0.6 * gripper.max_opening), 3)
    z = cube / 2 + 0.002
    box_centre, objects = layout.spots([(-0.05, -0.05), (0.05, -0.05), (0.0, 0.06)], +1.0, z)
    tray_centre, slots = layout.spots([(-0.1, 0.0), (0.0, 0.0), (0.1, 0.0)], -1.0, z)
    made.files.update(_render(request, cell, made, layout, cube, box_centre, objects, slots))
    return made


class _Dumper(yaml.SafeDumper):
    """Plain YAML: a value written twice is written out twice (no anchors)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def _dump(comment: str, data: Any) -> str:
    body = yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=None, width=110)
    return "".join(f"# {line}\n" if line else "#\n" for line in comment.splitlines()) + body


def _render(request, cell, made: Made, layout: _Layout, cube, box_centre, objects, slots) -> dict[str, str]:
    arm, gripper, home = made.arm, made.gripper, made.home
    open_q = gripper.position(gripper.max_opening)
    hardware = f"{request.name}_hw"
    joints = list(arm.joints)
    gripper_params: dict[str, Any] = {"type": "position_controllers/GripperActionController"}
    if len(gripper.joints) == 1:
        gripper_params["joint"] = gripper.joints[0]
    else:
        gripper_params["joints"] = list(gripper.joints)
    gripper_params.update(
        joint_to_opening=round(gripper.scale, 6),
        opening_offset=round(gripper.offset, 6),
        max_speed=round(gripper.max_speed, 4),
        stall_timeout=0.05,
    )
    sim = {
        "sim": {
            "rate": 500,
            "group": arm.name,
            "initial_positions": {**dict(zip(joints, _round(home))), **dict.fromkeys(gripper.joints, round(open_q, 6))},
            "gripper": {
                "closing_axis": _round(gripper.closing_axis),
                "approach_axis": _round(gripper.approach_axis),
                "depth": round(gripper.depth, 4),
                "reach": _round(gripper.reach, 4),
            },
            "world": {"frame": "world", "objects": []},
            "world_model": "mission.yaml",
            "controllers": {
                "joint_state_controller": {"type": "joint_state_controller/JointStateController", "publish_rate": 125},
                "pos_joint_traj_controller": {
                    "type": "position_controllers/JointTrajectoryController",
                    "joints": joints,
                    "constraints": {
                        "goal_time": 0.6,
                        "stopped_velocity_tolerance": 0.05,
                        **{j: {"trajectory": 0.2, "goal": 0.01} for j in joints},
                    },
                    "stop_trajectory_duration": 0.05,
                },
                "compliant_traj_controller": {
                    "type": "sim_controllers/CompliantTrajectoryController",
                    "joints": joints,
                    "max_velocity": 0.25,
                    "contact_period": 0.01,
                    "constraints": {"goal_time": 0.6, "stopped_velocity_tolerance": 0.05},
                },
                "gripper_controller": gripper_params,
            },
            "start_controllers": ["joint_state_controller", "pos_joint_traj_controller", "gripper_controller"],
            "tools": {},
            "faults": {},
        },
        "control_configurations": [
            {
                "name": "gripper",
                "hidden": True,
                "components": [{"hardware_interface": "gripper_hw", "controller": "gripper_controller"}],
            },
            {
                "name": "trajectory_tracking",
                "depends": ["gripper"],
                "components": [{"hardware_interface": hardware, "controller": "pos_joint_traj_controller"}],
            },
            {
                "name": "compliant",
                "depends": ["gripper"],
                "components": [{"hardware_interface": hardware, "controller": "compliant_traj_controller"}],
            },
        ],
    }
    skills = {
        "skills": {
            "group": arm.name,
            "default_configuration": "trajectory_tracking",
            "configurations": {
                "trajectory_tracking": {"arm_controller": "pos_joint_traj_controller"},
                "compliant": {"arm_controller": "compliant_traj_controller", "max_velocity": 0.25},
            },
            "skill_configurations": {},
            "gripper": {
                "controller": "gripper_controller",
                "joint": gripper.joints[0],
                "joint_to_opening": round(gripper.scale, 6),
                "opening_offset": round(gripper.offset, 6),
                "closing_axis": _round(gripper.closing_axis),
                "min_opening": round(gripper.min_opening, 4),
                "max_opening": round(gripper.max_opening, 4),
                "default_effort": round(min(50.0, gripper.effort), 1),
                "max_effort": round(gripper.effort, 1),
            },
            "execution": {
                "allowed_execution_duration_scaling": 1.2,
                "allowed_goal_duration_margin": 0.5,
                "allowed_start_tolerance": 0.01,
                "allowed_goal_tolerance": 0.01,
            },
        }
    }
    actions = {
        "actions": {
            "group": arm.name,
            "tool_id": "gripper",
            "configurations": {
                "approach": "trajectory_tracking",
                "to": "trajectory_tracking",
                "leave": "trajectory_tracking",
            },
            "gripper_properties": {
                "open": {"action": "open"},
                "close": {"action": "close", "effort": round(min(60.0, gripper.effort), 1)},
            },
            "links": {"link": gripper.tcp_link, "touch": list(gripper.finger_links)},
            "home": _round(home),
            "support": "table",
        }
    }
    back = _round(-APPROACH * np.asarray(gripper.approach_axis), 4) + [0, 0, 0, 1]  # in the TCP frame
    grasps = []
    for k in range(4):
        rotation = _down(gripper, 0.5 * math.pi * k)
        grasps.append({"tool": "gripper", "pose": [0, 0, 0] + _quaternion(rotation), "approach": back, "leave": back})
    down = _down(gripper, 0.0)
    world = {
        "boxes": [{"name": "box_a", "location": {"frame": "world", "pose": _round(box_centre, 4) + [0, 0, 0, 1]}}],
        "types": {"cube": {"shapes": [{"box": [cube, cube, cube]}], "grasps": grasps}},
        "objects": [
            {"name": f"cube_{i + 1}", "type": "cube", "box": "box_a", "pose": _round(p, 4) + [0, 0, 0, 1]}
            for i, p in enumerate(objects)
        ],
        "slots_groups": [
            {
                "name": "tray",
                "slots": [
                    {"name": f"tray_{i}", "size": 1, "location": _location(p, down, back)} for i, p in enumerate(slots)
                ],
            }
        ],
    }
    mission = {
        "world": world,
        "mission": [
            {"action": "go_to", "params": {"location_names": ["home"]}},
            {"pick": {"object_types": ["cube"]}, "place": {"slots_group_names": ["tray"]}, "repeat": True},
            {"action": "go_to", "params": {"location_names": ["home"]}},
        ],
    }
    made_by = f"Made by make_cell from {request.urdf}"
    return {
        "cell.yaml": _dump(
            f"The {request.name} cell: {made_by}.\nThe robot stands on a table (top at z = 0); its move group "
            f"{arm.name!r} ends at the tool\ncentre point {gripper.tcp_link!r}. Home: {made.home_source}.",
            cell,
        ),
        "sim.yaml": _dump(
            f"The simulated {request.name} cell ({made_by}): controllers as on a real robot's parameter server,\n"
            f"the gripper's contact region in the TCP frame (closing along {_round(gripper.closing_axis, 3)}), "
            "the objects of\nmission.yaml's world, and the controller configurations.",
            sim,
        ),
        "skills.yaml": _dump(
            f"The Skills Manager of the {request.name} cell ({made_by}): configurations, the gripper (its opening\n"
            f"= {gripper.offset:.4f} + {gripper.scale:.4f} * {gripper.joints[0]}), execution monitoring.",
            skills,
        ),
        "actions.yaml": _dump(
            f"The Action Manager of the {request.name} cell ({made_by}): the gripper's properties, the links\n"
            "that touch a held object, home. Add custom actions under custom:.",
            actions,
        ),
        "world.yaml": _dump(
            f"Locations and scene objects of the {request.name} cell loaded at start ({made_by}): add your own.",
            {"locations": [], "scene_objects": []},
        ),
        "mission.yaml": _dump(
            f"The {request.name} cell's mission ({made_by}):\na box of cubes, a tray of three single slots (every "
            "spot checked reachable from above, collision-free),\nand the job: every cube into the tray. Edit it.",
            mission,
        ),
    }


def write(made: Made, out: Path) -> list[tuple[str, int]]:
    """Writes the files; (name, lines) of each."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in made.files.items():
        (out / name).write_text(text)
        written.append((name, text.count("\n")))
    return written
