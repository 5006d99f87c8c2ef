#!/usr/bin/env python3
"""Motion planning on MotionBenchMaker UR5 problems (BENCHMARKS.md section 3).

Per problem: plan from start to the joint goal with a 1 s budget; report raw planning time
and planning + simplification; re-check the final path densely (0.0025 rad) with the exact
checker and count a success only when that passes. Ours: MotionPlanner (CompiledRRTConnect,
RRT-Connect in C over the kernel's edge check, with a 0.6 rad range; edges sampled every
0.01 rad and refined 4 times near contact; shortcutting). Baseline in the same run: OMPL
RRTConnect with a plain python-fcl per-state checker and OMPL's own motion validator (0.02
rad) and simplifier. Writes one OMPL
benchmark log per set to bench/results/mbm_<set>.log.

Usage:  python bench/mbm_bench.py [--problems 100] [--sets table_pick box bookshelf_small]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from collision_bench import BroadphaseBaseline
from mbm_common import SETS, joints, load_ur5, problem, summary
from ompl import base as ob
from ompl import geometric as og
from ompl_log import PlannerRuns, write_log

from manipulation_framework.planning.motion_planner import MotionPlanner
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.planning.paths import densify, path_length
from manipulation_framework.scene.collision import CollisionChecker

BUDGET = 1.0
PLANNER = "CompiledRRTConnect"  # decision 46
RANGE = 0.6  # rad: our RRTConnect extension length (OMPL derives ~5.8 rad; decisions 18, 31, 42, 46)
RESOLUTION = 0.01  # rad: our edge samples (docs/decisions.md #25, #34) ...
REFINEMENT = 4  # ... halved 4 times around samples near contact (to 0.000625 rad)
DENSE_CHECK = 0.0025  # rad: the exact re-check that decides success, twice as dense as our edges
RESULTS = Path(__file__).resolve().parent / "results"


def densely_free(checker: CollisionChecker, path: np.ndarray, resolution: float = DENSE_CHECK) -> bool:
    """Every state on the path, sampled every `resolution` rad, is collision-free (FCL-exact)."""
    return bool(np.all(checker.valid_states(densify(path, resolution))))


def baseline_plan(robot, scene, start, goal):
    """OMPL RRTConnect + python-fcl per state; (solved, plan time, simplify time, path)."""
    check = BroadphaseBaseline(robot, scene)
    chain, dof = robot.chain, robot.chain.dof
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for i in range(dof):
        bounds.setLow(i, float(chain.lower[i]))
        bounds.setHigh(i, float(chain.upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: check.valid(np.array([s[i] for i in range(dof)])))
    si = ss.getSpaceInformation()
    extent = float(np.linalg.norm(chain.upper - chain.lower))
    si.setStateValidityCheckingResolution(0.02 / extent)
    s, g = space.allocState(), space.allocState()
    for i in range(dof):
        s[i], g[i] = float(start[i]), float(goal[i])
    ss.setStartAndGoalStates(s, g)
    ss.setPlanner(og.RRTConnect(si))
    t0 = time.perf_counter()
    solved = bool(ss.solve(BUDGET)) and ss.haveExactSolutionPath()
    plan_time = time.perf_counter() - t0
    if not solved:
        return False, plan_time, 0.0, None
    t0 = time.perf_counter()
    ss.simplifySolution(BUDGET)
    simplify_time = time.perf_counter() - t0
    p = ss.getSolutionPath()
    path = np.array([[p.getState(k)[i] for i in range(dof)] for k in range(p.getStateCount())])
    return True, plan_time, simplify_time, path


def length(path) -> float:
    return path_length(path) if path is not None else float("nan")


def run_set(robot, name: str, count: int, with_baseline: bool) -> dict:
    ours, base = PlannerRuns(f"{PLANNER}_ours"), PlannerRuns("geometric_RRTConnect_python_fcl_baseline")
    params = PlanningParams(
        planner_id=PLANNER,
        planning_time=BUDGET,
        planner_settings={"range": RANGE},
        longest_valid_segment=RESOLUTION,
        near_contact_refinement=REFINEMENT,
    )
    t_start = time.perf_counter()
    for index in range(1, count + 1):
        scene, request = problem(robot, name, index)
        start, goal = joints(robot, request.start), joints(robot, request.goal)
        checker = CollisionChecker(robot.body, scene.snapshot(), robot.chain)
        t0 = time.perf_counter()
        result = MotionPlanner(checker, params).plan(start, goal[None])
        total = time.perf_counter() - t0
        solved = bool(result)
        correct = solved and densely_free(CollisionChecker(robot.body, scene.snapshot(), robot.chain), result.path)
        ours.runs.append(
            {
                "time": total - result.simplify_time,
                "solved": solved,
                "simplification time": result.simplify_time,
                "solution length": result.length if solved else float("nan"),
                "correct solution": correct,
                "status": 0 if solved else 1,
            }
        )
        if with_baseline:
            ok, plan_time, simp, path = baseline_plan(robot, scene, start, goal)
            correct_b = ok and densely_free(CollisionChecker(robot.body, scene.snapshot(), robot.chain), path)
            base.runs.append(
                {
                    "time": plan_time,
                    "solved": ok,
                    "simplification time": simp,
                    "solution length": length(path),
                    "correct solution": correct_b,
                    "status": 0 if ok else 1,
                }
            )
    planners = [ours] + ([base] if with_baseline else [])
    RESULTS.mkdir(exist_ok=True)
    write_log(
        RESULTS / f"mbm_{name}.log",
        f"mbm_{name}_ur5",
        f"MotionBenchMaker UR5 {name}, {count} problems",
        BUDGET,
        planners,
        time.perf_counter() - t_start,
    )
    out = {"set": name, "problems": count}
    for planner in planners:
        runs = planner.runs
        ok = [r for r in runs if r["correct solution"]]
        key = "ours" if planner is ours else "baseline"
        out[key] = {
            "success_pct": 100.0 * len(ok) / len(runs),
            "unsolved": sum(not r["solved"] for r in runs),
            "failed_recheck": sum(r["solved"] and not r["correct solution"] for r in runs),
            "plan_s": summary([r["time"] for r in ok]) if ok else None,
            "plan_simplify_s": summary([r["time"] + r["simplification time"] for r in ok]) if ok else None,
            "length": summary([r["solution length"] for r in ok]) if ok else None,
        }
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=100)
    parser.add_argument("--sets", nargs="*", default=SETS)
    parser.add_argument("--no-baseline", action="store_true")
    args = parser.parse_args()
    robot = load_ur5()
    rows = []
    for name in args.sets:
        row = run_set(robot, name, args.problems, not args.no_baseline)
        rows.append(row)
        for key in ("ours", "baseline"):
            r = row.get(key)
            if not r:
                continue
            failures = f"(unsolved {r['unsolved']}, failed re-check {r['failed_recheck']})"
            if r["plan_s"] is None:
                print(f"  {name:16s} {key:8s} success {r['success_pct']:5.1f}% {failures}")
                continue
            ps, pss, ln = r["plan_s"], r["plan_simplify_s"], r["length"]
            print(
                f"  {name:16s} {key:8s} success {r['success_pct']:5.1f}%  plan median {1e3 * ps['median']:7.1f} ms "
                f"mean {1e3 * ps['mean']:7.1f} p95 {1e3 * ps['p95']:7.1f}  plan+simplify median "
                f"{1e3 * pss['median']:7.1f} p95 {1e3 * pss['p95']:7.1f}  length median {ln['median']:.2f}  {failures}"
            )
    print("JSON " + json.dumps({"bench": "mbm", "rows": rows}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
