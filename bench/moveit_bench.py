#!/usr/bin/env python3
"""The cost of MoveIt's message shape (issue 36): the same problems planned through MoveIt's
/plan_kinematic_path (moveit_msgs/GetMotionPlan) and through our own /planning_server/plan, alternately,
in one run, on planning_server.launch's UR10 cell (its own master). Each problem is a start and a joint
goal, both collision-free, drawn at random; each call is timed from the client (request to answer).

Usage:  python bench/moveit_bench.py [--problems 100]
Prints a table and one JSON line (prefix "JSON ").
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
from ros_launch import ROOT, launched, summary

sys.path.append(str(ROOT / "src"))  # after the catkin devel space, which adds the messages

from manipulation_framework.collision import CollisionChecker  # noqa: E402
from manipulation_framework.robot.config import load_robot  # noqa: E402
from manipulation_framework.scene.planning_scene import PlanningScene  # noqa: E402

CELL = ROOT / "config" / "cells" / "ur10" / "cell.yaml"
GROUP = "manipulator"


def problems(count: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Pairs of collision-free configurations of the cell (its robot alone, as the node starts)."""
    robot = load_robot(CELL)
    group = robot.group(GROUP)
    scene = PlanningScene.of_cell(robot)  # the ACM the node makes (2,000 samples)
    checker = CollisionChecker(scene.body, scene.snapshot(), group.chain)
    rng = np.random.default_rng(seed)
    out: list[np.ndarray] = []
    while len(out) < 2 * count:
        q = group.preferred + rng.uniform(-1.2, 1.2, group.dof)
        if group.chain.within_limits(q) and checker.is_valid(q):
            out.append(q)
    return [(out[2 * k], out[2 * k + 1]) for k in range(count)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--problems", type=int, default=100)
    args = parser.parse_args()
    pairs = problems(args.problems)
    with launched("planning_server.launch", "moveit_bench.log"):
        import rospy
        from moveit_msgs.msg import Constraints, JointConstraint, MotionPlanRequest, MoveItErrorCodes
        from moveit_msgs.srv import GetMotionPlan

        from manipulation_framework.msg import ErrorCodes
        from manipulation_framework.srv import Plan, PlanRequest

        rospy.init_node("moveit_bench", anonymous=True)
        for name in ("/plan_kinematic_path", "/planning_server/plan"):
            rospy.wait_for_service(name, timeout=180.0)
        moveit = rospy.ServiceProxy("/plan_kinematic_path", GetMotionPlan, persistent=True)
        ours = rospy.ServiceProxy("/planning_server/plan", Plan, persistent=True)
        names = load_robot(CELL).group(GROUP).joint_names
        times: dict[str, list[float]] = {"plan_kinematic_path": [], "plan": []}
        solved = dict.fromkeys(times, 0)
        for start, goal in pairs:
            request = MotionPlanRequest(group_name=GROUP)
            request.start_state.joint_state.name, request.start_state.joint_state.position = names, start.tolist()
            request.goal_constraints = [
                Constraints(
                    joint_constraints=[
                        JointConstraint(joint_name=n, position=v, tolerance_above=1e-4, tolerance_below=1e-4, weight=1)
                        for n, v in zip(names, goal.tolist())
                    ]
                )
            ]
            t0 = time.perf_counter()
            answer = moveit(request).motion_plan_response
            times["plan_kinematic_path"].append(time.perf_counter() - t0)
            solved["plan_kinematic_path"] += answer.error_code.val == MoveItErrorCodes.SUCCESS
            t0 = time.perf_counter()
            answer = ours(PlanRequest(group=GROUP, joint_goal=goal.tolist(), start=start.tolist(), solution=-1))
            times["plan"].append(time.perf_counter() - t0)
            solved["plan"] += answer.code.val == ErrorCodes.SUCCESS
    print(f"{'service':<22} {'solved':>7} {'median ms':>10} {'p95 ms':>8}")
    out = {}
    for name, values in times.items():
        s = summary([1000 * v for v in values])
        out[name] = {"solved": solved[name], "problems": len(values), **s}
        print(f"{name:<22} {solved[name]:>4}/{len(values):<3} {s['median']:>9.1f} {s['p95']:>8.1f}")
    ratio = out["plan_kinematic_path"]["median"] / out["plan"]["median"]
    print(f"plan_kinematic_path / plan (medians): {ratio:.2f}")
    print("JSON " + json.dumps({"services": out, "ratio_of_medians": ratio}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
