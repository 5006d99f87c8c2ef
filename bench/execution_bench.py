#!/usr/bin/env python3
"""Execution overhead of the Skills Manager (BENCHMARKS.md 4b), on the simulated UR10 through ROS.

Starts a master and `sim_cell.launch` (the simulated cell and the configuration manager), then in
this process builds the framework's Skills Manager over its ROS clients (as the planning node
does) and runs `move_joints` back and forth between two configurations, N times. Per skill:
- start overhead: from the skill's start to the goal (its first point) leaving for the controller,
  without the planning time (reported apart);
- end overhead: from the controller's result arriving to the skill's outcome (final-state check);
- send -> result: from the goal leaving to its result arriving.
In the same run, a bare actionlib client sends the same trajectories (planned once beforehand)
to the same controller: its send -> result and its own end overhead (result to wait_for_result
returning). Final pose accuracy: FK of the reached joints against the goal's.

Usage:  python bench/execution_bench.py [--skills 100]
Prints a table and one JSON line (prefix "JSON ").
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
from ros_launch import ROOT, launched, summary

sys.path.append(str(ROOT / "src"))  # after the catkin devel space, which adds the messages

from manipulation_framework.locations.manager import LocationsManager  # noqa: E402
from manipulation_framework.model.geometry import pose_error  # noqa: E402
from manipulation_framework.model.yaml_file import read_yaml  # noqa: E402
from manipulation_framework.planning.params import PlanningParams  # noqa: E402
from manipulation_framework.robot.body import RobotBody  # noqa: E402
from manipulation_framework.robot.config import load_robot  # noqa: E402
from manipulation_framework.scene.acm import default_allowed  # noqa: E402
from manipulation_framework.scene.planning_scene import PlanningScene  # noqa: E402
from manipulation_framework.skills.context import SkillsConfig  # noqa: E402

CELL = ROOT / "config" / "cells" / "ur10" / "cell.yaml"
A = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
B = A + np.array([0.4, 0.15, -0.2, 0.1, 0.2, 0.3])


def run(count: int) -> dict:
    """The measurement against the cell of the current master."""
    import actionlib
    import rospy
    from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal

    from manipulation_framework.ros.conversions import trajectory_msg
    from manipulation_framework.ros.execution_clients import ros_robot
    from manipulation_framework.ros.planning_service import JointStateMonitor
    from manipulation_framework.skills.context import SkillContext
    from manipulation_framework.skills.manager import SkillsManager

    rospy.wait_for_service("/configuration_manager/start_configuration", timeout=120.0)
    robot = load_robot(CELL)
    body = RobotBody(robot.model)
    scene = PlanningScene(body, default_allowed(body, robot.urdf, srdf=robot.disabled_collisions))
    locations = LocationsManager(scene, robot.groups, PlanningParams(random_seed=1))
    states = JointStateMonitor(scene)
    from sensor_msgs.msg import JointState

    rospy.Subscriber("/joint_states", JointState, states.on_message, queue_size=1)
    config = SkillsConfig.from_dict(read_yaml(ROOT / "config" / "cells" / "ur10" / "skills.yaml")["skills"])
    manager = SkillsManager(SkillContext.over(config, ros_robot(states, {}), locations))
    group = robot.group(config.group)
    while states.positions(group.joint_names) is None:
        time.sleep(0.01)
    assert manager.run("start_configuration", {"name": "trajectory_tracking"})
    assert manager.run("move_joints", {"joints": A.tolist()})
    base = robot.model.rigid_transform("world", group.config.base_link)

    framework = {"start": [], "end": [], "send_result": [], "planning": [], "skill": [], "dp": [], "dr": []}
    for k in range(count):
        goal = B if k % 2 == 0 else A
        outcome = manager.run("move_joints", {"joints": goal.tolist()})
        if not outcome or outcome.first_command_at is None or outcome.result_at is None:
            raise SystemExit(f"skill {k} failed: {outcome.message}")
        finished = outcome.started_at + outcome.actual_duration
        framework["start"].append(outcome.first_command_at - outcome.started_at - outcome.planning_time)
        framework["planning"].append(outcome.planning_time)
        framework["end"].append(finished - outcome.result_at)
        framework["send_result"].append(outcome.result_at - outcome.first_command_at)
        framework["skill"].append(outcome.actual_duration)
        final = np.array(outcome.data["final"])
        dp, dr = pose_error(base @ group.fk(final), base @ group.fk(goal))
        framework["dp"].append(dp)
        framework["dr"].append(dr)

    # the bare client: the same two trajectories, planned once, sent by a SimpleActionClient
    context = locations.context(config.group)
    there = context.plan_to_joints(B[None], A).trajectory
    back = context.plan_to_joints(A[None], B).trajectory
    client = actionlib.SimpleActionClient(
        "/pos_joint_traj_controller/follow_joint_trajectory", FollowJointTrajectoryAction
    )
    client.wait_for_server(rospy.Duration(10))
    bare = {"send_result": [], "end": []}
    done_at = [0.0]

    def on_done(state, result):
        done_at[0] = time.monotonic()

    for k in range(count):
        trajectory = there if k % 2 == 0 else back
        goal = FollowJointTrajectoryGoal(trajectory=trajectory_msg(trajectory))
        client.send_goal(goal, done_cb=on_done)
        sent = time.monotonic()
        client.wait_for_result(rospy.Duration(30))
        returned = time.monotonic()
        bare["send_result"].append(done_at[0] - sent)
        bare["end"].append(returned - done_at[0])
    ms = {k: summary([1000 * v for v in vals]) for k, vals in framework.items() if k not in ("dp", "dr")}
    return {
        "skills": count,
        "framework_ms": ms,
        "bare_ms": {k: summary([1000 * v for v in vals]) for k, vals in bare.items()},
        "final_pose": {"max_mm": 1000 * max(framework["dp"]), "max_deg": float(np.degrees(max(framework["dr"])))},
    }


def table(figures: dict) -> None:
    f, b = figures["framework_ms"], figures["bare_ms"]

    def row(name: str, s: dict) -> str:
        return f"{name:44s} median {s['median']:8.2f} ms  p95 {s['p95']:8.2f} ms"

    print(f"{figures['skills']} move_joints skills (framework) and as many trajectories (bare client), same run")
    print(row("framework: skill start -> first point sent", f["start"]))
    print(row("framework: planning (apart)", f["planning"]))
    print(row("framework: result -> skill outcome", f["end"]))
    print(row("framework: first point sent -> result", f["send_result"]))
    print(row("bare client: sent -> result", b["send_result"]))
    print(row("bare client: result -> wait_for_result returns", b["end"]))
    p = figures["final_pose"]
    print(f"final pose, FK of the reached joints vs the goal's: worst {p['max_mm']:.2e} mm, {p['max_deg']:.2e} deg")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skills", type=int, default=100)
    args = parser.parse_args()
    with launched("sim_cell.launch", "execution_bench_roslaunch.log"):
        import rospy

        rospy.init_node("execution_bench", disable_signals=True)
        figures = run(args.skills)
        table(figures)
        print("JSON " + json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
