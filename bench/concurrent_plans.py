#!/usr/bin/env python3
"""Concurrent planning through the real plan service while the scene changes (issue 11).

N client threads call /planning_server/plan between random pairs of free configurations of the
UR10 cell, with the node's own parameters (what a user gets), while one thread adds, moves and
removes thin walls in front of the robot through the scene services. Every successful
trajectory is then checked, densely (0.0005 rad between states, exact at every state), against
the walls that existed for the whole call: added before the call was sent and not moved or
removed before its answer came back. A trajectory that touches one of them is a colliding return.

Usage:  python bench/concurrent_plans.py [--duration 60] [--clients 4]
        (starts a ROS master and planning_server.launch itself unless ROS_MASTER_URI answers)
Prints a table and one JSON line (prefix "JSON "); exits 1 on any colliding return.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import threading
import time
from dataclasses import dataclass, field

import numpy as np
from ros_launch import ROOT, launched, summary

sys.path.append(str(ROOT / "src"))  # after the catkin devel space, which adds the messages

from manipulation_framework.collision import CollisionChecker  # noqa: E402
from manipulation_framework.model.geometry import transform  # noqa: E402
from manipulation_framework.model.shapes import Box  # noqa: E402
from manipulation_framework.planning.paths import densify  # noqa: E402
from manipulation_framework.robot.body import RobotBody  # noqa: E402
from manipulation_framework.robot.config import load_robot  # noqa: E402
from manipulation_framework.scene.acm import default_allowed  # noqa: E402
from manipulation_framework.scene.objects import make_object  # noqa: E402
from manipulation_framework.scene.planning_scene import PlanningScene  # noqa: E402

CELL = ROOT / "config" / "cells" / "ur10" / "cell.yaml"
GROUP = "manipulator"
HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
WALL = (0.02, 0.35, 0.35)  # m: thin walls, where a graze shows
CHECK_RESOLUTION = 0.0005  # rad between checked states


@dataclass
class Call:
    """One plan request and its answer."""

    sent: float
    answered: float
    code: int
    message: str
    planning_time: float
    positions: np.ndarray | None = None


@dataclass
class WallEvent:
    """A wall's pose from `since` (acknowledged) until `until` (a later change was sent)."""

    name: str
    pose: np.ndarray
    since: float
    until: float = float("inf")


@dataclass
class Report:
    """What a run did."""

    calls: list[Call] = field(default_factory=list)
    walls: list[WallEvent] = field(default_factory=list)
    colliding: list[str] = field(default_factory=list)
    checked_states: int = 0


def configurations(robot, count: int, rng: np.random.Generator) -> np.ndarray:
    """`count` collision-free configurations of the cell (empty scene) with the TCP above the table."""
    body = RobotBody(robot.model)
    scene = PlanningScene(body, default_allowed(body, robot.urdf, srdf=robot.disabled_collisions, samples=2000))
    group = robot.group(GROUP)
    checker = CollisionChecker(body, scene.snapshot(), group.chain)
    base = scene.frame_pose("base_link")
    out = []
    while len(out) < count:
        q = HOME + rng.uniform(-1.0, 1.0, 6) * np.array([1.6, 0.6, 0.8, 1.0, 1.0, 1.0])
        tcp = base @ group.fk(q)
        if group.chain.within_limits(q) and tcp[2, 3] > 1.0 and checker.is_valid(q):
            out.append(q)
    return np.array(out)


def run(duration: float, clients: int, seed: int = 0) -> Report:
    """The concurrent run against the planning_server of the current master."""
    import rospy
    from geometry_msgs.msg import Pose as PoseMsg
    from geometry_msgs.msg import PoseStamped
    from shape_msgs.msg import SolidPrimitive

    from manipulation_framework.msg import CollisionObject
    from manipulation_framework.srv import (
        AddCollisionObjects,
        MoveCollisionObject,
        Plan,
        RemoveCollisionObjects,
    )

    ns = "/planning_server/"
    rospy.wait_for_service(ns + "plan", timeout=180.0)
    robot = load_robot(CELL)
    rng = np.random.default_rng(seed)
    free = configurations(robot, 12, rng)
    report = Report()
    lock = threading.Lock()
    stop = threading.Event()

    def pose_msg(matrix):
        msg = PoseMsg()
        msg.position.x, msg.position.y, msg.position.z = (float(v) for v in matrix[:3, 3])
        msg.orientation.w = 1.0
        return msg

    def planner(index: int) -> None:
        plan = rospy.ServiceProxy(ns + "plan", Plan)
        local = np.random.default_rng(seed + 100 + index)
        while not stop.is_set():
            a, b = local.choice(len(free), 2, replace=False)
            sent = time.monotonic()
            res = plan(group=GROUP, joint_goal=free[b].tolist(), start=free[a].tolist(), solution=-1)
            answered = time.monotonic()
            positions = np.array([p.positions for p in res.trajectory.points]) if res.code.val == 1 else None
            with lock:
                report.calls.append(Call(sent, answered, res.code.val, res.message, res.planning_time, positions))

    def walls() -> None:
        add = rospy.ServiceProxy(ns + "add_collision_objects", AddCollisionObjects)
        move = rospy.ServiceProxy(ns + "move_collision_object", MoveCollisionObject)
        remove = rospy.ServiceProxy(ns + "remove_collision_objects", RemoveCollisionObjects)
        local = np.random.default_rng(seed + 7)
        present: dict[str, WallEvent] = {}
        count = 0
        while not stop.is_set():
            where = transform(None, (local.uniform(0.35, 0.95), local.uniform(-0.6, 0.6), local.uniform(1.0, 1.6)))
            action = local.choice(["add", "move", "remove"] if present else ["add"], p=None)
            if action == "add" and len(present) >= 4:
                action = "move"
            sent = time.monotonic()
            if action == "add":
                count += 1
                name = f"wall{count}"
                msg = CollisionObject(id=name, frame_id="world", pose=pose_msg(where))
                msg.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=list(WALL))]
                msg.primitive_poses = [pose_msg(np.eye(4))]
                ok = add([msg]).code.val == 1
            else:
                name = str(local.choice(sorted(present)))
                present[name].until = sent  # it may change from the moment the request is sent
                if action == "move":
                    target = PoseStamped(pose=pose_msg(where))
                    target.header.frame_id = "world"
                    ok = move(name, target).code.val == 1
                else:
                    ok = remove([name]).code.val == 1
                    present.pop(name)
            acknowledged = time.monotonic()
            if ok and action != "remove":
                event = WallEvent(name, where, acknowledged)
                present[name] = event
                with lock:
                    report.walls.append(event)
            stop.wait(0.15)

    threads = [threading.Thread(target=planner, args=(i,), daemon=True) for i in range(clients)]
    threads.append(threading.Thread(target=walls, daemon=True))
    for t in threads:
        t.start()
    time.sleep(duration)
    stop.set()
    for t in threads:
        t.join(timeout=30.0)
    check(robot, report)
    # leave the scene as it was
    remove = rospy.ServiceProxy(ns + "remove_collision_objects", RemoveCollisionObjects)
    names = sorted({w.name for w in report.walls if w.until == float("inf")})
    if names:
        remove(names)
    return report


def check(robot, report: Report) -> None:
    """Each successful trajectory densely against the walls that stood for its whole call."""
    body = RobotBody(robot.model)
    allowed = default_allowed(body, robot.urdf, srdf=robot.disabled_collisions, samples=2000)
    chain = robot.group(GROUP).chain
    for k, call in enumerate(report.calls):
        if call.positions is None:
            continue
        standing = [w for w in report.walls if w.since <= call.sent and w.until >= call.answered]
        if not standing:
            continue
        scene = PlanningScene(body, allowed)
        scene.add_objects(
            [make_object(f"{w.name}@{i}", [(Box(WALL), np.eye(4))], w.pose) for i, w in enumerate(standing)]
        )
        checker = CollisionChecker(body, scene.snapshot(), chain)
        states = densify(call.positions, CHECK_RESOLUTION)
        report.checked_states += len(states)
        free = checker.valid_states(states)
        if not free.all():
            first = int(np.argmin(free))
            contacts = ", ".join(f"{c.a}-{c.b}" for c in checker.contacts(states[first]))
            report.colliding.append(f"call {k}: state {first} of {len(states)} in contact ({contacts})")


def table(report: Report, duration: float, clients: int) -> dict:
    """The figures of a run, printed and returned."""
    codes: dict[int, int] = {}
    for call in report.calls:
        codes[call.code] = codes.get(call.code, 0) + 1
    ok = [c for c in report.calls if c.code == 1]
    latency = summary([1000 * (c.answered - c.sent) for c in ok]) if ok else {}
    planning = summary([1000 * c.planning_time for c in ok]) if ok else {}
    figures = {
        "duration_s": duration,
        "clients": clients,
        "plans": len(report.calls),
        "successful": len(ok),
        "codes": {str(k): v for k, v in sorted(codes.items())},
        "wall_changes": len(report.walls),
        "checked_states": report.checked_states,
        "colliding": len(report.colliding),
        "call_ms": latency,
        "planning_ms": planning,
    }
    print(
        f"{'plans':>8} {'ok':>6} {'colliding':>10} {'call p50 ms':>12} {'call p95 ms':>12} {'plan p50':>9} {'p95':>8}"
    )
    print(
        f"{len(report.calls):>12} {len(ok):>12} {len(report.colliding):>12} {latency.get('median', 0):>12.1f} "
        f"{latency.get('p95', 0):>12.1f} {planning.get('median', 0):>12.1f} {planning.get('p95', 0):>12.1f}"
    )
    print("codes:", figures["codes"], "wall changes:", len(report.walls), "states checked:", report.checked_states)
    for line in report.colliding[:10]:
        print("COLLIDING", line)
    return figures


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--clients", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--running-master", action="store_true", help="use the planning_server already running")
    args = parser.parse_args()
    own = (
        contextlib.nullcontext()
        if args.running_master
        else launched("planning_server.launch", "concurrent_plans_roslaunch.log")
    )
    with own:
        import rospy

        rospy.init_node("concurrent_plans_bench", disable_signals=True)
        report = run(args.duration, args.clients, args.seed)
        figures = table(report, args.duration, args.clients)
        print("JSON " + json.dumps(figures))
        return 1 if report.colliding else 0


if __name__ == "__main__":
    sys.exit(main())
