#!/usr/bin/env python3
"""Perception pipeline (BENCHMARKS.md section 5): a 300,000-point cloud through every heuristic.

The simulated depth camera (680 x 480, noise 2 mm, 1 % outliers) looks at the UR10 cell: the table,
a crate and a barrier on it, the floor and two walls, so that 300,000 rays hit. The cloud goes out as a
sensor_msgs/PointCloud2 and back (what the server decodes), then through the shipped pipeline's
heuristics (retrieval, voxel grid, statistical outliers, centroid, self filter and OctoMap), then a
plan from `scan` to `goal` in the resulting scene. Baselines in the same run: the raw cloud
inserted into the OctoMap unfiltered, ray-cast (as MoveIt's occupancy map updater) and end points
only. Per stage: median and p95 over the runs; voxel counts; plan time with each scene.

Usage:  python bench/pipeline_bench.py [--runs 10] [--baseline-runs 3]
Prints a table and one JSON line (prefix "JSON ").
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT / "src"))

from manipulation_framework.locations.transforms import SceneFrames  # noqa: E402
from manipulation_framework.model.geometry import transform  # noqa: E402
from manipulation_framework.model.point_cloud import PointCloud  # noqa: E402
from manipulation_framework.model.shapes import Box  # noqa: E402
from manipulation_framework.model.yaml_file import read_yaml  # noqa: E402
from manipulation_framework.pipeline.config import pipeline_from_dict  # noqa: E402
from manipulation_framework.pipeline.heuristic import PipelineEnv  # noqa: E402
from manipulation_framework.pipeline.moves import resolve  # noqa: E402
from manipulation_framework.pipeline.runner import MotionPipeline, MoveRequest  # noqa: E402
from manipulation_framework.planning.context import PlanningContext  # noqa: E402
from manipulation_framework.planning.params import PlanningParams  # noqa: E402
from manipulation_framework.robot.body import RobotBody  # noqa: E402
from manipulation_framework.robot.config import load_robot  # noqa: E402
from manipulation_framework.ros.point_cloud import cloud_msg, cloud_points  # noqa: E402
from manipulation_framework.scene.acm import default_allowed  # noqa: E402
from manipulation_framework.scene.objects import make_object  # noqa: E402
from manipulation_framework.scene.planning_scene import PlanningScene  # noqa: E402
from manipulation_framework.sim.depth_camera import CameraConfig, DepthCamera  # noqa: E402
from manipulation_framework.sim.world import SimObject, SimWorld  # noqa: E402

PIPELINE = ROOT / "config" / "cells" / "ur10" / "pipeline.yaml"
CAMERA_FILE = ROOT / "config" / "cells" / "ur10" / "camera.yaml"
CLOUD_STAGES = ["PointCloudRetrieval", "PointCloudDownsamplingFilter", "PointCloudOutliersFilter",
                "PointCloudCentroid", "PointCloudOctomap"]  # fmt: skip


def summary(values) -> dict:
    arr = np.asarray(values, dtype=float) * 1000.0
    return {"median_ms": float(np.median(arr)), "p95_ms": float(np.percentile(arr, 95)), "n": len(arr)}


class MessageSource:
    """The camera's cloud as a PointCloud2, rendered before each run (the sensor's time is not the
    pipeline's); `wait` decodes it, as the server's subscriber does."""

    def __init__(self, camera: DepthCamera) -> None:
        self.camera, self.msg, self.last = camera, None, None

    def render(self) -> None:
        self.msg = cloud_msg(self.camera.capture().points, self.camera.config.frame)

    def wait(self, topic: str, timeout: float) -> PointCloud:
        self.last = PointCloud(cloud_points(self.msg), self.msg.header.frame_id)
        return self.last


def setup():
    robot = load_robot(ROOT / "config" / "cells" / "ur10" / "cell.yaml")
    body = RobotBody(robot.model)
    scene = PlanningScene(body, default_allowed(body, robot.urdf, samples=300))
    crate = SimObject("crate", Box((0.2, 0.2, 0.3)), transform(None, (0.7, 0.0, 0.95)))
    scene.add_object(make_object("crate", [(crate.shape, np.eye(4))], crate.pose))
    group = robot.group("manipulator")
    planning = PlanningContext(scene, group, PlanningParams(random_seed=1))
    camera_doc = read_yaml(CAMERA_FILE)
    camera_doc.update(width=680, height=480)  # 326,400 rays: 300,000 of them hit
    camera = CameraConfig.from_dict(camera_doc)
    frames = SceneFrames(scene, {camera.frame: (camera.parent_frame, camera.pose)})
    world = SimWorld(
        [
            crate,
            SimObject("barrier", Box((0.7, 0.04, 0.6)), transform(None, (0.55, 0.0, 1.1))),
            # the cell's table (a fixture: the self filter takes it out), the floor and two walls
            SimObject("table", Box((1.6, 1.2, 0.8)), transform(None, (0.0, 0.0, 0.4))),
            SimObject("floor", Box((12.0, 12.0, 0.02)), transform(None, (0.0, 0.0, -0.01))),
            SimObject("back_wall", Box((0.05, 12.0, 8.0)), transform(None, (-1.6, 0.0, 1.5))),
            SimObject("side_wall", Box((12.0, 0.05, 8.0)), transform(None, (0.0, -1.8, 1.5))),
        ]
    )
    source = MessageSource(DepthCamera(camera, world))
    env = PipelineEnv(scene, planning, frames, source)
    doc = read_yaml(PIPELINE)
    doc["pipeline"].insert(3, {"PointCloudCentroid": {}})  # every heuristic of the paper
    pipeline = MotionPipeline(pipeline_from_dict(doc, str(PIPELINE)))
    scan = resolve(pipeline.config.moves["scan"], group, frames).pose
    start = group.ik(scan).solutions[0]
    scene.set_robot_state(dict(zip(group.joint_names, start)))
    return env, pipeline, source


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--baseline-runs", type=int, default=3)
    args = parser.parse_args()
    env, pipeline, source = setup()
    request = MoveRequest(mode="WPC", move="goal", execute=False)
    source.render()
    pipeline.run(request, env)  # warm: pair tables, caches
    stages = {name: [] for name in [*CLOUD_STAGES, "Planning"]}
    latency, voxels, counts, planned = [], [], {}, 0
    for _ in range(args.runs):
        source.render()
        result = pipeline.run(request, env)
        times = {t.name: t.seconds for t in result.timings}
        if "Planning" not in times:  # the cloud stages failed: nothing to time
            raise SystemExit(f"run failed before planning: {result.message}")
        planned += bool(result)
        for name in stages:
            stages[name].append(times[name])
        latency.append(sum(times[n] for n in CLOUD_STAGES))
        voxels.append(result.notes["octomap_voxels"])
        counts = {k: v for k, v in result.notes.items() if k.startswith("points")}
    raw_points = source.last.transformed(env.frames.transform(env.scene.frame, source.last.frame), env.scene.frame)
    goal = resolve(pipeline.config.moves["goal"], env.planning.group, env.frames).pose
    baselines = {}
    for name, ray_cast in (("raw, ray-cast", True), ("raw, end points", False)):
        inserts, plans = [], []
        for _ in range(args.baseline_runs):
            env.scene.clear_octomap()
            if ray_cast:  # into a map that holds something: OctoMap casts every beam
                env.scene.insert_point_cloud(raw_points.points[:1], raw_points.origin)
            t0 = time.perf_counter()
            env.scene.insert_point_cloud(raw_points.points, raw_points.origin)
            inserts.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            plan = env.planning.plan_to_pose(goal)
            plans.append(time.perf_counter() - t0)
        baselines[name] = {
            "insert": summary(inserts),
            "plan": summary(plans),
            "plan_ok": bool(plan),
            "voxels": env.scene.snapshot().octomap.occupied_count,
        }
    out = {
        "points": counts,
        "stages": {name: summary(v) for name, v in stages.items()},
        "cloud_to_scene": summary(latency),
        "voxels": int(np.median(voxels)),
        "planned": f"{planned} of {args.runs}",
        "baselines": baselines,
        "ratio_cloud_to_scene_vs_raw_ray_cast": float(np.median(latency))
        / (baselines["raw, ray-cast"]["insert"]["median_ms"] / 1000.0),
    }
    print(f"cloud: {counts}")
    print(f"{'stage':<30} {'median ms':>10} {'p95 ms':>8}")
    for name, s in out["stages"].items():
        print(f"{name:<30} {s['median_ms']:10.1f} {s['p95_ms']:8.1f}")
    c = out["cloud_to_scene"]
    print(f"{'cloud -> scene (filtered)':<30} {c['median_ms']:10.1f} {c['p95_ms']:8.1f}   voxels {out['voxels']}")
    print(f"planned {out['planned']} (Planning: the distance grid of the new map, the search, timing)")
    for name, b in baselines.items():
        print(
            f"{'baseline ' + name:<30} {b['insert']['median_ms']:10.1f} {b['insert']['p95_ms']:8.1f}   "
            f"voxels {b['voxels']}; plan {b['plan']['median_ms']:.0f} ms ({'ok' if b['plan_ok'] else 'failed'})"
        )
    print(f"ratio cloud->scene filtered / raw ray-cast insertion: {out['ratio_cloud_to_scene_vs_raw_ray_cast']:.3f}")
    print("JSON " + json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
