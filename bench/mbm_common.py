"""MotionBenchMaker problems (UR5, Panda, Fetch) for the benches: robot, scenes and requests from .cache/vamp."""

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
from manipulation_framework.robot.urdf_model import RobotModel, parse_urdf  # noqa: E402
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


@dataclass(frozen=True)
class RobotSpec:
    """A benchmark robot: whose problems and URDF it uses, its chain, and what it adds to the URDF."""

    problems: str  # the MotionBenchMaker robot whose problems (and URDF) it takes
    base: str
    tip: str
    addition: str = ""  # URDF elements added to that robot's
    fixed: tuple[tuple[str, float], ...] = ()  # joints the problems do not name, and their value


#: the Panda on a torso lift (a prismatic joint under its base, +-0.3 m, at 0 in every problem):
#: mixed units, 8 joints, on the Panda's problems
LIFT = """
  <link name="lift_base"/>
  <joint name="torso_lift" type="prismatic">
    <parent link="lift_base"/>
    <child link="panda_link0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="0.3" effort="1000" velocity="0.3"/>
  </joint>
"""
ROBOTS = {
    "ur5": RobotSpec("ur5", "base_link", "ee_link"),
    "panda": RobotSpec("panda", "panda_link0", "panda_hand"),
    "panda_lift": RobotSpec("panda", "lift_base", "panda_hand", LIFT, (("torso_lift", 0.0),)),
    # the Fetch arm on its torso (a prismatic joint, 0-0.4 m): a robot the bench was never tuned for
    "fetch": RobotSpec("fetch", "base_link", "wrist_roll_link"),
}


@dataclass
class BenchRobot:
    """A MotionBenchMaker robot (the UR5 + Robotiq 85, or the Panda, alone or on a lift) and its arm chain."""

    name: str
    model: RobotModel
    body: RobotBody
    allowed: AllowedCollisions
    chain: KinematicChain
    problems: str  # whose problems it solves
    fixed: dict[str, float]  # joints the problems do not name, and their value


def load_robot(name: str = "ur5") -> BenchRobot:
    """A benchmark robot (run `make bench` first: it fetches the problems)."""
    spec = ROBOTS[name]
    folder = RESOURCES / spec.problems
    if not (folder / "problems").is_dir():
        raise SystemExit(f"{folder}/problems is missing: run `bash tools/fetch_mbm.sh` (make bench does)")
    urdf = (folder / f"{spec.problems}.urdf").read_text().replace("</robot>", spec.addition + "</robot>")
    model = parse_urdf(urdf, base_dir=folder, packages={"meshes": str(folder / "meshes")})
    body = RobotBody(model)
    allowed = default_allowed(body, urdf, srdf=folder / f"{spec.problems}.srdf", samples=2000)
    chain = KinematicChain(model, spec.base, spec.tip)
    return BenchRobot(name, model, body, allowed, chain, spec.problems, dict(spec.fixed))


def load_ur5() -> BenchRobot:
    """The UR5 benchmark robot."""
    return load_robot("ur5")


def problem(robot: BenchRobot, name: str, index: int) -> tuple[PlanningScene, JointGoalRequest]:
    """Scene and request `index` (1-based) of set `name`."""
    folder = RESOURCES / robot.problems / "problems" / f"{name}_{robot.problems}"
    doc = load_planning_scene(folder / f"scene{index:04d}.yaml")
    scene = PlanningScene(robot.body, robot.allowed.with_pairs(doc.allowed_pairs))
    for obj in doc.objects:
        scene.add_object(obj)
    scene.set_robot_state({k: v for k, v in doc.robot_state.items() if k in robot.body.tree.defaults})
    return scene, load_joint_goal_request(folder / f"request{index:04d}.yaml")


def joints(robot: BenchRobot, values: dict[str, float]) -> np.ndarray:
    """The arm's joint vector from a name -> value mapping."""
    return np.array([values[name] if name in values else robot.fixed[name] for name in robot.chain.joint_names])
