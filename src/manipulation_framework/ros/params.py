"""Reading the cell configuration from rosparam (loaded there from config/ YAML by the launch files)."""

from __future__ import annotations

from pathlib import Path

import rospy

from ..model.errors import ConfigError
from ..model.yaml_file import load_yaml
from ..robot.config import Robot, build_robot


def robot_from_params(namespace: str = "~") -> Robot:
    """The Robot described by `<namespace>cell` and `<namespace>move_groups`; publishes robot_description.

    `<namespace>cell_file`, when set (the launch files set it), is the YAML file the cell was
    loaded from: relative paths in the cell are resolved from its folder, as `load_robot` does.
    """
    data = {key: rospy.get_param(namespace + key, None) for key in ("cell", "move_groups")}
    if data["cell"] is None:
        raise ConfigError(f"parameter {rospy.resolve_name(namespace + 'cell')} is not set (load a cell YAML)")
    cell_file = rospy.get_param(namespace + "cell_file", "")
    base_dir = Path(cell_file).parent if cell_file else None
    source = f"rosparam {rospy.resolve_name(namespace)}"
    if cell_file:  # read strictly too: its errors name their line and column
        document = load_yaml(cell_file, "cell file")
        robot = document.parse(lambda: build_robot(data, base_dir, source), prefix=f"{source}: ")
    else:
        robot = build_robot(data, base_dir, source)
    publish_description(robot.urdf)
    return robot


def publish_description(urdf: str) -> None:
    """Sets robot_description to `urdf`, warning when it replaces a different description."""
    name = rospy.resolve_name("robot_description")
    previous = rospy.get_param(name, None)
    if previous is not None and previous != urdf:
        rospy.logwarn(
            "%s held a different description (%d characters; the composed cell has %d): replaced; "
            "a robot_state_publisher or RViz started before now shows the old one",
            name,
            len(previous) if isinstance(previous, str) else 0,
            len(urdf),
        )
    rospy.set_param(name, urdf)


def cell_summary(robot: Robot, namespace: str = "~") -> str:
    """One line naming the cell loaded, its URDF and SRDF sources and the rosparam namespace."""
    where = f"rosparam {rospy.resolve_name(namespace)}"
    cell_file = rospy.get_param(namespace + "cell_file", "")
    if cell_file:
        where += f" (cell_file {cell_file})"
    cell = robot.cell
    if cell is None:
        return f"cell {robot.model.name!r} from {where}"
    tools = ", ".join(t.urdf for t in cell.tools) or "none"
    srdfs = "; ".join(
        f"{s.path} ({'srdf: key' if s.explicit else 'found next to ' + s.urdf}, {len(s.disabled)} disabled pairs)"
        for s in robot.srdfs
    )
    robots = ", ".join(f"{r.prefix}{r.urdf}" if r.prefix else r.urdf for r in cell.robots)
    return f"cell {cell.name!r} from {where}: robot URDF {robots}, tools {tools}, SRDF {srdfs or 'none'}"
