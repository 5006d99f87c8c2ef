"""The simulated cell: hardware, controller manager, gripper, tools, faults and world, stepped at a
fixed rate. It stands in for a robot and its driver only; what it offers is what a real driver
offers (at the ROS edge: control_msgs actions, controller_manager services, /joint_states).
"""

from __future__ import annotations

import itertools
import logging
import math
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..actions.world_file import world_state_from_dict
from ..actions.world_state import WorldState
from ..collision import CollisionChecker
from ..model.errors import ConfigError
from ..model.yaml_file import load_yaml, read_yaml
from ..robot.body import RobotBody
from ..robot.config import Robot
from ..scene.acm import default_allowed
from ..scene.objects import make_object
from ..scene.planning_scene import PlanningScene
from .arms_watch import ArmsClearance, ArmsWatch
from .controller_manager import STRICT, ControllerManager
from .controllers import GripperActionController, SimContext
from .depth_camera import CameraConfig, DepthCamera
from .faults import Faults
from .ground_truth import GraspRegion, SimWorld, objects_of
from .hardware import SimHardware, joint_specs
from .tool import ToolBox, parse_tools

log = logging.getLogger(__name__)

#: s of missed control cycles a late cycle runs (beyond, the simulated time falls behind)
CATCH_UP = 0.25
_KEYS = {
    "rate",
    "group",
    "initial_positions",
    "world",
    "controllers",
    "start_controllers",
    "tools",
    "faults",
    "time_constant",
    "camera",
    "gripper",
    "grippers",
    "world_model",
}


@dataclass(frozen=True)
class Holder:
    """A simulated gripper: the move group whose end link (its TCP) carries it, and its contact region."""

    group: str
    region: GraspRegion


@dataclass
class SimConfig:
    """The `sim:` section of a simulated cell's YAML (see config/cells/ur10/sim.yaml)."""

    rate: float = 500.0  # Hz of the control loop
    group: str = ""  # the move group whose end link (the TCP) carries the gripper
    initial_positions: dict[str, float] = field(default_factory=dict)
    world: Mapping[str, Any] = field(default_factory=dict)  # objects the world model does not hold (fixtures)
    world_model: WorldState | None = None  # the world model: its objects are simulated too (one truth)
    controllers: dict[str, dict[str, Any]] = field(default_factory=dict)
    start_controllers: list[str] = field(default_factory=list)
    tools: dict[str, Any] = field(default_factory=dict)
    faults: dict[str, Any] = field(default_factory=dict)
    time_constant: float = 0.004  # s: how stiffly the joints track their commands
    camera: CameraConfig | None = None  # a depth camera looking at the simulated world
    gripper: GraspRegion | None = None  # where an object lies between the fingers (None: no gripper)
    grippers: dict[str, Holder] = field(default_factory=dict)  # by gripper controller (several arms)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None, where: str = "sim", base_dir: Path | None = None) -> SimConfig:
        """The configuration of a mapping; ConfigError names unknown keys and bad values."""
        data = dict(data or {})
        unknown = set(data) - _KEYS
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)} (known: {sorted(_KEYS)})")
        holders = _holders(data.get("grippers"), f"{where}.grippers")
        if holders and "group" not in data:
            data["group"] = next(iter(holders.values())).group
        if not isinstance(data.get("group"), str) or not data["group"]:
            raise ConfigError(f"{where}.group: required (the move group whose end link carries the gripper)")
        world = data.get("world") or {}
        if isinstance(world, str):  # a file, relative to the configuration's folder
            world = read_yaml(_relative(world, base_dir), "simulated world") or {}
        world_model = data.get("world_model")
        if isinstance(world_model, str | Path):  # a mission or world-model file: its world section's objects
            world_model = read_world_model(_relative(str(world_model), base_dir))
        config = cls(
            rate=float(data.get("rate", 500.0)),
            group=data["group"],
            initial_positions={str(k): float(v) for k, v in (data.get("initial_positions") or {}).items()},
            world=world,
            world_model=world_model,
            controllers={str(k): dict(v or {}) for k, v in (data.get("controllers") or {}).items()},
            start_controllers=[str(c) for c in data.get("start_controllers") or []],
            tools=dict(data.get("tools") or {}),
            faults=dict(data.get("faults") or {}),
            time_constant=float(data.get("time_constant", 0.004)),
            camera=CameraConfig.from_dict(data["camera"], f"{where}.camera") if data.get("camera") else None,
            gripper=GraspRegion.from_dict(data["gripper"], f"{where}.gripper") if "gripper" in data else None,
            grippers=holders,
        )
        grippers = [n for n, c in config.controllers.items() if c.get("type") == GripperActionController.type_name]
        if holders:
            missing = sorted(set(grippers) - set(holders))
            unknown = sorted(set(holders) - set(grippers))
            if missing or unknown:
                raise ConfigError(
                    f"{where}.grippers: one entry per gripper controller ({', '.join(grippers) or 'none'}); "
                    + (f"missing {missing}" if missing else f"not a gripper controller: {unknown}")
                )
        elif len(grippers) > 1:
            raise ConfigError(f"{where}.grippers: required with several gripper controllers ({', '.join(grippers)})")
        elif grippers and config.gripper is None:
            raise ConfigError(
                f"{where}.gripper: required with the gripper controller {grippers[0]!r} "
                "({closing_axis: [x, y, z], approach_axis, depth, reach} in the TCP frame)"
            )
        elif grippers:
            config.grippers = {grippers[0]: Holder(config.group, config.gripper)}
        if not config.rate >= 250.0:
            raise ConfigError(f"{where}.rate: the control loop runs at 250 Hz or more, got {config.rate}")
        return config


def _holders(data: Any, where: str) -> dict[str, Holder]:
    """`grippers: {<controller>: {group, closing_axis, approach_axis, depth, reach}}`."""
    if data is None:
        return {}
    if not isinstance(data, Mapping) or not data:
        raise ConfigError(f"{where}: a mapping of gripper controller -> {{group, closing_axis, ...}}")
    out = {}
    for name, entry in data.items():
        entry = dict(entry or {})
        group = entry.pop("group", None)
        if not isinstance(group, str) or not group:
            raise ConfigError(f"{where}.{name}.group: required (the move group whose end link carries it)")
        out[str(name)] = Holder(group, GraspRegion.from_dict(entry, f"{where}.{name}"))
    return out


def read_world_model(path: Path) -> WorldState:
    """The world section of a mission file (or a whole world-model file); errors at their line and column."""
    document = load_yaml(path, "world model")
    data = document.data
    if isinstance(data, Mapping) and "world" in data:
        return document.parse(lambda: world_state_from_dict(data["world"], "world"))
    return document.parse(lambda: world_state_from_dict(data, "world model"))


def _relative(path: str, base_dir: Path | None) -> Path:
    return Path(path) if Path(path).is_absolute() or base_dir is None else base_dir / path


def moved_links(model, joints: set[str]) -> list[str]:
    """The links one of `joints` moves."""
    out = []
    for name in model.links:
        link = name
        while (joint := model.parent_joint(link)) is not None and joint.name not in joints:
            link = joint.parent
        if joint is not None:
            out.append(name)
    return out


class SimCell:
    """The simulated robot of a cell, stepped by `step()` (tests) or its own thread (`start()`)."""

    def __init__(self, robot: Robot, config: SimConfig, clock: Callable[[], float] = time.monotonic) -> None:
        self.robot = robot
        self.config = config
        self.clock = clock
        self.group = robot.group(config.group)
        self.hardware = SimHardware(joint_specs(robot.model), config.initial_positions, config.time_constant)
        self.faults = Faults(config.faults)
        also = objects_of(config.world_model) if config.world_model is not None else ()
        self.world = SimWorld.from_dict(config.world, also=also)
        self.camera = DepthCamera(config.camera, self.world) if config.camera is not None else None
        self.tools = ToolBox(parse_tools(config.tools), self.faults)
        self._arm = self.hardware.indices(self.group.joint_names)
        self._base = robot.model.rigid_transform(robot.model.root, self.group.config.base_link)
        self._holders = {}  # gripper controller -> (its arm's group, joint indices, root -> base, region)
        for name, holder in config.grippers.items():
            group = robot.group(holder.group)
            base = robot.model.rigid_transform(robot.model.root, group.config.base_link)
            self._holders[name] = (group, self.hardware.indices(group.joint_names), base, holder.region)
        self._mimic = [j for j in robot.model.joints.values() if j.mimic is not None]
        self._body = RobotBody(robot.model)
        allowed = default_allowed(self._body, robot.urdf, srdf=robot.disabled_collisions, samples=300)
        # what the arm touches in the world, not itself: its own pairs need no tables (built in minutes)
        moving = moved_links(robot.model, set(self.group.joint_names))
        self._allowed = allowed.with_pairs(itertools.combinations(moving, 2))
        self._checker: tuple[tuple, CollisionChecker] | None = None
        context = SimContext(
            self.hardware,
            clock,
            self.faults,
            self._touching,
            self._between_fingers,
            self._grasped,
            lambda gripper: self.world.held(gripper) is not None,
        )
        self.controllers = ControllerManager(config.controllers, context)
        for name in config.start_controllers:
            ok, message = self.controllers.load(name)
            if not ok:
                raise ConfigError(f"sim.start_controllers: {message}")
        ok, message = self.controllers.switch(config.start_controllers, [], STRICT)
        if not ok:
            raise ConfigError(f"sim.start_controllers: {message}")
        self._contact_checker(self.hardware.state()[0])  # built now, not in the first control cycle
        arms = list(dict.fromkeys([config.group, *(h.group for h in config.grippers.values())]))
        # the ground truth of several arms: every control cycle checked for two arms' links in contact
        self.arms_watch = ArmsWatch(robot, arms, self.hardware.names) if len(arms) > 1 else None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._last = clock()
        self.steps = 0

    # ---- stepping --------------------------------------------------------------------------
    def step(self, dt: float | None = None) -> None:
        """One control cycle: controllers, then the hardware, then the held object follows. A cycle
        that comes late (its thread starved of CPU) runs the cycles it missed, up to CATCH_UP seconds:
        hardware does not pause when a host is busy, and a trajectory must not fall off its path for it."""
        now = self.clock()
        dt = (now - self._last) if dt is None else dt
        self._last = now
        dt = min(max(dt, 0.0), CATCH_UP)
        cycles = max(1, math.ceil(dt * self.config.rate - 0.5))
        for k in range(1, cycles + 1):
            self.controllers.update(now - dt * (cycles - k) / cycles, dt / cycles)
            self.hardware.step(dt / cycles)
            if self.arms_watch is not None:
                self.arms_watch.record(self.hardware.state()[0])
        if self.world.held() is not None:
            q = self.hardware.state()[0]
            for name in self._holders:
                self.world.follow(self._tcp(name, q), name)
        self.steps += 1

    def start(self) -> None:
        """Steps in a thread of its own at the configured rate."""
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="sim_cell", daemon=True)
        self._thread.start()

    def close(self) -> None:
        """Stops the stepping thread."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        if self.arms_watch is not None:
            self.arms_watch.close()

    def arms_clearance(self, settle: float = 0.0) -> ArmsClearance | None:
        """What the watch of several arms saw (None with one arm); with `settle`, waits up to that
        many seconds for every recorded cycle to be checked."""
        if self.arms_watch is None:
            return None
        return self.arms_watch.settle(settle) if settle > 0 else self.arms_watch.report()

    def _run(self) -> None:
        period = 1.0 / self.config.rate
        deadline = time.monotonic()
        while not self._stop.is_set():
            self.step()
            deadline += period
            delay = deadline - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                deadline = time.monotonic()  # late: do not try to catch up in a burst

    # ---- reading ---------------------------------------------------------------------------
    def joint_state(self) -> tuple[list[str], np.ndarray, np.ndarray]:
        """Names, positions and velocities of every joint, mimic joints included."""
        q, v = self.hardware.state()
        names = list(self.hardware.names)
        positions, velocities = list(q), list(v)
        for joint in self._mimic:
            lead = self.hardware.index(joint.mimic.joint)
            names.append(joint.name)
            positions.append(joint.mimic.multiplier * q[lead] + joint.mimic.offset)
            velocities.append(joint.mimic.multiplier * v[lead])
        return names, np.array(positions), np.array(velocities)

    def gripper_opening(self, gripper: str | None = None) -> float:
        """The opening between the fingers of a gripper controller (None: the first) (m; 0 without one)."""
        for info in self.controllers.list():
            controller = self.controllers.controller(info.name)
            if isinstance(controller, GripperActionController) and gripper in (None, info.name):
                return controller.opening()
        return 0.0

    def tcp_pose(self, q: np.ndarray) -> np.ndarray:
        """World -> the group's end link at hardware positions q."""
        return self._base @ self.group.fk(q[self._arm])

    def _tcp(self, gripper: str, q: np.ndarray) -> np.ndarray:
        """World -> the TCP of a gripper's arm at hardware positions q."""
        group, arm, base, _ = self._holders[gripper]
        return base @ group.fk(q[arm])

    # ---- probes the controllers use --------------------------------------------------------
    def _between_fingers(self, gripper: str, q: np.ndarray, opening: float) -> tuple[str, float] | None:
        if gripper not in self._holders:
            return None
        region = self._holders[gripper][3]
        tcp = self._tcp(gripper, q)
        obj = self.world.between_fingers(tcp, opening, region)
        if obj is None or obj.held:
            return None
        return obj.name, obj.extent_along(tcp[:3, :3] @ np.asarray(region.closing_axis))

    def _grasped(self, gripper: str, name: str | None) -> None:
        if name is None:
            released = self.world.release(gripper)
            if released is not None:
                log.info("%s released %r", gripper, released.name)
            return
        self.world.grasp(name, self._tcp(gripper, self.hardware.state()[0]), gripper)
        log.info("%s holds %r", gripper, name)

    def _touching(self, q: np.ndarray) -> str | None:
        """The first world object (not held) or fixture the robot touches at q, if any."""
        checker = self._contact_checker(q)
        arm = q[self._arm]
        if checker.is_valid(arm):
            return None
        contacts = checker.contacts(arm)
        return contacts[0].b if contacts else "something"

    def _contact_checker(self, q: np.ndarray) -> CollisionChecker:
        """A checker of the world's free objects with the non-arm joints at q (rebuilt when those change)."""
        others = {n: round(float(q[i]), 3) for i, n in enumerate(self.hardware.names) if i not in self._arm}
        free = tuple((o.name, o.pose.tobytes()) for o in self.world.objects() if not o.held)
        key = (tuple(sorted(others.items())), free)
        if self._checker is None or self._checker[0] != key:
            scene = PlanningScene(self._body, self._allowed)
            scene.set_robot_state(others)
            objects = [make_object(o.name, [(o.shape, np.eye(4))], o.pose) for o in self.world.objects() if not o.held]
            if objects:
                scene.add_objects(objects)
            self._checker = (key, CollisionChecker(self._body, scene.snapshot(), self.group.chain))
        return self._checker[1]
