"""MotionBenchMaker problems (UR5, Panda) for the benches: robot, scenes and requests from .cache/vamp."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from ros_launch import summary  # noqa: F401  (the benches' one summary)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from manipulation_framework.robot.body import RobotBody  # noqa: E402
from manipulation_framework.robot.chain import KinematicChain  # noqa: E402
from manipulation_framework.robot.urdf_model import RobotModel, load_urdf  # noqa: E402
from manipulation_framework.scene.acm import AllowedCollisions, default_allowed  # noqa: E402
from manipulation_framework.scene.planning_scene import PlanningScene  # noqa: E402
from manipulation_framework.scene.scene_yaml import (  # noqa: E402
    JointGoalRequest,
    load_joint_goal_request,
    load_planning_scene,
)

RESOURCES = ROOT / ".cache" / "vamp" / "vamp_planner-0.6.4" / "resources"
UR5 = RESOURCES / "ur5"
#: the collision bench's sets
SETS = ["table_pick", "box", "bookshelf_small"]
#: every MotionBenchMaker set, for both robots
ALL_SETS = ["table_pick", "table_under_pick", "box", "bookshelf_small", "bookshelf_tall", "bookshelf_thin", "cage"]
#: robot -> (its chain's base and tip links)
ROBOTS = {"ur5": ("base_link", "ee_link"), "panda": ("panda_link0", "panda_hand")}


@dataclass
class BenchRobot:
    """A MotionBenchMaker robot (the UR5 + Robotiq 85, or the Panda) and its arm chain."""

    name: str
    model: RobotModel
    body: RobotBody
    allowed: AllowedCollisions
    chain: KinematicChain


def load_robot(name: str = "ur5") -> BenchRobot:
    """A benchmark robot (run `make bench` first: it fetches the problems)."""
    folder = RESOURCES / name
    if not (folder / "problems").is_dir():
        raise SystemExit(f"{folder}/problems is missing: run `bash tools/fetch_mbm.sh` (make bench does)")
    urdf = folder / f"{name}.urdf"
    model = load_urdf(str(urdf), packages={"meshes": str(folder / "meshes")})
    body = RobotBody(model)
    allowed = default_allowed(body, urdf.read_text(), srdf=folder / f"{name}.srdf", samples=2000)
    return BenchRobot(name, model, body, allowed, KinematicChain(model, *ROBOTS[name]))


def load_ur5() -> BenchRobot:
    """The UR5 benchmark robot."""
    return load_robot("ur5")


def problem(robot: BenchRobot, name: str, index: int) -> tuple[PlanningScene, JointGoalRequest]:
    """Scene and request `index` (1-based) of set `name`."""
    folder = RESOURCES / robot.name / "problems" / f"{name}_{robot.name}"
    doc = load_planning_scene(folder / f"scene{index:04d}.yaml")
    scene = PlanningScene(robot.body, robot.allowed.with_pairs(doc.allowed_pairs))
    for obj in doc.objects:
        scene.add_object(obj)
    scene.set_robot_state({k: v for k, v in doc.robot_state.items() if k in robot.body.tree.defaults})
    return scene, load_joint_goal_request(folder / f"request{index:04d}.yaml")


def joints(robot: BenchRobot, values: dict[str, float]) -> np.ndarray:
    """The arm's joint vector from a name -> value mapping."""
    return np.array([values[name] for name in robot.chain.joint_names])
