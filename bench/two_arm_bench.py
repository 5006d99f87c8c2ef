#!/usr/bin/env python3
"""Two arms at once (issue 35): the two-arm cell's mission (config/cells/two_arm/mission.yaml: each arm
takes three cubes from its box into its tray, both home) in process, run two ways in this process,
alternately, `--runs` times each:
- together: as written (each step's arms at the same time, every motion admitted among the other arm's
  motions under way by the time-indexed crossing check);
- one at a time: the same steps with every `together` flattened into its steps, one after the other
  (the baseline: one action at a time in the cell).
Per run: the mission's wall time, success, and the ground truth: the simulated cell's watch of the two
arms (sim/arms_watch.py): every control cycle checked for the arms' links in contact, and their smallest
distance (measured wherever they are not certified 50 mm apart, and at 10 Hz besides).

With --ros, the same through ROS: make demo's launch file with the two-arm cell on a master of its own
(run_mission false), the missions run by this process through the planning node's per-arm action servers,
reset_world_model between runs, the ground truth read from /sim_cell/get_world.

Usage:  python bench/two_arm_bench.py [--runs 3] [--ros]
Prints a table and one JSON line (prefix "JSON ").
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace

import numpy as np
from ros_launch import ROOT, launched

sys.path.append(str(ROOT / "src"))

from manipulation_framework.actions.mission import parse_mission, run_mission  # noqa: E402
from manipulation_framework.model.yaml_file import read_yaml  # noqa: E402
from manipulation_framework.testing import SimStack  # noqa: E402

FOLDER = ROOT / "config" / "cells" / "two_arm"


def flattened(steps):
    """The steps with every `together` replaced by its steps, one after the other."""
    out = []
    for step in steps:
        out.extend(step.together if step.together else [step])
    return out


def run(stack: SimStack, steps) -> dict:
    """One mission from the configured world: wall time, success, the arms' ground truth over it."""
    stack.world.reset(stack.stack.initial)
    stack.cell.world.reset()
    arms = stack.stack.arms
    runs = {g: a.actions.run for g, a in arms.items()}
    for arm in arms.values():  # from home, both
        assert arm.actions.run("go_to", {"location_names": ["home"]})
    before = stack.cell.arms_clearance(settle=10.0)
    started = time.monotonic()
    report = run_mission(steps, runs[next(iter(runs))], arms=runs)
    wall = time.monotonic() - started
    after = stack.cell.arms_clearance(settle=10.0)
    return _row(report, wall, after.ticks - before.ticks, after.contacts - before.contacts, after.closest)


def _row(report, wall: float, ticks: int, contacts: int, closest: float) -> dict:
    return {
        "ok": report.ok,
        "wall_s": wall,
        "actions": len(report.records),
        "cycles_checked": ticks,
        "cycles_in_contact": contacts,
        "clearance_m": closest,
        "message": report.message,
    }


def ros_runs(runs: int) -> dict[str, list[dict]]:
    """The two missions through ROS, alternately, `runs` times each."""
    import rospy
    from std_srvs.srv import Trigger

    from manipulation_framework.ros.mission_client import ActionsClient
    from manipulation_framework.srv import GetSimWorld

    args = ["cell_name:=two_arm", "run_mission:=false", "world_model_file:=none"]
    with launched("demo.launch", "two_arm_bench_ros.log", args):
        rospy.init_node("two_arm_bench", anonymous=True)
        clients = {arm: ActionsClient("/planning_server", arm, wait=300.0) for arm in ("left_arm", "right_arm")}
        rospy.wait_for_service("/planning_server/reset_world_model", timeout=120.0)
        reset = rospy.ServiceProxy("/planning_server/reset_world_model", Trigger)
        truth = rospy.ServiceProxy("/sim_cell/get_world", GetSimWorld)
        together = parse_mission(read_yaml(FOLDER / "mission.yaml")["mission"], "mission")
        rows = {"together": [], "one at a time": []}
        for _ in range(runs):
            for name, steps in (("together", together), ("one at a time", flattened(together))):
                assert reset().success
                for client in clients.values():
                    assert client.run("go_to", {"location_names": ["home"]})
                before = truth()
                started = time.monotonic()
                report = run_mission(steps, clients["left_arm"].run, arms={a: c.run for a, c in clients.items()})
                wall = time.monotonic() - started
                after = truth()
                ticks, contacts = after.arms_ticks - before.arms_ticks, after.arms_contacts - before.arms_contacts
                rows[name].append(_row(report, wall, ticks, contacts, after.arms_closest))
        return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--ros", action="store_true", help="through ROS: demo.launch's nodes on a master of their own")
    args = parser.parse_args()
    if args.ros:
        return report(ros_runs(args.runs), "through ROS")
    stack = SimStack.of_cell(FOLDER)
    try:
        together = stack.stack.mission
        apart = flattened(together)
        rows = {"together": [], "one at a time": []}
        for _ in range(args.runs):  # alternately: the machine's state is shared fairly
            for name, steps in (("together", together), ("one at a time", apart)):
                rows[name].append(run(stack, [replace(s) for s in steps]))
    finally:
        stack.close()
    return report(rows, "in process")


def report(rows: dict[str, list[dict]], how: str) -> int:
    """The table and the JSON line of both modes' runs."""
    print(f"two-arm mission, {how}")
    print(
        f"{'mode':<14} {'runs':>4} {'ok':>3} {'wall median s':>14} {'wall p95 s':>11} {'cycles checked':>15} "
        f"{'in contact':>11} {'min clearance mm':>17}"
    )
    summary = {}
    for name, results in rows.items():
        walls = np.array([r["wall_s"] for r in results])
        summary[name] = {
            "runs": len(results),
            "ok": sum(r["ok"] for r in results),
            "wall_median_s": float(np.median(walls)),
            "wall_p95_s": float(np.percentile(walls, 95)),
            "cycles_checked": sum(r["cycles_checked"] for r in results),
            "cycles_in_contact": sum(r["cycles_in_contact"] for r in results),
            "min_clearance_mm": 1000 * min(r["clearance_m"] for r in results),
            "messages": sorted({r["message"] for r in results}),
        }
        s = summary[name]
        print(
            f"{name:<14} {s['runs']:>4} {s['ok']:>3} {s['wall_median_s']:>14.1f} {s['wall_p95_s']:>11.1f} "
            f"{s['cycles_checked']:>15} {s['cycles_in_contact']:>11} {s['min_clearance_mm']:>17.1f}"
        )
    ratio = summary["together"]["wall_median_s"] / summary["one at a time"]["wall_median_s"]
    print(f"together / one at a time (medians): {ratio:.2f}")
    print("JSON " + json.dumps({"how": how, "modes": summary, "ratio_of_medians": ratio}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
