#!/usr/bin/env python3
"""Two arms at once (issue 35): the two-arm cell's mission (config/cells/two_arm/mission.yaml: each arm
takes three cubes from its box into its tray, both home) in process, run two ways in this process,
alternately, `--runs` times each:
- together: as written (each step's arms at the same time, every motion admitted among the other arm's
  motions under way by the time-indexed crossing check);
- one at a time: the same steps with every `together` flattened into its steps, one after the other
  (the baseline: one action at a time in the cell).
Per run: the mission's wall time, success, and the ground truth: the smallest distance between the two
arms' links over the simulated cell's joints, sampled every 10 ms while the mission runs (0: they touched).

Usage:  python bench/two_arm_bench.py [--runs 3]
Prints a table and one JSON line (prefix "JSON ").
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT / "src"))

from manipulation_framework.actions.mission import run_mission  # noqa: E402
from manipulation_framework.collision.crossing import CrossingCheck  # noqa: E402
from manipulation_framework.testing import SimStack  # noqa: E402

FOLDER = ROOT / "config" / "cells" / "two_arm"


def flattened(steps):
    """The steps with every `together` replaced by its steps, one after the other."""
    out = []
    for step in steps:
        out.extend(step.together if step.together else [step])
    return out


def run(stack: SimStack, steps) -> dict:
    """One mission from the configured world: wall time, success, waits, the arms' smallest clearance."""
    stack.world.reset(stack.stack.initial)
    stack.cell.world.reset()
    arms = stack.stack.arms
    runs = {g: a.actions.run for g, a in arms.items()}
    for arm in arms.values():  # from home, both
        assert arm.actions.run("go_to", {"location_names": ["home"]})
    check = CrossingCheck(stack.scene.body, {g: stack.robot.group(g).joint_names for g in arms})
    names = [n for g in arms for n in stack.robot.group(g).joint_names]
    closest, done = [np.inf], threading.Event()

    def watch() -> None:
        while not done.is_set():
            joints, q, _ = stack.cell.joint_state()
            values = dict(zip(joints, q.tolist()))
            closest[0] = min(closest[0], check.clearance({n: values[n] for n in names})[0])
            time.sleep(0.01)

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    started = time.monotonic()
    report = run_mission(steps, runs[next(iter(runs))], arms=runs)
    wall = time.monotonic() - started
    done.set()
    watcher.join()
    return {
        "ok": report.ok,
        "wall_s": wall,
        "actions": len(report.records),
        "clearance_m": closest[0],
        "message": report.message,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    stack = SimStack.of_cell(FOLDER)
    try:
        together = stack.stack.mission
        apart = flattened(together)
        rows = {"together": [], "one at a time": []}
        for _ in range(args.runs):  # alternately: the machine's state is shared fairly
            for name, steps in (("together", together), ("one at a time", apart)):
                rows[name].append(run(stack, [replace(s) for s in steps]))
        print(f"{'mode':<14} {'runs':>4} {'ok':>3} {'wall median s':>14} {'wall p95 s':>11} {'min clearance mm':>17}")
        summary = {}
        for name, results in rows.items():
            walls = np.array([r["wall_s"] for r in results])
            summary[name] = {
                "runs": len(results),
                "ok": sum(r["ok"] for r in results),
                "wall_median_s": float(np.median(walls)),
                "wall_p95_s": float(np.percentile(walls, 95)),
                "min_clearance_mm": 1000 * min(r["clearance_m"] for r in results),
                "messages": sorted({r["message"] for r in results}),
            }
            s = summary[name]
            print(
                f"{name:<14} {s['runs']:>4} {s['ok']:>3} {s['wall_median_s']:>14.1f} {s['wall_p95_s']:>11.1f} "
                f"{s['min_clearance_mm']:>17.1f}"
            )
        ratio = summary["together"]["wall_median_s"] / summary["one at a time"]["wall_median_s"]
        print(f"together / one at a time (medians): {ratio:.2f}")
        print("JSON " + json.dumps({"modes": summary, "ratio_of_medians": ratio}))
    finally:
        stack.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
