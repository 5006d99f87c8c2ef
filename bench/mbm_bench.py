#!/usr/bin/env python3
"""Motion planning on MotionBenchMaker problems, UR5, Panda and Fetch (BENCHMARKS.md section 3).

Per problem: plan from start to the joint goal with a 1 s budget; report raw planning time
and planning + simplification; re-check the final path and its timed trajectory densely (0.001
rad) with the exact checker and count a success only when both pass (a colliding return is
counted apart from a timeout). A problem whose start or goal the exact checker finds in
collision is invalid: MotionBenchMaker made it with another robot model (VAMP's spheres; the
Fetch's SRDF also names one pair with a typo, so it is checked), and MoveIt would refuse it as
we do. Such problems are not planned; each row reports them apart (which state, which pairs)
and its success rates count the valid problems only. Ours is timed as a `plan` call costs: the
checker (`CHECKERS`: a new scene builds one), the search, the simplification, the timing and its
re-check, reported apart ("checker", "plan", "plan+simplify", "timing", "re-check") and together
("call").
Ours: MotionPlanner with the framework's defaults, `PlanningParams()` (CompiledRRTConnect,
RRT-Connect in C over the kernel's edge check, 0.9 rad range with dynamic domains, decision 110;
edges sampled every 0.01 rad and refined 4 times near contact; shortcutting), then what PlanningContext adds before it
returns a trajectory: time-optimal timing along the path's blended edges and the certified
check of the waypoints on its blends (timed apart: "timing" and "re-check"). In the same run:
the search before decision 110 ("no_domains": range 0.6, no dynamic domains), before decision 112
("eager": every tree edge checked whole at once), the defaults before
issue 11 ("old_defaults": OMPL RRTConnect, 0.02 rad, 3 halvings) and the baseline, OMPL RRTConnect
with a plain python-fcl per-state checker and OMPL's own motion validator (0.02 rad) and
simplifier. Writes one OMPL benchmark log per robot and set to bench/results/mbm_<robot>_<set>.log.

Usage:  python bench/mbm_bench.py [--robot ur5 panda fetch] [--problems 100] [--sets table_pick ...]
                                  [--configs ours eager no_domains old_defaults] [--no-baseline] [--busy 1]
(`--busy N`: N CPU-bound processes run beside the bench.)
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from collections import Counter
from pathlib import Path

import numpy as np
from collision_bench import BroadphaseBaseline
from mbm_common import ALL_SETS, ROBOTS, joints, load_robot, problem, summary
from ompl import base as ob
from ompl import geometric as og
from ompl_log import PlannerRuns, write_log

from manipulation_framework.collision import CHECKERS, CollisionChecker
from manipulation_framework.planning.motion_planner import MotionPlanner
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.planning.paths import densify, path_length
from manipulation_framework.planning.time_parameterization import (
    certified_time_optimal,
    rest_to_rest,
    trajectory_edges,
)

BUDGET = 1.0
#: the configurations compared (decision 48: the defaults are the configuration this bench proved)
CONFIGS = {
    "ours": PlanningParams(planning_time=BUDGET),  # PlanningParams() itself: its budget is 1 s
    # the search before decision 110: range 0.6, no dynamic domains
    "no_domains": PlanningParams(planning_time=BUDGET, planner_settings={"range": 0.6, "dd_radius": 0.0}),
    # the search before decision 112: every edge of the trees checked whole at once
    "eager": PlanningParams(planning_time=BUDGET, planner_settings={"lazy": False}),
    "old_defaults": PlanningParams(
        planner_id="RRTConnect", planning_time=BUDGET, longest_valid_segment=0.02, near_contact_refinement=3
    ),
}
DENSE_CHECK = 0.001  # rad: the exact re-check that decides success (BENCHMARKS.md: <= 0.001 rad)
RESULTS = Path(__file__).resolve().parent / "results"


def densely_free(checker: CollisionChecker, path: np.ndarray, resolution: float = DENSE_CHECK) -> bool:
    """Every state on the path, sampled every `resolution` rad, is collision-free (FCL-exact)."""
    return bool(np.all(checker.valid_states(densify(path, resolution))))


def invalid_states(checker: CollisionChecker, start: np.ndarray, goal: np.ndarray) -> dict[str, list[str]]:
    """The problem's start and goal that the exact checker finds in collision, each with its
    colliding pairs ("link-other"); empty when both are free (a valid problem)."""
    return {
        name: [f"{c.a}-{c.b}" for c in checker.contacts(q)]
        for name, q in (("start", start), ("goal", goal))
        if not checker.is_valid(q)
    }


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


def trajectory_check(robot, checker: CollisionChecker, params: PlanningParams, path: np.ndarray):
    """What PlanningContext.parameterize spends after the path: (seconds timing, seconds certifying
    the corners' blends, the trajectory)."""
    vmax = np.where(np.isfinite(robot.chain.velocity_limits), robot.chain.velocity_limits, 1.0)
    amax = np.full(robot.chain.dof, params.default_acceleration_limit)
    edges = trajectory_edges(checker, params)
    checking = [0.0]

    def free(states: np.ndarray) -> bool:
        t0 = time.perf_counter()
        try:
            return edges.path(states)
        finally:
            checking[0] += time.perf_counter() - t0

    t0 = time.perf_counter()
    try:
        timed = certified_time_optimal(
            path, robot.chain.joint_names, vmax, amax, params.trajectory_sample_time, params.path_tolerance, free
        )
    finally:
        edges.close()
    if timed is None:
        timed = rest_to_rest(path, robot.chain.joint_names, vmax, amax, params.trajectory_sample_time)
    return time.perf_counter() - t0 - checking[0], checking[0], timed


def run_set(robot, name: str, count: int, configs: list[str], with_baseline: bool) -> dict:
    """Every config (and the baseline) on the set's first `count` problems; its summary row."""
    runs = {key: PlannerRuns(f"{CONFIGS[key].planner_id}_{key}") for key in configs}
    base = PlannerRuns("geometric_RRTConnect_python_fcl_baseline")
    invalid: list[dict] = []
    t_start = time.perf_counter()
    for index in range(1, count + 1):
        scene, request = problem(robot, name, index)
        start, goal = joints(robot, request.start), joints(robot, request.goal)
        colliding = invalid_states(CollisionChecker(robot.body, scene.snapshot(), robot.chain), start, goal)
        if colliding:
            invalid.append({"problem": index, "in_collision": colliding})
            continue
        for key in configs:
            params = CONFIGS[key]
            t0 = time.perf_counter()
            checker = CHECKERS.checker(robot.body, scene.snapshot(), robot.chain)
            t_checker = time.perf_counter() - t0
            result = MotionPlanner(checker, params).plan(start, goal[None])
            total = time.perf_counter() - t0 - t_checker
            solved = bool(result)
            timing, check, timed = trajectory_check(robot, checker, params, result.path) if solved else (np.nan,) * 3
            call = time.perf_counter() - t0
            verifier = CollisionChecker(robot.body, scene.snapshot(), robot.chain)
            # what executes must be free too: the trajectory's waypoints, straight between each two
            correct = solved and densely_free(verifier, result.path) and densely_free(verifier, timed.positions)
            runs[key].runs.append(
                {
                    "time": total - result.simplify_time,
                    "solved": solved,
                    "simplification time": result.simplify_time,
                    "timing time": timing,
                    "trajectory check time": check,
                    "checker time": t_checker,
                    "call time": call,
                    "solution length": result.length if solved else float("nan"),
                    "correct solution": correct,
                    "status": 0 if solved else 1,
                    "code": result.code.name,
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
    planners = list(runs.values()) + ([base] if with_baseline else [])
    RESULTS.mkdir(exist_ok=True)
    write_log(
        RESULTS / f"mbm_{robot.name}_{name}.log",
        f"mbm_{name}_{robot.name}",
        f"MotionBenchMaker {robot.name} {name}, {count - len(invalid)} valid problems of {count}",
        BUDGET,
        planners,
        time.perf_counter() - t_start,
    )
    out = {
        "robot": robot.name,
        "set": name,
        "problems": count,
        "valid_problems": count - len(invalid),
        "invalid": invalid,
    }
    labelled = [(key, runs[key]) for key in configs] + ([("baseline", base)] if with_baseline else [])
    for key, planner in labelled:
        ok = [r for r in planner.runs if r["correct solution"]]
        checks = [r["trajectory check time"] for r in ok if "trajectory check time" in r]
        timings = [r["timing time"] for r in ok if "timing time" in r]
        out[key] = {
            "success_pct": 100.0 * len(ok) / len(planner.runs) if planner.runs else float("nan"),
            "unsolved": sum(not r["solved"] for r in planner.runs),
            "unsolved_codes": dict(Counter(r.get("code", "FAILED") for r in planner.runs if not r["solved"])),
            "failed_recheck": sum(r["solved"] and not r["correct solution"] for r in planner.runs),
            "plan_s": summary([r["time"] for r in ok]) if ok else None,
            "plan_simplify_s": summary([r["time"] + r["simplification time"] for r in ok]) if ok else None,
            "timing_s": summary(timings) if timings else None,
            "trajectory_check_s": summary(checks) if checks else None,
            "length": summary([r["solution length"] for r in ok]) if ok else None,
        }
        if ok and "call time" in ok[0]:
            out[key]["checker_s"] = summary([r["checker time"] for r in ok])
            out[key]["call_s"] = summary([r["call time"] for r in ok])
    return out


def _busy() -> None:
    while True:
        pass


def print_row(row: dict, keys: list[str]) -> None:
    """One line per config of a set's row."""
    name = f"{row['robot']} {row['set']}"
    if row.get("invalid"):
        shown = "; ".join(
            f"{p['problem']} {state} {', '.join(pairs)}"
            for p in row["invalid"]
            for state, pairs in p["in_collision"].items()
        )
        print(f"  {name:22s} invalid problems {len(row['invalid'])} of {row['problems']} (not counted): {shown}")
    for key in keys:
        r = row.get(key)
        if not r:
            continue
        codes = ", ".join(f"{code} {n}" for code, n in sorted(r["unsolved_codes"].items()))
        failures = f"(unsolved {r['unsolved']}{': ' + codes if codes else ''}; colliding returns {r['failed_recheck']})"
        if r["plan_s"] is None:
            print(f"  {name:22s} {key:12s} success {r['success_pct']:5.1f}% {failures}")
            continue
        ps, pss, ln = r["plan_s"], r["plan_simplify_s"], r["length"]
        tc, tt = r["trajectory_check_s"], r["timing_s"]
        check = (
            f"  timing median {1e3 * tt['median']:5.1f}, re-check median {1e3 * tc['median']:5.1f} p95 "
            f"{1e3 * tc['p95']:5.1f}"
            if tc
            else ""
        )
        call = ""
        if "call_s" in r:
            call = (
                f"  checker median {1e3 * r['checker_s']['median']:5.1f}  call median "
                f"{1e3 * r['call_s']['median']:6.1f} p95 {1e3 * r['call_s']['p95']:6.1f}"
            )
        print(
            f"  {name:22s} {key:12s} success {r['success_pct']:5.1f}%  plan median {1e3 * ps['median']:7.1f} ms "
            f"p95 {1e3 * ps['p95']:7.1f}  plan+simplify median {1e3 * pss['median']:7.1f} p95 "
            f"{1e3 * pss['p95']:7.1f}{check}{call}  length median {ln['median']:.2f}  {failures}"
        )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", nargs="*", default=["ur5"], choices=list(ROBOTS))
    parser.add_argument("--problems", type=int, default=100)
    parser.add_argument("--sets", nargs="*", default=ALL_SETS)
    parser.add_argument("--configs", nargs="*", default=list(CONFIGS), choices=list(CONFIGS))
    parser.add_argument("--no-baseline", action="store_true")
    parser.add_argument("--busy", type=int, default=0, help="CPU-bound processes to run beside the bench")
    args = parser.parse_args()
    busy = [multiprocessing.Process(target=_busy, daemon=True) for _ in range(args.busy)]
    for process in busy:
        process.start()
    rows = []
    try:
        for robot_name in args.robot:
            robot = load_robot(robot_name)
            # as the planning node at start: the robot's pair tables loaded (or built) before any plan
            CollisionChecker(robot.body, problem(robot, args.sets[0], 1)[0].snapshot(), robot.chain)
            for name in args.sets:
                row = run_set(robot, name, args.problems, args.configs, not args.no_baseline)
                rows.append(row)
                print_row(row, [*args.configs, "baseline"])
    finally:
        for process in busy:
            process.terminate()
    print("JSON " + json.dumps({"bench": "mbm", "busy": args.busy, "rows": rows}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
