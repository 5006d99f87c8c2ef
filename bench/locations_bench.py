#!/usr/bin/env python3
"""Locations Manager benchmark (issue 4): the first paper's cell of 100 objects x 8 grasps.

UR10 cell (config/cells/ur10/cell.yaml): 100 objects on a grid on the table, each with 8
top-down grasps (yaw every 45 deg), approach 10 cm and leave 15 cm above along the tool
axis: 800 locations. Measured in one run:
- add all 800 in one call (IK of 2,400 poses cached, index-paired), against the baseline of
  adding them one call per location;
- one full pick plan from a start near home: approach with best-grasp selection over all 800
  locations, then straight lines approach -> pose -> leave on the reached grasp; against the
  baseline of planning to one grasp chosen beforehand (its nearest solution).

Usage:  python bench/locations_bench.py [--repeats 5] [--plans 20]
Prints a table and one JSON line (prefix "JSON ").
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from mbm_common import summary  # noqa: E402  (bench/ is on the path when run as a script)

from manipulation_framework.locations.manager import LocationsManager  # noqa: E402
from manipulation_framework.model.geometry import Pose, matrix_to_pose, rpy_to_matrix, transform  # noqa: E402
from manipulation_framework.model.world_model import Location, Phase  # noqa: E402
from manipulation_framework.planning.params import PlanningParams  # noqa: E402
from manipulation_framework.robot.body import RobotBody  # noqa: E402
from manipulation_framework.robot.config import load_robot  # noqa: E402
from manipulation_framework.scene.acm import default_allowed  # noqa: E402
from manipulation_framework.scene.planning_scene import PlanningScene  # noqa: E402

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
GROUP = "manipulator"


def grasp_locations() -> list[Location]:
    """100 objects x 8 top-down grasps on the table (z = 0.8 m) in front of the robot."""
    out = []
    for i, (x, y) in enumerate((x, y) for x in np.linspace(0.45, 0.95, 10) for y in np.linspace(-0.5, 0.5, 10)):
        for k in range(8):
            rot = rpy_to_matrix(math.pi, 0.0, k * math.pi / 4)
            position, quat = matrix_to_pose(transform(rot, (x, y, 0.86)))
            pose = Pose(tuple(position), tuple(quat))
            out.append(Location(f"obj{i:03d}_g{k}", "world", pose, Pose((0, 0, -0.1)), Pose((0, 0, -0.15))))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--plans", type=int, default=20)
    args = parser.parse_args()
    robot = load_robot(ROOT / "config" / "cells" / "ur10" / "cell.yaml")
    body = RobotBody(robot.model)
    allowed = default_allowed(body, robot.urdf)
    params = PlanningParams(planning_time=1.0, random_seed=7)
    locations = grasp_locations()

    def fresh():
        return LocationsManager(PlanningScene(body, allowed), {GROUP: robot.group(GROUP)}, params)

    batch, one_by_one = [], []
    for _ in range(args.repeats):
        m = fresh()
        t0 = time.perf_counter()
        m.add_locations(locations)
        batch.append(time.perf_counter() - t0)
        m = fresh()
        t0 = time.perf_counter()
        for loc in locations:
            m.add_location(loc)
        one_by_one.append(time.perf_counter() - t0)
    manager = fresh()
    manager.add_locations(locations)
    names = manager.names()
    solutions = sum(len(manager.ik(n, GROUP).pose) for n in names)
    # untimed: the first plan of a process builds the robot's sphere trees (and loads its pair tables)
    manager.plan_to(GROUP, names[:1], Phase.APPROACH, HOME)
    rng = np.random.default_rng(3)
    full, approach_only, baseline, failures = [], [], [], 0
    for _ in range(args.plans):
        start = HOME + rng.uniform(-0.3, 0.3, 6)
        t0 = time.perf_counter()
        approach = manager.plan_to(GROUP, names, Phase.APPROACH, start)
        t1 = time.perf_counter()
        ok = bool(approach)
        if ok:
            end = approach.result.path[-1]
            down = manager.plan_to(GROUP, [approach.location], Phase.POSE, end, cartesian=True)
            up = down and manager.plan_to(GROUP, [approach.location], Phase.LEAVE, down.result.path[-1], cartesian=True)
            ok = bool(down) and bool(up)
        t2 = time.perf_counter()
        failures += not ok
        full.append(t2 - t0)
        approach_only.append(t1 - t0)
        chosen = names[int(rng.integers(len(names)))]
        t0 = time.perf_counter()
        manager.plan_to(GROUP, [chosen], Phase.APPROACH, start, solution=0)
        baseline.append(time.perf_counter() - t0)
    rows = {
        "locations": len(locations),
        "ik_solutions": solutions,
        "add_all_s": summary(batch),
        "add_one_by_one_s": summary(one_by_one),
        "add_ratio_median": float(np.median(one_by_one) / np.median(batch)),
        "pick_plan_s": summary(full),
        "approach_over_800_s": summary(approach_only),
        "baseline_one_grasp_s": summary(baseline),
        "pick_failures": failures,
    }
    print(
        f"  add 800 locations ({solutions} IK solutions): median {rows['add_all_s']['median'] * 1e3:7.1f} ms "
        f"p95 {rows['add_all_s']['p95'] * 1e3:7.1f}; "
        f"one by one median {rows['add_one_by_one_s']['median'] * 1e3:7.1f} ms "
        f"(x{rows['add_ratio_median']:.1f})"
    )
    print(
        f"  pick plan (approach best of 800 + 2 straight lines): median {rows['pick_plan_s']['median'] * 1e3:7.1f} ms "
        f"p95 {rows['pick_plan_s']['p95'] * 1e3:7.1f}; approach alone median "
        f"{rows['approach_over_800_s']['median'] * 1e3:7.1f}; baseline one preset grasp median "
        f"{rows['baseline_one_grasp_s']['median'] * 1e3:7.1f}; failures {failures}/{args.plans}"
    )
    print("JSON " + json.dumps({"bench": "locations", **rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
