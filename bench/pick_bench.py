#!/usr/bin/env python3
"""Pick and place (BENCHMARKS.md, the main job): best-grasp selection against "first reachable grasp".

In process, on the simulated UR10 cell (manipulation_framework.testing.SimStack: the framework as the
planning node builds it, over the simulated cell's adapters instead of ROS): 20 objects (cubes and
bolts, alternating) in the two boxes, 8 top grasps each (yaw 0, 45, ... 315 degrees), placed into
two infinite slots (cubes into the bin, bolts onto the conveyor). The same mission runs twice in
this process, once per grasp selection:
- best:  the Locations Manager plans to the approaches of all grasps of all candidate objects at once
         and keeps the cheapest (the framework's default);
- first: the first grasp, in order, that a plan reaches (the common baseline).
Per pick and per place: planning time (median, p95), executed joint path length; per mission: time.

`--soak N` instead runs N pick/place cycles with best selection, refilling the boxes (world model and
simulated world) whenever they are empty: per-cycle planning time and the process's RSS, growth
after the first 20 cycles.

Usage:  python bench/pick_bench.py [--objects 20] [--grasps 8] | [--soak 200]
Prints a table and one JSON line (prefix "JSON ").
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT / "src"))

from manipulation_framework.model.geometry import matrix_to_pose, rpy_to_matrix, transform  # noqa: E402
from manipulation_framework.model.yaml_file import read_yaml  # noqa: E402
from manipulation_framework.runtime.memory import return_large_blocks  # noqa: E402
from manipulation_framework.testing import SimStack  # noqa: E402

CONFIG = ROOT / "config"
SHAPES = {"cube": ({"box": [0.04, 0.04, 0.04]}, 0.82), "bolt": ({"cylinder": [0.015, 0.06]}, 0.83)}
SINK = {"cube": "bin", "bolt": "conveyor"}


def summary(values) -> dict:
    arr = np.asarray(values, dtype=float)
    if not len(arr):
        return {"median": float("nan"), "p95": float("nan"), "n": 0}
    return {"median": float(np.median(arr)), "p95": float(np.percentile(arr, 95)), "n": int(len(arr))}


def seven(matrix: np.ndarray) -> list[float]:
    position, quat = matrix_to_pose(matrix)
    return [round(float(v), 9) for v in (*position, *quat)]


def grasps(count: int) -> list[dict]:
    """`count` top grasps, yaw evenly spread (the tool's z down onto the object)."""
    out = []
    for k in range(count):
        pose = transform(rpy_to_matrix(0.0, 0.0, 2 * math.pi * k / count) @ rpy_to_matrix(math.pi, 0.0, 0.0))
        out.append(
            {
                "tool": "gripper",
                "pose": seven(pose),
                "approach": [0, 0, -0.12, 0, 0, 0, 1],
                "leave": [0, 0, -0.15, 0, 0, 0, 1],
            }
        )
    return out


def worlds(objects: int, grasp_count: int) -> tuple[dict, dict]:
    """The world model (boxes, types, objects, slots) and what the simulated world holds beside its objects
    (the crate; the simulation takes the world model's objects from the mission file)."""
    mission = read_yaml(CONFIG / "cells" / "ur10" / "mission.yaml")["world"]
    sim = read_yaml(CONFIG / "cells" / "ur10" / "sim_world.yaml")
    # 13 cm x 15 cm apart: the open fingers (14 cm) clear the neighbours at every yaw
    spots = [(x, y) for y in (0.30, 0.45, -0.30, -0.45) for x in (0.36, 0.49, 0.62, 0.75, 0.88)]
    if objects > len(spots):
        raise SystemExit(f"at most {len(spots)} objects")
    entries, sim_objects = [], [o for o in sim["objects"] if o["name"] == "crate"]
    for i, (x, y) in enumerate(spots[:objects]):
        kind = ("cube", "bolt")[i % 2]
        _, z = SHAPES[kind]
        name = f"{kind}_{i:02d}"
        pose = [x, y, z, 0, 0, 0, 1]
        entries.append({"name": name, "type": kind, "box": "box_a" if y > 0 else "box_b", "pose": pose})
    tray_1 = next(s for g in mission["slots_groups"] for s in g["slots"] if s["name"] == "tray_1")
    conveyor = next(g for g in mission["slots_groups"] if g["name"] == "conveyor")
    world = {
        "boxes": mission["boxes"],
        "types": {k: {"shapes": [v[0]], "grasps": grasps(grasp_count)} for k, v in SHAPES.items()},
        "objects": entries,
        "slots_groups": [{"name": "bin", "slots": [{**tray_1, "name": "bin", "size": -1}]}, conveyor],
    }
    return world, {"frame": sim.get("frame", "world"), "objects": sim_objects}


def stack(folder: Path, world: dict, sim_world: dict, selection: str) -> SimStack:
    """The in-process framework over a simulated cell holding `sim_world`."""
    sim = read_yaml(CONFIG / "cells" / "ur10" / "sim.yaml")
    sim["sim"]["world"] = sim_world
    actions = read_yaml(CONFIG / "cells" / "ur10" / "actions.yaml")
    actions["actions"]["grasp_selection"] = selection
    files = {"sim.yaml": sim, "actions.yaml": actions, "mission.yaml": {"world": world}}
    for name, doc in files.items():
        (folder / name).write_text(yaml.safe_dump(doc))
    return SimStack.from_files(
        CONFIG / "cells" / "ur10" / "cell.yaml",
        folder / "sim.yaml",
        CONFIG / "cells" / "ur10" / "skills.yaml",
        folder / "actions.yaml",
        world=CONFIG / "cells" / "ur10" / "world.yaml",
        mission=folder / "mission.yaml",
    )


def pick_and_place(s: SimStack) -> tuple:
    """One cycle: the best (or first) object of any type, into its sink."""
    picked = s.actions.run("pick", {})
    if not picked:
        return picked, None
    placed = s.actions.run("place", {"slots_group_names": [SINK[picked.object_type]]})
    return picked, placed


def failed_message(picked, placed) -> str:
    """What failed in a cycle: the pick, else the place."""
    failed = picked if not picked else placed
    return f"{failed.code.name}: {failed.message}"


def mission(s: SimStack, objects: int) -> dict:
    """Every object picked and placed; planning times, path lengths, failures."""
    picks, places, lengths, failures = [], [], [], []
    started = time.monotonic()
    assert s.actions.run("go_to", {"location_names": ["home"]})
    for _ in range(objects):
        picked, placed = pick_and_place(s)
        if not picked or not placed:
            failures.append(failed_message(picked, placed))
            break
        picks.append(1000 * picked.planning_time)
        places.append(1000 * placed.planning_time)
        lengths.append(picked.path_length + placed.path_length)
    return {
        "pick_planning_ms": summary(picks),
        "place_planning_ms": summary(places),
        "path_length_rad": {"total": float(np.sum(lengths)), **summary(lengths)},
        "mission_s": time.monotonic() - started,
        "done": len(picks),
        "failures": failures,
    }


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def soak(folder: Path, cycles: int, objects: int, grasp_count: int) -> dict:
    """`cycles` pick/place cycles, refilling the cell when it is empty."""
    world, sim_world = worlds(objects, grasp_count)
    s = stack(folder, world, sim_world, "best")
    initial = s.world.snapshot()
    planning, memory, failures = [], [], []
    started = time.monotonic()
    try:
        for cycle in range(cycles):
            if not any(o.box for o in s.world.snapshot().objects.values()):
                s.cell.world.reset()  # an operator refills the boxes: the simulated world, then the world model
                s.world.reset(initial)
            picked, placed = pick_and_place(s)
            if not picked or not placed:
                failures.append(f"cycle {cycle}: {failed_message(picked, placed)}")
                s.world.reset(initial)
                s.cell.world.reset()
                continue
            planning.append(1000 * (picked.planning_time + placed.planning_time))
            memory.append(rss_mb())
            if (cycle + 1) % 20 == 0:
                print(
                    f"  cycle {cycle + 1}: planning {np.median(planning[-20:]):.0f} ms (median of 20), "
                    f"RSS {memory[-1]:.0f} MB",
                    flush=True,
                )
    finally:
        s.close()
    first, last = np.array(planning[:20]), np.array(planning[-20:])
    base = memory[19] if len(memory) > 19 else float("nan")
    return {
        "cycles": cycles,
        "succeeded": len(planning),
        "failures": failures,
        "duration_s": time.monotonic() - started,
        "planning_ms_first20": summary(first),
        "planning_ms_last20": summary(last),
        "planning_ratio_last_first": float(np.median(last) / np.median(first)),
        "rss_mb_after20": base,
        "rss_mb_end": memory[-1] if memory else float("nan"),
        "rss_growth_after20": (memory[-1] / base - 1.0) if memory else float("nan"),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=20)
    parser.add_argument("--grasps", type=int, default=8)
    parser.add_argument("--soak", type=int, default=0, help="run N pick/place cycles instead")
    args = parser.parse_args()
    return_large_blocks()  # as the planning node does
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        if args.soak:
            out = soak(folder, args.soak, args.objects, args.grasps)
            print(
                f"soak: {out['succeeded']} of {out['cycles']} cycles in {out['duration_s']:.0f} s; planning per cycle "
                f"median {out['planning_ms_first20']['median']:.0f} ms (first 20) -> "
                f"{out['planning_ms_last20']['median']:.0f} ms (last 20), "
                f"ratio {out['planning_ratio_last_first']:.2f}; "
                f"RSS {out['rss_mb_after20']:.0f} MB after 20 -> {out['rss_mb_end']:.0f} MB "
                f"({100 * out['rss_growth_after20']:+.1f} %)"
            )
            print("JSON " + json.dumps({"soak": out}))
            return 0 if not out["failures"] else 1
        results = {}
        world, sim_world = worlds(args.objects, args.grasps)
        for selection in ("best", "first"):
            s = stack(folder, world, sim_world, selection)
            try:
                results[selection] = mission(s, args.objects)
            finally:
                s.close()
    print(f"{args.objects} objects x {args.grasps} grasps, one process, same mission per selection")
    print(
        f"{'selection':<9} {'done':>4}  {'pick ms med/p95':>16}  {'place ms med/p95':>17}  "
        f"{'path rad':>9}  {'mission s':>9}"
    )
    for name, r in results.items():
        pk, pl = r["pick_planning_ms"], r["place_planning_ms"]
        print(
            f"{name:<9} {r['done']:>4}  {pk['median']:7.0f} / {pk['p95']:5.0f}  "
            f"{pl['median']:8.0f} / {pl['p95']:5.0f}  "
            f"{r['path_length_rad']['total']:9.1f}  {r['mission_s']:9.1f}"
        )
    best, first = results["best"], results["first"]
    ratios = {
        "pick_planning_median_best_over_first": best["pick_planning_ms"]["median"]
        / first["pick_planning_ms"]["median"],
        "path_length_best_over_first": best["path_length_rad"]["total"] / first["path_length_rad"]["total"],
        "mission_time_best_over_first": best["mission_s"] / first["mission_s"],
    }
    print("ratios best/first: " + ", ".join(f"{k} {v:.2f}" for k, v in ratios.items()))
    print("JSON " + json.dumps({"objects": args.objects, "grasps": args.grasps, **results, "ratios": ratios}))
    return 0 if all(not r["failures"] for r in results.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
