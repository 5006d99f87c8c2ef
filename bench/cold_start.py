#!/usr/bin/env python3
"""From a fresh process to the first plan's result, against the same process's later plans (issue 37).

Each robot (MotionBenchMaker's UR5, Panda and Fetch) plans problem 1 of a set in a new Python process,
1 + LATER times in a row with the same seed (each later call: a new scene and checker of the same
problem, as a node's next request makes; "second" is their median). Three kinds of process: an empty
cache folder (cold: everything built); the folder that run left (warm: a script's second start); and
warm plus the warm-up a node does before it serves (node: its own scene's checker and FCL meshes,
`LocationsManager.warm_up`). Reported per robot and kind: the process's time to the first result
(imports, robot, warm-up, scene, checker, plan), the warm-up, the first plan call (its checker and the
plan), the later calls' median, and the ratio of the two.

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
#: plan calls after the first in each process; "second" is their median
LATER = 5


def child(robot_name: str, set_name: str, warm_up: bool) -> None:
    """One fresh process: the robot, the node's warm-up when `warm_up`, the problem, two plan calls;
    one JSON line."""
    started = time.perf_counter()
    sys.path.insert(0, str(HERE))
    from mbm_common import joints, load_robot, problem

    from manipulation_framework.collision import CHECKERS
    from manipulation_framework.planning.motion_planner import MotionPlanner
    from manipulation_framework.planning.params import PlanningParams
    from manipulation_framework.scene.planning_scene import PlanningScene

    imported = time.perf_counter()
    robot = load_robot(robot_name)
    loaded = time.perf_counter()
    if warm_up:  # what a node does before it serves (LocationsManager.warm_up): its own scene's checker
        CHECKERS.checker(robot.body, PlanningScene(robot.body, robot.allowed).snapshot(), robot.chain).warm()
    warmed = time.perf_counter()
    calls = []
    params = PlanningParams(random_seed=1)  # every call the same search: the calls differ in what they build
    for _ in range(1 + LATER):
        scene, request = problem(robot, set_name, 1)
        start, goal = joints(robot, request.start), joints(robot, request.goal)
        t0 = time.perf_counter()
        checker = CHECKERS.checker(robot.body, scene.snapshot(), robot.chain)
        result = MotionPlanner(checker, params).plan(start, goal[None])
        calls.append((time.perf_counter() - t0, result.code.name))
        if len(calls) == 1:
            first_result = time.perf_counter() - started
    print(
        "RESULT "
        + json.dumps(
            {
                "imports": imported - started,
                "robot": loaded - imported,
                "warm_up": warmed - loaded,
                "to_first_result": first_result,
                "first": calls[0][0],
                "second": statistics.median(t for t, _ in calls[1:]),
                "codes": [c for _, c in calls],
            }
        )
    )


def run(robot: str, set_name: str, cache: Path, warm_up: bool = False) -> dict:
    """One child process with `cache` as its cache folder; its figures, with the process's own start."""
    env = dict(os.environ, MANIPULATION_FRAMEWORK_CACHE=str(cache))
    t0 = time.perf_counter()
    command = [sys.executable, __file__, "--child", robot, set_name] + (["--warm-up"] if warm_up else [])
    out = subprocess.run(command, env=env, capture_output=True, text=True, timeout=1800)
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
    parser.add_argument("--warm-up", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child, args.warm_up)
        return 0
    rows = []
    print(
        f"{'robot':8} {'cache':6} {'to first result s':>18} {'warm-up s':>10} {'first call ms':>14} {'second ms':>10} "
        f"{'ratio':>7}  codes"
    )
    for robot in args.robot:
        with tempfile.TemporaryDirectory(prefix="mf_cold_") as folder:
            cache = Path(folder)
            # warm: a script's process on a warm cache; node: a node's, which warms its groups before it serves
            for mode, runs in (("cold", 1), ("warm", args.runs), ("node", args.runs)):
                got = [run(robot, args.set, cache, warm_up=mode == "node") for _ in range(runs)]
                first = statistics.median(g["first"] for g in got)
                second = statistics.median(g["second"] for g in got)
                row = {
                    "robot": robot,
                    "cache": mode,
                    "runs": runs,
                    "to_first_result": statistics.median(g["to_first_result"] for g in got),
                    "warm_up": statistics.median(g["warm_up"] for g in got),
                    "first_ms": 1000 * first,
                    "second_ms": 1000 * second,
                    "ratio": first / second,
                    "codes": got[-1]["codes"],
                }
                rows.append(row)
                print(
                    f"{robot:8} {mode:6} {row['to_first_result']:18.2f} {row['warm_up']:10.2f} {row['first_ms']:14.1f} "
                    f"{row['second_ms']:10.1f} {row['ratio']:7.1f}  {','.join(row['codes'])}"
                )
    print("JSON " + json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
