#!/usr/bin/env python3
"""From a fresh process to the first plan's result, against the same process's second plan (issue 37).

Each robot (MotionBenchMaker's UR5, Panda and Fetch) plans problem 1 of a set in a new Python process,
twice in a row (the second plan: a new scene and checker of the same problem, as a node's next request
makes), first with an empty cache folder (cold: everything built) and then with the folder that run left
(warm: what a user's second start meets). Reported per robot and cache: the process's time to the first
result (imports, robot, scene, checker, plan), the first plan call (its checker and the plan) and the
second, and their ratio.

    python bench/cold_start.py [--robot ur5 panda fetch] [--set cage] [--runs 3]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def child(robot_name: str, set_name: str) -> None:
    """One fresh process: the robot, the problem, two plan calls; one JSON line."""
    started = time.perf_counter()
    sys.path.insert(0, str(HERE))
    from mbm_common import joints, load_robot, problem

    from manipulation_framework.collision import CHECKERS
    from manipulation_framework.planning.motion_planner import MotionPlanner
    from manipulation_framework.planning.params import PlanningParams

    imported = time.perf_counter()
    robot = load_robot(robot_name)
    loaded = time.perf_counter()
    calls = []
    for _ in range(2):
        scene, request = problem(robot, set_name, 1)
        start, goal = joints(robot, request.start), joints(robot, request.goal)
        t0 = time.perf_counter()
        checker = CHECKERS.checker(robot.body, scene.snapshot(), robot.chain)
        result = MotionPlanner(checker, PlanningParams()).plan(start, goal[None])
        calls.append((time.perf_counter() - t0, result.code.name))
        if len(calls) == 1:
            first_result = time.perf_counter() - started
    print(
        "RESULT "
        + json.dumps(
            {
                "imports": imported - started,
                "robot": loaded - imported,
                "to_first_result": first_result,
                "first": calls[0][0],
                "second": calls[1][0],
                "codes": [c for _, c in calls],
            }
        )
    )


def run(robot: str, set_name: str, cache: Path) -> dict:
    """One child process with `cache` as its cache folder; its figures, with the process's own start."""
    env = dict(os.environ, MANIPULATION_FRAMEWORK_CACHE=str(cache))
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, __file__, "--child", robot, set_name], env=env, capture_output=True, text=True, timeout=1800
    )
    wall = time.perf_counter() - t0
    line = next((x for x in out.stdout.splitlines() if x.startswith("RESULT ")), None)
    if line is None:
        raise SystemExit(f"{robot}: the child failed:\n{out.stdout[-2000:]}\n{out.stderr[-4000:]}")
    data = json.loads(line[len("RESULT ") :])
    data["wall"] = wall
    return data


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robot", nargs="*", default=["ur5", "panda", "fetch"])
    parser.add_argument("--set", default="cage")
    parser.add_argument("--runs", type=int, default=3, help="warm runs per robot (one cold run first)")
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return 0
    rows = []
    print(
        f"{'robot':8} {'cache':5} {'to first result s':>18} {'first call ms':>14} {'second ms':>10} {'ratio':>7}  codes"
    )
    for robot in args.robot:
        with tempfile.TemporaryDirectory(prefix="mf_cold_") as folder:
            cache = Path(folder)
            for mode, runs in (("cold", 1), ("warm", args.runs)):
                got = [run(robot, args.set, cache) for _ in range(runs)]
                first = statistics.median(g["first"] for g in got)
                second = statistics.median(g["second"] for g in got)
                row = {
                    "robot": robot,
                    "cache": mode,
                    "runs": runs,
                    "to_first_result": statistics.median(g["to_first_result"] for g in got),
                    "first_ms": 1000 * first,
                    "second_ms": 1000 * second,
                    "ratio": first / second,
                    "codes": got[-1]["codes"],
                }
                rows.append(row)
                print(
                    f"{robot:8} {mode:5} {row['to_first_result']:18.2f} {row['first_ms']:14.1f} "
                    f"{row['second_ms']:10.1f} {row['ratio']:7.1f}  {','.join(row['codes'])}"
                )
    print("JSON " + json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
