#!/usr/bin/env python3
"""IK benchmark, TRAC-IK protocol (../shared/BENCHMARKS.md section 1), plus the UR10 batch case.

N random configurations within limits -> FK -> target; each solver gets the target with the
seed at the middle of the limits, a 5 ms budget and a 1e-5 tolerance. A solve counts as a
success only when a returned configuration is within limits and every component of the 6-D
error twist (KDL's diff, the tolerance TRAC-IK and KDL apply) is below 1e-5, checked outside
the timed region. Mean time includes failures.

Usage:  python bench/ik_bench.py [--samples 10000] [--batch 2400] [--repeats 20]
Prints a table and one JSON line (prefix "JSON ").
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

import numpy as np
import PyKDL as kdl

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from manipulation_framework.model.geometry import matrix_to_pose  # noqa: E402
from manipulation_framework.robot.chain import KinematicChain  # noqa: E402
from manipulation_framework.robot.ik import select_solver  # noqa: E402
from manipulation_framework.robot.kdl import frame_from_matrix, jnt_array, to_kdl_chain, to_numpy  # noqa: E402
from manipulation_framework.robot.resources import resolve_uri  # noqa: E402
from manipulation_framework.robot.urdf_model import load_urdf  # noqa: E402

TOLERANCE = 1e-5
BUDGET = 0.005
ROBOTS = {
    "UR10": ("package://example-robot-data/robots/ur_description/urdf/ur10_robot.urdf", "base_link", "tool0"),
    "Panda": ("package://example-robot-data/robots/panda_description/urdf/panda.urdf", "panda_link0", "panda_link8"),
}


def ours(name: str, max_solutions: int):
    def make(chain, urdf_text, model):
        solver = select_solver(name, chain)
        return lambda target, seed: solver.solve(target, seed, max_solutions, BUDGET)

    return make


def kdl_nr_jl(chain, urdf_text, model):
    """PyKDL ChainIkSolverPos_NR_JL (MoveIt's default family), random restarts until the budget."""
    kchain = to_kdl_chain(chain)
    fk = kdl.ChainFkSolverPos_recursive(kchain)
    vel = kdl.ChainIkSolverVel_pinv(kchain)
    solver = kdl.ChainIkSolverPos_NR_JL(kchain, jnt_array(chain.lower), jnt_array(chain.upper), fk, vel, 100, TOLERANCE)
    out = kdl.JntArray(chain.dof)
    rng = np.random.default_rng(7)

    def solve(target, seed, _inputs=(kchain, fk, vel)):  # KDL solvers hold references: keep them alive
        goal = frame_from_matrix(target)
        deadline = time.perf_counter() + BUDGET
        start = seed
        while True:
            if solver.CartToJnt(jnt_array(start), goal, out) >= 0:
                return [to_numpy(out)]
            if time.perf_counter() >= deadline:
                return []
            start = chain.random_configurations(1, rng)[0]

    return solve


def trac_ik(chain, urdf_text, model):
    import pytracik

    # pytracik reads <safety_controller> soft limits as 0 (the Panda's joints would all be [0, 0]);
    # the Panda's soft limits equal its hard limits, so TRAC-IK gets the URDF without them.
    urdf_text = re.sub(r"<safety_controller[^>]*/>", "", urdf_text)
    solver = pytracik.TRAC_IK(chain.base, chain.tip, urdf_text, BUDGET, TOLERANCE, pytracik.SolveType.Speed)

    def solve(target, seed):
        p, q = matrix_to_pose(target)
        out = pytracik.ik(solver, seed, p[0], p[1], p[2], q[0], q[1], q[2], q[3])
        return [out[1:]] if out[0] >= 0 else []

    return solve


def ur_analytic_ik(chain, urdf_text, model):
    """The C++ ur-analytic-ik comparator; its frame is the REP-199 `base` link."""
    import ur_analytic_ik as uai

    to_base = np.linalg.inv(model.fixed_transform(chain.base, "base"))
    q = chain.random_configurations(50, np.random.default_rng(3))
    mismatch = max(np.abs(uai.ur10.forward_kinematics(*c) - to_base @ chain.fk(c)).max() for c in q)
    if mismatch > 1e-9:
        raise RuntimeError(f"ur-analytic-ik's UR10 differs from the URDF by {mismatch:.2e}")

    def solve(target, seed):
        return list(uai.ur10.inverse_kinematics(np.ascontiguousarray(to_base @ target)))

    return solve


SOLVERS = {
    "UR10": [
        ("ours ur_analytic (all solutions)", ours("ur_analytic", 8)),
        ("ours ur_analytic (first solution)", ours("ur_analytic", 1)),
        ("ours kdl_numeric", ours("kdl_numeric", 1)),
        ("PyKDL NR_JL", kdl_nr_jl),
        ("TRAC-IK (pytracik)", trac_ik),
        ("ur-analytic-ik C++ (all)", ur_analytic_ik),
    ],
    "Panda": [
        ("ours kdl_numeric", ours("kdl_numeric", 1)),
        ("PyKDL NR_JL", kdl_nr_jl),
        ("TRAC-IK (pytracik)", trac_ik),
    ],
}


def succeeded(chain, solutions, target, wrap_limits: bool) -> bool:
    for q in solutions:
        q = np.asarray(q, dtype=float)
        if wrap_limits:  # the C++ comparator returns angles in (-pi, pi]; the URDF allows +-2pi there
            q = chain.nearest_within_limits(q, q)
            if q is None:
                continue
        if not chain.within_limits(q):
            continue
        twist = kdl.diff(frame_from_matrix(chain.fk(q)), frame_from_matrix(target))
        if max(abs(twist[i]) for i in range(6)) < TOLERANCE:
            return True
    return False


def run_protocol(robot: str, samples: int) -> list[dict]:
    uri, base, tip = ROBOTS[robot]
    model = load_urdf(uri)
    chain = KinematicChain(model, base, tip)
    urdf_text = resolve_uri(uri).read_text()
    rng = np.random.default_rng(2024)
    targets = chain.fk(chain.random_configurations(samples, rng))
    seed = chain.middle_configuration()
    rows = []
    for label, factory in SOLVERS[robot]:
        try:
            solve = factory(chain, urdf_text, model)
        except (ImportError, RuntimeError) as exc:
            print(f"  {robot} {label}: skipped ({exc})")
            continue
        times = np.empty(samples)
        ok = 0
        for i, target in enumerate(targets):
            t0 = time.perf_counter()
            sols = solve(target, seed)
            times[i] = time.perf_counter() - t0
            ok += succeeded(chain, sols, target, wrap_limits="C++" in label)
        rows.append(
            {
                "robot": robot,
                "solver": label,
                "samples": samples,
                "success_pct": 100.0 * ok / samples,
                "mean_ms": 1e3 * times.mean(),
                "median_ms": 1e3 * float(np.median(times)),
                "p95_ms": 1e3 * float(np.percentile(times, 95)),
            }
        )
        r = rows[-1]
        print(
            f"  {robot:6s} {label:34s} {r['success_pct']:7.2f}% mean {r['mean_ms']:8.4f} ms  "
            f"median {r['median_ms']:8.4f}  p95 {r['p95_ms']:8.4f}"
        )
    return rows


def run_batch(count: int, repeats: int) -> dict:
    uri, base, tip = ROBOTS["UR10"]
    chain = KinematicChain(load_urdf(uri), base, tip)
    solver = select_solver("ur_analytic", chain)
    targets = chain.fk(chain.random_configurations(count, np.random.default_rng(5)))
    seed = chain.middle_configuration()
    batch, loop = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = solver.solve_batch(targets, seed, 8, 0.0)
        batch.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for target in targets:  # baseline: the same solver, one pose per call
            solver.solve(target, seed, 8, 0.0)
        loop.append(time.perf_counter() - t0)
    solutions = sum(len(r) for r in result)
    batch_ms, loop_ms = 1e3 * np.array(batch), 1e3 * np.array(loop)
    out = {
        "poses": count,
        "solutions": solutions,
        "batch_median_ms": float(np.median(batch_ms)),
        "batch_p95_ms": float(np.percentile(batch_ms, 95)),
        "loop_median_ms": float(np.median(loop_ms)),
        "loop_p95_ms": float(np.percentile(loop_ms, 95)),
        "speedup_median": float(np.median(loop_ms) / np.median(batch_ms)),
    }
    print(
        f"  UR10 batch of {count} poses, all solutions ({solutions}): median {out['batch_median_ms']:.2f} ms, "
        f"p95 {out['batch_p95_ms']:.2f} ms; per-pose loop baseline median {out['loop_median_ms']:.2f} ms "
        f"(x{out['speedup_median']:.1f})"
    )
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10000)
    parser.add_argument("--batch", type=int, default=2400)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--robots", nargs="*", default=list(ROBOTS))
    args = parser.parse_args()
    print(f"IK benchmark: {args.samples} targets per robot, tolerance {TOLERANCE}, budget {BUDGET * 1e3:.0f} ms")
    rows = [row for robot in args.robots for row in run_protocol(robot, args.samples)]
    batch = run_batch(args.batch, args.repeats)
    print("JSON " + json.dumps({"bench": "ik", "protocol": rows, "batch": batch}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
