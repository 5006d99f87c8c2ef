"""Builds (or loads) a cell's caches as the planning node does at start: the compiled engine, the
ACM and every group's pair tables, in MANIPULATION_FRAMEWORK_CACHE (else the user's cache).

    python tools/warm_cache.py config/cells/ur10/cell.yaml --acm-samples 300

The suite runs it before starting the rostests beside pytest: a node building pair tables from
nothing, on a machine busy with pytest, would not answer within the tests' waits.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from manipulation_framework.locations.manager import LocationsManager  # noqa: E402
from manipulation_framework.planning.compiled_planners import prepare_native  # noqa: E402
from manipulation_framework.planning.params import PlanningParams  # noqa: E402
from manipulation_framework.robot.config import load_robot  # noqa: E402
from manipulation_framework.scene.planning_scene import PlanningScene  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cell", type=Path, help="a cell YAML file")
    parser.add_argument("--acm-samples", type=int, default=2000, help="as the node's ~acm_samples")
    parser.add_argument("--padding", type=float, default=0.0, help="m, as the node's ~padding")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    t0 = time.perf_counter()
    engine = prepare_native()
    robot = load_robot(args.cell)
    scene = PlanningScene.of_cell(robot, args.padding, args.acm_samples)
    LocationsManager(scene, robot.groups, PlanningParams()).warm_up()
    print(f"{args.cell}: caches ready in {time.perf_counter() - t0:.0f} s ({engine.message})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
