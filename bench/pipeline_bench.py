#!/usr/bin/env python3
"""Perception pipeline (BENCHMARKS.md section 5): a 300,000-point cloud through every heuristic.

The simulated depth camera (680 x 480, noise 2 mm, 1 % outliers) looks at the UR10 cell: the table,
a crate and a barrier on it, the floor and two walls, so that 300,000 rays hit. The cloud goes out as a
sensor_msgs/PointCloud2 and back (what the server decodes), then through the shipped pipeline's
heuristics (retrieval, voxel grid, statistical outliers, centroid, self filter and OctoMap), then a
plan from `scan` to `goal` in the resulting scene. Two pipelines alternate, run by run: the shipped
one and the one before issue 37 ("statistical": PCL's statistical outlier removal where the shipped
one removes small clusters). Each run is counted against the camera's ground truth (which points are
strays): the surface voxels the OctoMap keeps, of those in view and off the robot, and the isolated
stray voxels (no surface point in them or their 26 neighbours) it keeps. Baselines in the same run:
the raw cloud inserted into the OctoMap unfiltered, ray-cast (as MoveIt's occupancy map updater) and
end points only. Per stage: median and p95 over the runs; voxel counts; plan time with each scene.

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
from manipulation_framework.scene.self_filter import on_robot  # noqa: E402
from manipulation_framework.sim.depth_camera import CameraConfig, DepthCamera  # noqa: E402
from manipulation_framework.sim.ground_truth import SimObject, SimWorld  # noqa: E402

PIPELINE = ROOT / "config" / "cells" / "ur10" / "pipeline.yaml"
CAMERA_FILE = ROOT / "config" / "cells" / "ur10" / "camera.yaml"
#: the stages from the cloud to the scene; each pipeline has one of the two filters
CLOUD_STAGES = ["PointCloudRetrieval", "PointCloudDownsamplingFilter", "PointCloudClusterFilter",
                "PointCloudOutliersFilter", "PointCloudCentroid", "PointCloudOctomap"]  # fmt: skip
#: the statistical filter's parameters as the pipeline shipped them before issue 37
STATISTICAL = {"neighbours": 8, "std_multiplier": 2.0}


def summary(values) -> dict:
    arr = np.asarray(values, dtype=float) * 1000.0
    return {"median_ms": float(np.median(arr)), "p95_ms": float(np.percentile(arr, 95)), "n": len(arr)}


class MessageSource:
    """The camera's cloud as a PointCloud2, rendered before each run (the sensor's time is not the
    pipeline's), with its ground truth (`strays`); `wait` decodes it, as the server's subscriber does."""

    def __init__(self, camera: DepthCamera) -> None:
        self.camera, self.msg, self.last, self.strays = camera, None, None, None

    def render(self) -> None:
        cloud, self.strays = self.camera.capture_labelled()
        self.msg = cloud_msg(cloud.points, self.camera.config.frame)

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
    source.world = world
    env = PipelineEnv(scene, planning, frames, source)
    pipelines = {}
    for name in ("shipped", "statistical"):
        doc = read_yaml(PIPELINE)
        steps = doc["pipeline"]
        if name == "statistical":  # the filter before issue 37, in the place of the cluster filter
            at = next(i for i, step in enumerate(steps) if "PointCloudClusterFilter" in step)
            steps[at] = {"PointCloudOutliersFilter": STATISTICAL}
        at = next(i for i, step in enumerate(steps) if "PointCloudOctomap" in step)
        steps.insert(at, {"PointCloudCentroid": {}})  # every heuristic of the paper
        pipelines[name] = MotionPipeline(pipeline_from_dict(doc, str(PIPELINE)))
    scan = resolve(pipelines["shipped"].config.moves["scan"], group, frames).pose
    start = group.ik(scan).solutions[0]
    scene.set_robot_state(dict(zip(group.joint_names, start)))
    return env, pipelines, source


def ground_truth(env, source: MessageSource, max_range: float, self_padding: float) -> dict:
    """Against the camera's labels: the share of the surface voxels in view (off the robot) that the
    OctoMap holds, and of the isolated stray voxels (no surface point in them or next to them)."""
    cloud = source.last.transformed(env.frames.transform(env.scene.frame, source.last.frame), env.scene.frame)
    octomap = env.scene.snapshot().octomap
    res = octomap.resolution
    points, strays = cloud.points, source.strays
    view = np.linalg.norm(points - cloud.origin, axis=1) <= max_range
    view &= ~on_robot(env.scene.body, env.scene.snapshot().robot_state, points, self_padding)
    keys = np.floor(points / res).astype(np.int64)
    surface = {tuple(k) for k in keys[view & ~strays]}
    near = {(a + i, b + j, c + k) for a, b, c in surface for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)}
    isolated = {tuple(k) for k in keys[view & strays]} - near
    centres, halves = octomap.occupied_voxels
    occupied = set()
    for centre, half in zip(centres, halves):
        lo = np.round((centre - half) / res).astype(int)
        n = int(round(2 * half / res))
        occupied |= {(lo[0] + i, lo[1] + j, lo[2] + k) for i in range(n) for j in range(n) for k in range(n)}
    return {
        "surface_voxels": len(surface),
        "surface_kept": len(surface & occupied) / max(len(surface), 1),
        "stray_voxels": len(isolated),
        "strays_kept": len(isolated & occupied),
        "strays_removed": 1.0 - len(isolated & occupied) / max(len(isolated), 1),
    }


def octomap_params(pipeline: MotionPipeline) -> tuple[float, float]:
    """The OctoMap stage's max_range and self_padding in `pipeline`."""
    stage = next(h for h in pipeline.config.steps if h.name == "PointCloudOctomap")
    return stage.params.max_range, stage.params.self_padding


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--baseline-runs", type=int, default=3)
    args = parser.parse_args()
    env, pipelines, source = setup()
    request = MoveRequest(mode="WPC", move="goal", execute=False)
    source.render()
    for pipeline in pipelines.values():
        pipeline.run(request, env)  # warm: pair tables, caches
    rows = {
        name: {"stages": {}, "latency": [], "voxels": [], "counts": {}, "planned": 0, "truth": []} for name in pipelines
    }
    for _ in range(args.runs):
        source.render()  # one view, through each pipeline in turn
        for name, pipeline in pipelines.items():
            row = rows[name]
            result = pipeline.run(request, env)
            times = {t.name: t.seconds for t in result.timings}
            if "Planning" not in times:  # the cloud stages failed: nothing to time
                raise SystemExit(f"{name}: run failed before planning: {result.message}")
            row["planned"] += bool(result)
            for stage, seconds in times.items():
                if stage in (*CLOUD_STAGES, "Planning"):
                    row["stages"].setdefault(stage, []).append(seconds)
            row["latency"].append(sum(times.get(n, 0.0) for n in CLOUD_STAGES))
            row["voxels"].append(result.notes["octomap_voxels"])
            row["counts"] = {k: v for k, v in result.notes.items() if k.startswith("points")}
            row["truth"].append(ground_truth(env, source, *octomap_params(pipeline)))
    raw_points = source.last.transformed(env.frames.transform(env.scene.frame, source.last.frame), env.scene.frame)
    goal = resolve(pipelines["shipped"].config.moves["goal"], env.planning.group, env.frames).pose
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
    # the same world as boxes (what the camera sees, less the table the self filter takes out): a plan
    # among primitives, each with a new checker as each view makes one
    env.scene.clear_octomap()
    boxes = [o for o in source.world.objects() if o.name not in ("crate", "table")]
    plans, ok = [], 0
    for k in range(max(args.runs, 5)):
        env.scene.add_objects([make_object(f"{o.name}_{k}", [(o.shape, np.eye(4))], o.pose) for o in boxes])
        t0 = time.perf_counter()
        ok += bool(env.planning.plan_to_pose(goal))
        plans.append(time.perf_counter() - t0)
        env.scene.remove_objects([f"{o.name}_{k}" for o in boxes])
    baselines["the world as boxes"] = {"plan": summary(plans), "planned": ok, "runs": len(plans)}
    out = {"pipelines": {}, "baselines": baselines, "runs": args.runs}
    for name, row in rows.items():
        truth = row["truth"]
        out["pipelines"][name] = {
            "points": row["counts"],
            "stages": {stage: summary(v) for stage, v in row["stages"].items()},
            "cloud_to_scene": summary(row["latency"]),
            "voxels": int(np.median(row["voxels"])),
            "planned": row["planned"],
            "surface_kept": float(np.mean([t["surface_kept"] for t in truth])),
            "stray_voxels": float(np.mean([t["stray_voxels"] for t in truth])),
            "strays_kept": float(np.mean([t["strays_kept"] for t in truth])),
            "strays_removed": float(np.mean([t["strays_removed"] for t in truth])),
            "ratio_cloud_to_scene_vs_raw_ray_cast": float(np.median(row["latency"]))
            / (baselines["raw, ray-cast"]["insert"]["median_ms"] / 1000.0),
        }
    for name, r in out["pipelines"].items():
        print(f"== {name}: cloud {r['points']}")
        print(f"{'stage':<30} {'median ms':>10} {'p95 ms':>8}")
        for stage, st in r["stages"].items():
            print(f"{stage:<30} {st['median_ms']:10.1f} {st['p95_ms']:8.1f}")
        c = r["cloud_to_scene"]
        print(f"{'cloud -> scene (filtered)':<30} {c['median_ms']:10.1f} {c['p95_ms']:8.1f}   voxels {r['voxels']}")
        print(f"planned {r['planned']} of {args.runs} (Planning: the distance grid of the new map, the search, timing)")
        print(
            f"ground truth: surface voxels kept {100 * r['surface_kept']:.2f} %; isolated stray voxels "
            f"{r['stray_voxels']:.0f} per view, {r['strays_kept']:.1f} kept ({100 * r['strays_removed']:.1f} % removed)"
        )
        print(f"ratio cloud->scene / raw ray-cast insertion: {r['ratio_cloud_to_scene_vs_raw_ray_cast']:.3f}")
    b = baselines.pop("the world as boxes")
    print(
        f"{'plan among boxes (same world)':<30} {b['plan']['median_ms']:10.1f} {b['plan']['p95_ms']:8.1f}   "
        f"planned {b['planned']} of {b['runs']}"
    )
    out["boxes"] = b
    for name, b in baselines.items():
        print(
            f"{'baseline ' + name:<30} {b['insert']['median_ms']:10.1f} {b['insert']['p95_ms']:8.1f}   "
            f"voxels {b['voxels']}; plan {b['plan']['median_ms']:.0f} ms ({'ok' if b['plan_ok'] else 'failed'})"
        )
    print("JSON " + json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
