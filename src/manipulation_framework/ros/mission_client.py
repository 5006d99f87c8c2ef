"""The mission client (`rosrun manipulation_framework run_mission`): runs a mission through the
planning node's action servers, records the tool's executed path from TF, and writes a report.

    run_mission [mission.yaml] [--out DIR] [--reset] [--server /planning_server] [--group manipulator]

Prints one table row per action, writes DIR/report.json and DIR/mission.png (the cell from above
and from the side with the executed tool paths), exits 0 only when the mission succeeded.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path

import actionlib
import numpy as np
import rospy
import tf2_ros
import yaml
from std_srvs.srv import Trigger

from manipulation_framework.msg import (
    ExecuteActionAction,
    ExecuteActionGoal,
    GoToAction,
    GoToGoal,
    PickObjectsAction,
    PickObjectsGoal,
    PlaceObjectsAction,
    PlaceObjectsGoal,
)
from manipulation_framework.srv import GetScene, ListObjects, ListSlotsGroups

from ..actions.base import ActionResult
from ..actions.mission import MissionReport, Record, parse_mission, run_mission
from ..model.codes import Code
from ..model.yaml_file import read_yaml
from ..skills.base import SkillStatus
from .mission_picture import draw_mission

TYPED = {
    "pick": (PickObjectsAction, PickObjectsGoal),
    "place": (PlaceObjectsAction, PlaceObjectsGoal),
    "go_to": (GoToAction, GoToGoal),
}


def _code(value: int) -> Code:
    try:
        return Code(value)
    except ValueError:  # a code of a newer server
        return Code.FAILURE


def result_of(name: str, outcome) -> ActionResult:
    """The core ActionResult of an ActionOutcome message."""
    return ActionResult(
        name,
        SkillStatus(outcome.status or "failed"),
        _code(outcome.code.val),
        outcome.message,
        object=outcome.object,
        object_type=outcome.object_type,
        box=outcome.box,
        grasp=outcome.grasp,
        slot=outcome.slot,
        location=outcome.location,
        planning_time=outcome.planning_time,
        expected_duration=outcome.expected_duration,
        actual_duration=outcome.execution_time,
        path_length=outcome.path_length,
        cost=outcome.cost,
        holding=outcome.holding,
        retreat=outcome.retreat,
    )


class ActionsClient:
    """The actions of one move group on the planning node: typed goals for pick, place and go_to,
    execute_action for the others (and for parameters a typed goal does not have). Each goal is tracked
    by its own handle (actionlib's low-level client), so goals may follow each other at once."""

    def __init__(self, server: str, group: str, wait: float = 300.0) -> None:
        self.clients = {}
        for name, (kind, _) in {**TYPED, "execute_action": (ExecuteActionAction, None)}.items():
            client = actionlib.ActionClient(f"{server}/{group}/{name}", kind)
            if not client.wait_for_server(rospy.Duration(wait)):
                raise RuntimeError(f"no action server {server}/{group}/{name} within {wait:.0f} s")
            self.clients[name] = client

    def run(self, name: str, params) -> ActionResult:
        """One action to its end (its result whatever the terminal state, a refusal included)."""
        kind = TYPED.get(name)
        if kind is not None and set(params) <= set(kind[1].__slots__):
            client, goal = self.clients[name], kind[1](**dict(params))
        else:
            client = self.clients["execute_action"]
            goal = ExecuteActionGoal(name, yaml.safe_dump(dict(params), default_flow_style=True))
        done = threading.Event()
        handle = client.send_goal(
            goal, transition_cb=lambda h: done.set() if h.get_comm_state() == actionlib.CommState.DONE else None
        )
        while not done.wait(0.1):
            if rospy.is_shutdown():
                return ActionResult(name, SkillStatus.ABORTED, Code.SHUTTING_DOWN, "ROS shut down before the result")
        result = handle.get_result()
        if result is None:
            return ActionResult(name, SkillStatus.ABORTED, Code.FAILURE, "the action server returned no result")
        return result_of(name, result.outcome)


class ToolPath:
    """The tool frame's executed path from TF, sampled at `rate` Hz and labelled by action."""

    def __init__(self, frame: str, tool: str, rate: float = 25.0) -> None:
        self.frame, self.tool, self.rate = frame, tool, rate
        self.buffer = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.label = ""
        self.paths: list[tuple[str, list[tuple[float, float, float]]]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def action(self, label: str) -> None:
        """Samples from now on belong to a new action."""
        self.paths.append((label, []))

    def _sample(self) -> None:
        while not self._stop.is_set() and not rospy.is_shutdown():
            try:
                tf = self.buffer.lookup_transform(self.frame, self.tool, rospy.Time(0))
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
                tf = None  # no transform yet (TF still filling): this sample is skipped
            if tf is not None and self.paths:
                t = tf.transform.translation
                self.paths[-1][1].append((t.x, t.y, t.z))
            self._stop.wait(1.0 / self.rate)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)


STARTED = time.monotonic()  # when this process imported the client (make demo starts it beside roslaunch)

#: s a client started beside roslaunch waits for the launch's parameters (uploaded once its
#: master answers, which is when this client's node can start: before them, they are unset)
PARAM_WAIT = 20.0


def wait_for_param(name: str, timeout: float = PARAM_WAIT) -> str:
    """The parameter's value once it is set, or "" when it is still unset after `timeout` s."""
    deadline = time.monotonic() + timeout
    while not rospy.is_shutdown():
        value = rospy.get_param(name, "")
        if value or time.monotonic() >= deadline:
            return value
        time.sleep(0.1)
    return ""


def main(argv: list[str] | None = None) -> int:
    """Runs the mission; 0 only when it succeeded."""
    parser = argparse.ArgumentParser(description="Run a mission through the planning node's actions.")
    parser.add_argument("mission", nargs="?", help="mission YAML (default: the node's ~mission_file)")
    parser.add_argument("--out", default="demo_output", help="where report.json and mission.png go")
    parser.add_argument("--reset", action="store_true", help="restore the configured world model first")
    parser.add_argument("--server", default="/planning_server")
    parser.add_argument("--group", default="", help="the arm (default: the node's actions/group)")
    parser.add_argument("--tool-frame", default="", help="the frame drawn (default: the node's actions/links/link)")
    args = parser.parse_args(rospy.myargv(argv if argv is not None else sys.argv)[1:])
    rospy.init_node("run_mission", anonymous=True)
    mission_file = args.mission or wait_for_param(f"{args.server}/mission_file")
    if not mission_file:
        print(f"no mission: give a file or set {args.server}/mission_file")
        return 2
    steps = parse_mission(read_yaml(mission_file).get("mission"), f"{mission_file}: mission")
    configured = wait_for_param(f"{args.server}/actions")  # one arm's mapping, or a list of them
    entries = [e for e in (configured if isinstance(configured, list) else [configured]) if isinstance(e, dict)]
    arms = {str(e.get("group", "")): str((e.get("links") or {}).get("link", "")) for e in entries}
    if args.group or args.tool_frame or not arms:
        arms = {args.group or next(iter(arms), ""): args.tool_frame or next(iter(arms.values()), "")}
    if not all(arms) or not all(arms.values()):
        print(f"no group or tool frame: give --group and --tool-frame or set {args.server}/actions")
        return 2
    clients = {group: ActionsClient(args.server, group) for group in arms}
    call = lambda name, kind: rospy.ServiceProxy(f"{args.server}/{name}", kind)  # noqa: E731
    for name in ("reset_world_model", "list_objects", "list_slots_groups", "get_scene"):
        rospy.wait_for_service(f"{args.server}/{name}", timeout=300.0)
    print(f"the planning node serves its actions {time.monotonic() - STARTED:.1f} s after this client started")
    if args.reset:
        answer = call("reset_world_model", Trigger)()
        if not answer.success:
            print(f"reset_world_model: {answer.message}")
            return 1
    objects = call("list_objects", ListObjects)().objects
    groups = call("list_slots_groups", ListSlotsGroups)().groups
    scene = call("get_scene", GetScene)()
    paths = {group: ToolPath(scene.frame_id, frame) for group, frame in arms.items()}
    for path in paths.values():
        path.start()
    print(f"mission {mission_file}: {len(steps)} steps, {len(objects)} objects in the world model")

    def runner(group: str):
        def run(name, params) -> ActionResult:
            paths[group].action(name if len(arms) == 1 else f"{group} {name}")
            return clients[group].run(name, params)

        return run

    runs = {group: runner(group) for group in arms}

    def show(r: Record) -> None:
        what = r.object or r.location or "-"
        print(
            f"  {r.action:<8} {what:<10} {r.result:<8} {r.planning_ms:5.0f} ms planning "
            f"{r.execution_s:5.2f} s  {r.message}",
            flush=True,
        )

    report: MissionReport = run_mission(steps, runs[next(iter(arms))], show, arms=runs)
    time.sleep(0.2)
    for path in paths.values():
        path.stop()
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    drawn = [(label, np.array(points)) for path in paths.values() for label, points in path.paths if points]
    report.write_json(
        out / "report.json",
        {
            "mission": str(mission_file),
            "tool_paths": {f"{i}:{label}": p.round(4).tolist() for i, (label, p) in enumerate(drawn)},
        },
    )
    draw_mission(out / "mission.png", scene.objects, objects, groups, drawn, report.summary())
    print()
    print(report.table())
    print()
    print(report.summary())
    print(f"report: {out / 'report.json'}; picture: {out / 'mission.png'}")
    return 0 if report.ok else 1
