"""`make_cell`: a cell's configuration from a robot's URDF (see writer.py); `main` is the command."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from ..model.errors import ManipulationError
from .writer import Request, make, write


def main(argv: list[str] | None = None) -> int:
    """`rosrun manipulation_framework make_cell URDF [SRDF] --out DIR ...`: writes the cell's folder."""
    parser = argparse.ArgumentParser(
        prog="make_cell",
        description="Write a cell's configuration (cell, sim, skills, actions, world, mission) from a URDF.",
    )
    parser.add_argument("urdf", help="the robot's URDF (a path or package:// URI)")
    parser.add_argument("srdf", nargs="?", help="its SRDF (default: <pkg>/srdf/<urdf stem>.srdf when it exists)")
    parser.add_argument("--out", required=True, help="the folder written (config/cells/<name> to ship it)")
    parser.add_argument("--name", default="", help="the cell's name (default: the folder's)")
    parser.add_argument("--tool", help="a gripper URDF mounted on the robot (with --tool-parent)")
    parser.add_argument("--tool-parent", help="the link the tool is mounted on (tool0, a flange)")
    parser.add_argument("--fingers", nargs="+", help="the driven finger joints (one or two), when not inferred")
    parser.add_argument("--tcp", help="the tool centre point link (default: a *tcp* link, else one is made)")
    parser.add_argument("--group", help="the arm's move group name (default: the SRDF's, else 'arm')")
    parser.add_argument("--force", action="store_true", help="overwrite files already in --out")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="make_cell: %(message)s")
    out = Path(args.out)
    names = ("cell.yaml", "sim.yaml", "skills.yaml", "actions.yaml", "world.yaml", "mission.yaml", "tcp.urdf")
    existing = [n for n in names if (out / n).exists()]
    if existing and not args.force:
        print(f"make_cell: {out} already has {', '.join(existing)} (--force overwrites them)", file=sys.stderr)
        return 2
    request = Request(
        args.urdf,
        args.srdf,
        args.name or out.resolve().name,
        out,
        args.tool,
        args.tool_parent,
        args.fingers,
        args.tcp,
        args.group,
    )
    try:
        made = make(request)
    except ManipulationError as exc:
        print(f"make_cell: {exc}", file=sys.stderr)
        return 1
    written = write(made, out)
    g = made.gripper
    print(f"make_cell: cell {request.name!r} in {out}")
    print(
        f"  move group {made.arm.name!r}: {made.arm.base_link} -> {made.arm.tip_link} -> {g.tcp_link}, "
        f"{len(made.arm.joints)} joints; home: {made.home_source}"
    )
    print(
        f"  gripper: {', '.join(g.joints)} (fingers {', '.join(g.finger_links)}), opening {1000 * g.min_opening:.1f}-"
        f"{1000 * g.max_opening:.1f} mm = {g.offset:.4f} + {g.scale:.4f} * {g.joints[0]}; closing along "
        f"{[round(v, 3) for v in g.closing_axis]}, approach {[round(v, 3) for v in g.approach_axis]} (TCP frame)"
        + ("; TCP made (tcp.urdf)" if g.tcp_in_hand is not None else "")
    )
    for name, lines in written:
        print(f"  wrote {name} ({lines} lines)")
    for note in made.notes:
        print(f"  note: {note}")
    print(f"  run it: roslaunch manipulation_framework demo.launch cell_dir:={out.resolve()} cell_name:={request.name}")
    return 0
