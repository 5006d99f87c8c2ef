"""MotionBenchMaker UR5 problems for the benches: robot, scenes and requests from .cache/vamp."""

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

UR5 = ROOT / ".cache" / "vamp" / "vamp_planner-0.6.4" / "resources" / "ur5"
SETS = ["table_pick", "box", "bookshelf_small"]


@dataclass
class Ur5:
    """The MotionBenchMaker UR5 + Robotiq 85 and its arm chain."""

    model: RobotModel
    body: RobotBody
    allowed: AllowedCollisions
    chain: KinematicChain


def load_ur5() -> Ur5:
    """The benchmark robot (run `make bench` first: it fetches the problems)."""
    if not (UR5 / "problems").is_dir():
        raise SystemExit(f"{UR5}/problems is missing: run `bash tools/fetch_mbm.sh` (make bench does)")
    model = load_urdf(str(UR5 / "ur5.urdf"), packages={"meshes": str(UR5 / "meshes")})
    body = RobotBody(model)
    allowed = default_allowed(body, (UR5 / "ur5.urdf").read_text(), srdf=UR5 / "ur5.srdf", samples=2000)
    return Ur5(model, body, allowed, KinematicChain(model, "base_link", "ee_link"))


def problem(robot: Ur5, name: str, index: int) -> tuple[PlanningScene, JointGoalRequest]:
    """Scene and request `index` (1-based) of set `name`."""
    folder = UR5 / "problems" / f"{name}_ur5"
    doc = load_planning_scene(folder / f"scene{index:04d}.yaml")
    scene = PlanningScene(robot.body, robot.allowed.with_pairs(doc.allowed_pairs))
    for obj in doc.objects:
        scene.add_object(obj)
    scene.set_robot_state({k: v for k, v in doc.robot_state.items() if k in robot.body.tree.defaults})
    return scene, load_joint_goal_request(folder / f"request{index:04d}.yaml")


def joints(robot: Ur5, values: dict[str, float]) -> np.ndarray:
    """The arm's joint vector from a name -> value mapping."""
    return np.array([values[name] for name in robot.chain.joint_names])
