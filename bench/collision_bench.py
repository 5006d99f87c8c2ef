#!/usr/bin/env python3
"""Collision-checking throughput on MotionBenchMaker UR5 scenes (BENCHMARKS.md section 2).

Per scene: edges between random collision-free states, sampled as the planner's edge check
does (0.02 rad); states/s for our checker (sphere levels + FCL) one edge batch at a time,
all states as one batch, and the
baseline, one python-fcl broadphase query per state (each robot link against a
DynamicAABBTree manager of the world, then the self pairs the ACM checks), in one run.
Our answers and the baseline's are compared state by state.

Usage:  python bench/collision_bench.py [--edges 40] [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import time

import fcl
import numpy as np
from mbm_common import SETS, load_ur5, problem, summary

from manipulation_framework.collision import CollisionChecker
from manipulation_framework.collision.fcl_shapes import fcl_geometry, fcl_transform, link_objects, place_links


class BroadphaseBaseline:
    """Per state: each robot link against the world's broadphase manager, then the checked self pairs."""

    def __init__(self, robot, scene) -> None:
        state = scene.snapshot()
        self.robot = robot
        self.objects = link_objects(robot.body)
        world = [
            fcl.CollisionObject(fcl_geometry(shape), fcl_transform(obj.pose @ pose))
            for obj in state.world.values()
            for shape, pose in obj.shapes
        ]
        self.world_manager = fcl.DynamicAABBTreeCollisionManager()
        self.world_manager.registerObjects(world)
        self.world_manager.setup()
        names = sorted(self.objects)
        self.self_pairs = [
            (a, b) for i, a in enumerate(names) for b in names[i + 1 :] if not state.allowed.allowed(a, b)
        ]
        self.values = dict(state.robot_state)

    def valid(self, q: np.ndarray) -> bool:
        values = dict(self.values)
        values.update(zip(self.robot.chain.joint_names, q.tolist()))
        place_links(self.robot.body, self.objects, self.robot.body.tree.link_poses(values))
        for objs in self.objects.values():
            for obj in objs:
                data = fcl.CollisionData()
                self.world_manager.collide(obj, data, fcl.defaultCollisionCallback)
                if data.result.is_collision:
                    return False
        request = fcl.CollisionRequest()
        for a, b in self.self_pairs:
            for x in self.objects[a]:
                for y in self.objects[b]:
                    if fcl.collide(x, y, request, fcl.CollisionResult()):
                        return False
        return True


def edges(checker, chain, count: int, rng) -> list[np.ndarray]:
    """State batches along `count` edges between random free states, as motion_valid samples them."""
    free = []
    while len(free) < 2 * count:
        q = chain.random_configurations(256, rng)
        free.extend(q[checker.valid_states(q)])
    out = []
    for a, b in zip(free[:count], free[count : 2 * count]):
        b = a + 0.4 * (b - a)  # planner-sized edges (RRTConnect's range is a fraction of the space)
        steps = max(1, int(np.ceil(np.max(np.abs(b - a)) / 0.02)))
        out.append(a + np.linspace(0, 1, steps + 1)[:, None] * (b - a))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--edges", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    robot = load_ur5()
    rows = []
    for name in SETS:
        scene, _ = problem(robot, name, 1)
        checker = CollisionChecker(robot.body, scene.snapshot(), robot.chain)
        baseline = BroadphaseBaseline(robot, scene)
        batches = edges(checker, robot.chain, args.edges, np.random.default_rng(11))
        states = np.concatenate(batches)
        ours_edges, ours_single, base = [], [], []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            for s in batches:
                checker.valid_states(s)
            ours_edges.append(len(states) / (time.perf_counter() - t0))
            t0 = time.perf_counter()
            mine = checker.valid_states(states)
            ours_single.append(len(states) / (time.perf_counter() - t0))
            t0 = time.perf_counter()
            theirs = np.array([baseline.valid(q) for q in states])
            base.append(len(states) / (time.perf_counter() - t0))
        agree = int(np.sum(mine == theirs))
        row = {
            "set": name,
            "states": len(states),
            "agree": agree,
            "ours_edges_states_per_s": summary(ours_edges),
            "ours_one_batch_states_per_s": summary(ours_single),
            "baseline_states_per_s": summary(base),
            "ratio_edges_median": float(np.median(ours_edges) / np.median(base)),
            "ratio_one_batch_median": float(np.median(ours_single) / np.median(base)),
        }
        rows.append(row)
        keys = ("ours_edges_states_per_s", "ours_one_batch_states_per_s")
        rates = [row[k]["median"] for k in keys]
        base_rate = row["baseline_states_per_s"]["median"]
        print(
            f"  {name:16s} {len(states):6d} states  ours: edges {rates[0]:7.0f}/s  "
            f"one batch {rates[1]:7.0f}/s  baseline {base_rate:7.0f}/s  "
            f"edges/baseline x{row['ratio_edges_median']:.2f}  agree {agree}/{len(states)}"
        )
    print("JSON " + json.dumps({"bench": "collision", "rows": rows}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
