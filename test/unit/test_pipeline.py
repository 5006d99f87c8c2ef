"""The motion-planning pipeline (second paper): filters, the YAML file, named moves in any frames,
NPC and WPC runs on the UR10 cell with a simulated depth camera, and every refusal."""

import math
from dataclasses import replace

import numpy as np
import pytest
import yaml
from conftest import ROOT
from scipy.spatial import cKDTree

from manipulation_framework.collision import CollisionChecker
from manipulation_framework.collision.sphere_trees import shapes_tree
from manipulation_framework.locations.transforms import SceneFrames
from manipulation_framework.model.codes import Code, code_for
from manipulation_framework.model.errors import PipelineConfigError, PointCloudTimeoutError
from manipulation_framework.model.geometry import Pose, pose_error, transform
from manipulation_framework.model.point_cloud import PointCloud
from manipulation_framework.model.shapes import Box, Cylinder, Mesh
from manipulation_framework.model.yaml_file import read_yaml
from manipulation_framework.pipeline.cloud import (
    cluster_inliers,
    cluster_sizes,
    neighbour_distances,
    statistical_inliers,
    voxel_downsample,
)
from manipulation_framework.pipeline.config import load_pipeline, pipeline_from_dict
from manipulation_framework.pipeline.heuristic import PipelineEnv
from manipulation_framework.pipeline.movers import direct_mover
from manipulation_framework.pipeline.moves import MoveSpec, resolve
from manipulation_framework.pipeline.runner import MotionPipeline, MoveRequest
from manipulation_framework.planning.context import PlanningContext
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.planning.paths import densify
from manipulation_framework.robot.body import RobotBody
from manipulation_framework.scene.acm import default_allowed
from manipulation_framework.scene.objects import make_object
from manipulation_framework.scene.planning_scene import PlanningScene
from manipulation_framework.scene.self_filter import on_robot
from manipulation_framework.sim.adapters import SimJointStates, SimTrajectoryExecutor
from manipulation_framework.sim.cell import SimCell, SimConfig
from manipulation_framework.sim.depth_camera import CameraConfig, DepthCamera, look_at
from manipulation_framework.sim.ground_truth import SimObject, SimWorld

PIPELINE = ROOT / "config" / "cells" / "ur10" / "pipeline.yaml"
HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
#: the barrier only the camera sees: a wall across the way from `scan` to `goal`
BARRIER = SimObject("barrier", Box((0.7, 0.04, 0.6)), transform(None, (0.55, 0.0, 1.1)))
CRATE = SimObject("crate", Box((0.2, 0.2, 0.3)), transform(None, (0.7, 0.0, 0.95)))


CAMERA = CameraConfig(pose=look_at(np.array([1.3, 1.5, 1.9]), (0.55, 0.0, 1.05)), width=320, height=240, seed=1)


class CameraSource:
    """The simulated camera behind a topic, as the ROS edge's subscriber would deliver it."""

    def __init__(self, camera: DepthCamera | None, topic: str = "/sim_camera/points") -> None:
        self.camera, self.topic, self.asked = camera, topic, 0

    def wait(self, topic: str, timeout: float) -> PointCloud:
        self.asked += 1
        if topic != self.topic or self.camera is None:
            raise PointCloudTimeoutError(f"no point cloud on {topic!r} within {timeout} s")
        return self.camera.capture()


@pytest.fixture(scope="module")
def cell(ur10_cell):
    body = RobotBody(ur10_cell.model)
    return ur10_cell, body, default_allowed(body, ur10_cell.urdf, samples=300)


@pytest.fixture
def env(cell):
    robot, body, allowed = cell
    scene = PlanningScene(body, allowed)
    scene.set_robot_state(dict(zip(robot.group("manipulator").joint_names, HOME)))
    scene.add_object(make_object("crate", [(CRATE.shape, np.eye(4))], CRATE.pose))  # the known obstacle
    planning = PlanningContext(scene, robot.group("manipulator"), PlanningParams(random_seed=7))
    frames = SceneFrames(scene, {CAMERA.frame: ("world", CAMERA.pose)})
    camera = DepthCamera(CAMERA, SimWorld([CRATE, BARRIER]))
    return PipelineEnv(scene, planning, frames, CameraSource(camera))


def truth_checker(cell, env, objects=(CRATE, BARRIER)) -> CollisionChecker:
    """A checker of the simulated world's ground truth (the barrier as it is, not as seen)."""
    robot, body, allowed = cell
    truth = PlanningScene(body, allowed)
    for obj in objects:
        truth.add_object(make_object(obj.name, [(obj.shape, np.eye(4))], obj.pose))
    return CollisionChecker(body, truth.snapshot(), robot.group("manipulator").chain)


def clears(checker: CollisionChecker, positions: np.ndarray) -> bool:
    return bool(np.all(checker.valid_states(densify(positions, 0.002))))


# ---- filters -------------------------------------------------------------------------------------
def test_voxel_grid_averages_the_points_of_each_leaf():
    points = np.array([[0.001, 0.001, 0.001], [0.003, 0.005, 0.007], [0.012, 0.0, 0.0], [-0.004, 0.0, 0.0]])
    out = voxel_downsample(points, 0.01)
    assert len(out) == 3
    assert any(np.allclose(p, [0.002, 0.003, 0.004]) for p in out)
    assert any(np.allclose(p, [-0.004, 0.0, 0.0]) for p in out)


def _rows(points: np.ndarray) -> np.ndarray:
    return points[np.lexsort(points.T[::-1])]


def _clouds(rng) -> dict[str, np.ndarray]:
    """Surfaces on and off a 2 cm lattice with strays, a volume, duplicates, and the smallest cloud."""
    u, v = np.meshgrid(np.arange(0, 1.0, 0.02), np.arange(0, 0.6, 0.02))
    wall = np.column_stack([u.ravel(), np.zeros(u.size), v.ravel()])
    tilted = rng.uniform(-0.5, 0.5, (3000, 2)) @ np.array([[1.0, 0.3, 0.2], [0.0, 0.8, -0.6]]) + 2.0
    strays = rng.uniform(-1.0, 3.0, (300, 3))
    return {
        "surfaces and strays": np.vstack([wall, tilted + rng.normal(0, 0.002, tilted.shape), strays]),
        "volume": rng.uniform(-0.3, 0.3, (5000, 3)),
        "large floor (threads)": np.column_stack([rng.uniform(0, 3, (30000, 2)), rng.normal(0, 0.003, 30000)]),
        "duplicates": np.repeat(rng.uniform(0, 0.1, (400, 3)), 3, axis=0),
        "nine points": rng.uniform(0, 1, (9, 3)),
    }


def test_the_compiled_voxel_grid_gives_the_leaves_of_the_general_one(rng):
    image = DepthCamera(CameraConfig(width=160, height=120), SimWorld([SimObject(
        "b", Box((1.0, 1.0, 0.2)), transform(None, (0.0, 0.0, 2.0)))])).capture().points  # fmt: skip
    for name, points in {**_clouds(rng), "depth image": image}.items():
        compiled, general = voxel_downsample(points, 0.02), voxel_downsample(points, 0.02, compiled=False)
        assert compiled.shape == general.shape, name
        assert np.array_equal(_rows(compiled), _rows(general)), name  # the same sums in the same order
    far = np.array([[1e6, 0.0, 0.0], [1e6 + 0.001, 0.0, 0.0], [0.0, 0.0, 0.0]])  # past the compiled keys
    assert len(voxel_downsample(far, 0.01)) == 2


def test_the_compiled_neighbour_search_is_exact(rng):
    for name, points in _clouds(rng).items():
        distances, _ = cKDTree(points).query(points, k=9)
        expected = distances[:, 1:].mean(axis=1)
        assert np.allclose(neighbour_distances(points, 8), expected, rtol=0, atol=1e-12), name
        assert np.allclose(neighbour_distances(points, 8, compiled=False), expected, rtol=0, atol=1e-12), name
        assert np.array_equal(statistical_inliers(points, 8, 1.0), statistical_inliers(points, 8, 1.0, compiled=False))


def test_statistical_outliers_go_and_the_surface_stays(rng):
    plane = np.column_stack([rng.uniform(0, 1, 4000), rng.uniform(0, 1, 4000), rng.normal(0, 0.001, 4000)])
    strays = np.column_stack([rng.uniform(0, 1, (40, 2)), rng.uniform(0.3, 1.0, 40)])  # off the plane
    keep = statistical_inliers(np.vstack([plane, strays]), 20, 2.0)
    assert keep[:4000].mean() > 0.97
    assert keep[4000:].mean() < 0.05


def test_small_clusters_go_and_surfaces_stay_however_close_strays_sit_to_each_other(rng):
    u, v = np.meshgrid(np.arange(0.0, 1.0, 0.02), np.arange(0.0, 1.0, 0.02))
    plane = np.column_stack([u.ravel(), v.ravel(), np.zeros(u.size)])  # a surface sampled every 2 cm
    specks = np.repeat(rng.uniform(2.0, 3.0, (30, 3)), 4, axis=0) + rng.normal(0, 0.004, (120, 3))  # 4 points each
    lone = rng.uniform(-2.0, -1.0, (50, 3))
    keep = cluster_inliers(np.vstack([plane, specks, lone]), tolerance=0.03, min_points=10)
    assert keep[: len(plane)].all()
    assert not keep[len(plane) :].any()
    # two points closer than the tolerance are one cluster wherever the cells fall
    for offset in rng.uniform(-1.0, 1.0, (200, 3)):
        pair = np.array([offset, offset + rng.normal(size=3) * 0.0099 / np.sqrt(3)])
        if np.linalg.norm(pair[1] - pair[0]) < 0.01:
            assert list(cluster_sizes(pair, 0.01)) == [2, 2]
    # far apart: each its own
    assert list(cluster_sizes(np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]]), 0.01)) == [1, 1]
    assert cluster_sizes(np.zeros((0, 3)), 0.01).shape == (0,)


def test_the_camera_labels_its_strays():
    wall = SimObject("w", Box((4.0, 4.0, 0.1)), transform(None, (0.0, 0.0, 2.0)))
    config = CameraConfig(width=64, height=48, noise=0.0, outliers=0.05, horizontal_fov=0.6)
    cloud, strays = DepthCamera(config, SimWorld([wall])).capture_labelled()
    assert strays.sum() == round(0.05 * len(cloud))
    assert np.allclose(cloud.points[~strays, 2], 1.95, atol=1e-9)  # every surface hit is on the wall
    assert np.mean(np.abs(cloud.points[strays, 2] - 1.95) > 0.01) > 0.9  # the strays are not


def test_the_camera_sees_a_box_where_it_is():
    box = SimObject("b", Box((0.2, 0.2, 0.2)), transform(None, (0.0, 0.0, 2.0)))
    config = CameraConfig(width=64, height=48, noise=0.0, outliers=0.0, horizontal_fov=0.6)
    cloud = DepthCamera(config, SimWorld([box])).capture()
    assert len(cloud) > 50
    assert np.allclose(cloud.points[:, 2], 1.9, atol=1e-9)  # the near face, camera looking along +z
    assert np.all(np.abs(cloud.points[:, :2]) <= 0.1 + 1e-9)


def test_the_cameras_outliers_fill_the_views_volume_not_its_apex():
    wall = SimObject("w", Box((20.0, 20.0, 0.05)), transform(None, (0.0, 0.0, 3.0)))  # fills the view
    config = CameraConfig(width=160, height=120, noise=0.0, outliers=0.05, max_range=4.0)
    cloud = DepthCamera(config, SimWorld([wall])).capture().points
    off = cloud[~np.isclose(cloud[:, 2], 2.975, atol=1e-6)]
    assert 0.9 * 0.05 * len(cloud) <= len(off) <= 0.05 * len(cloud)
    # uniform in volume: an eighth lies within half the range (uniform along rays put half there,
    # crowded at the apex where a filter with few neighbours keeps them)
    near = np.linalg.norm(off, axis=1) < 0.5 * config.max_range
    assert 0.06 < near.mean() < 0.2


def test_points_on_the_robot_are_found(cell):
    robot, body, _ = cell
    state = dict(zip(robot.group("manipulator").joint_names, HOME))
    tree = shapes_tree(list(body.links["forearm_link"].shapes))
    pose = body.tree.link_poses(state)["forearm_link"]
    on_forearm = pose[:3, :3] @ tree.centers[tree.leaves[0]] + pose[:3, 3]  # on the link's surface
    # the table (a fixture box, top at z = 0.8) is tested exactly: a part resting on it is seen
    on_table, above_table = [0.6, 0.3, 0.81], [0.6, 0.3, 0.86]
    points = np.array([on_forearm, on_forearm + [0.0, 0.0, 2.0], on_table, above_table])
    assert on_robot(body, state, points, 0.02).tolist() == [True, False, True, False]


def test_the_self_filter_finds_what_testing_every_point_finds(cell):
    robot, body, _ = cell
    state = dict(zip(robot.group("manipulator").joint_names, HOME))
    poses = body.tree.link_poses(state)
    rng = np.random.default_rng(5)
    points = rng.uniform([-1.0, -1.0, 0.5], [1.0, 1.0, 2.0], (20000, 3))  # around the arm and the table
    padding = 0.03
    expected = np.zeros(len(points), dtype=bool)
    cloud = cKDTree(points)
    for name, link in body.links.items():  # every point against every leaf or primitive, no culling
        for shape, origin in link.shapes:
            pose = poses[name] @ origin
            local = (points - pose[:3, 3]) @ pose[:3, :3]
            grow = padding + link.padding
            if isinstance(shape, Box):
                expected |= np.all(np.abs(local) <= 0.5 * np.asarray(shape.size) + grow, axis=1)
            elif isinstance(shape, Cylinder):
                radial = np.hypot(local[:, 0], local[:, 1]) <= shape.radius + grow
                expected |= radial & (np.abs(local[:, 2]) <= 0.5 * shape.length + grow)
            else:
                assert isinstance(shape, Mesh)
                tree = shapes_tree([(shape, np.eye(4))], link.padding)
                centers = tree.centers[tree.leaves] @ pose[:3, :3].T + pose[:3, 3]
                radii = tree.radii[tree.leaves]
                pairs = cloud.sparse_distance_matrix(cKDTree(centers), radii.max() + padding, output_type="ndarray")
                expected[pairs["i"][pairs["v"] <= radii[pairs["j"]] + padding]] = True
    found = on_robot(body, state, points, padding)
    assert expected.sum() > 100 and np.array_equal(found, expected)


# ---- the file ------------------------------------------------------------------------------------
def test_the_shipped_pipeline_loads():
    config = load_pipeline(PIPELINE)
    assert [s.name for s in config.steps][:2] == ["PointCloudRetrieval", "PointCloudDownsamplingFilter"]
    assert {"scan", "goal"} <= set(config.moves)


@pytest.mark.parametrize(
    "doc, words",
    [
        ({"pipeline": [{"NoSuchHeuristic": {}}]}, ["pipeline[0]", "unknown heuristic 'NoSuchHeuristic'"]),
        ({"pipeline": [{"Planning": {"planing_time": 1}}]}, ["pipeline[0] (Planning)", "planing_time"]),
        ({"pipeline": [{"Planning": {"planning_time": "fast"}}]}, ["planning_time", "expected float"]),
        ({"pipeline": [{"PointCloudDownsamplingFilter": {"leaf_size": -1}}]}, ["leaf_size must be > 0"]),
        ({"pipeline": []}, ["non-empty list"]),
        ({"pipeline": [{"Planning": {}}], "moves": {"m": {"BaseFrameIdTF": "world", "Goal": [1]}}}, ["moves.m"]),
        (
            {
                "pipeline": [{"Planning": {}}],
                "moves": {"m": {"BaseFrameIdTF": "w", "ToolFrameIdTF": "t", "Goal": [0] * 7}},
            },
            ["moves.m.Goal", "quaternion"],
        ),
        ({"pipline": []}, ["unknown key", "pipline"]),
        ({"pipeline": [{"Planning": {"planner_id": "NoSuchPlanner"}}]}, ["unknown planner 'NoSuchPlanner'"]),
    ],
)
def test_a_malformed_file_is_refused_naming_the_key_and_reason(doc, words):
    with pytest.raises(PipelineConfigError) as err:
        pipeline_from_dict(doc, "my_pipeline.yaml")
    assert "my_pipeline.yaml" in str(err.value)
    unknown = "unknown heuristic" in str(err.value)
    assert code_for(err.value) == (Code.UNKNOWN_HEURISTIC if unknown else Code.INVALID_PIPELINE)
    for word in words:
        assert word in str(err.value)


def test_reload_serves_the_new_file_and_keeps_the_old_one_on_error(tmp_path, env):
    server = MotionPipeline.from_file(PIPELINE)
    new = tmp_path / "p.yaml"
    new.write_text(
        yaml.safe_dump(
            {
                "pipeline": [{"Planning": {}}],
                "moves": {
                    "only": {
                        "BaseFrameIdTF": "world",
                        "ToolFrameIdTF": "gripper_tcp",
                        "Goal": [0.55, 0.45, 1.15, 1, 0, 0, 0],
                    }
                },
            }
        )
    )
    server.reload(new)
    assert list(server.config.moves) == ["only"]
    new.write_text("pipeline: [ {Planning: {planning_time: 0}} ]")
    with pytest.raises(PipelineConfigError, match="planning_time must be > 0"):
        server.reload(new)
    assert list(server.config.moves) == ["only"]  # the old pipeline still serves
    result = server.run(MoveRequest(move="only", execute=False), env)
    assert result, result.message


# ---- goals in any frames -------------------------------------------------------------------------
def test_a_goal_in_other_frames_is_the_same_end_link_pose(cell, env):
    robot = cell[0]
    group = robot.group("manipulator")
    in_world = MoveSpec("world", "gripper_tcp", (0.55, 0.45, 1.15, 1.0, 0.0, 0.0, 0.0))
    target = resolve(in_world, group, env.frames)
    # the same goal, given as tool0 in the camera's frame
    tool0 = (
        robot.model.rigid_transform("world", "base_link")
        @ target.pose
        @ robot.model.rigid_transform("gripper_tcp", "tool0")
    )
    in_camera = np.linalg.inv(CAMERA.pose) @ tool0
    spec = MoveSpec(CAMERA.frame, "tool0", tuple(Pose.from_matrix(in_camera).to_list()))
    again = resolve(spec, group, env.frames)
    position, angle = pose_error(target.pose, again.pose)
    assert position < 1e-9 and angle < 1e-9


# ---- runs ----------------------------------------------------------------------------------------
def test_npc_plans_around_the_known_obstacle_and_ends_on_the_goal(cell, env):
    server = MotionPipeline.from_file(PIPELINE)
    stored = {}
    env.store = stored.__setitem__
    feedback = []
    result = server.run(MoveRequest(mode="NPC", move="goal", execute=False), env, feedback.append)
    assert result, result.message
    assert "PointCloudRetrieval" not in feedback and feedback[0] == "Planning"
    assert [t.name for t in result.timings if t.skipped][:1] == ["PointCloudRetrieval"]
    assert env.clouds.asked == 0 and env.scene.snapshot().octomap is None
    traj = result.trajectory
    assert clears(truth_checker(cell, env, [CRATE]), traj.positions)
    final = env.planning.group.fk(traj.positions[-1])
    position, angle = pose_error(final, result.target)
    assert position < 1e-4 and math.degrees(angle) < 0.01
    assert stored["~last_trajectory"]["points"][-1]["positions"] == traj.positions[-1].tolist()


def test_wpc_sees_the_barrier_and_clears_it_where_npc_does_not(cell, env):
    server = MotionPipeline.from_file(PIPELINE)
    start = env.planning.group.ik(resolve(server.config.moves["scan"], env.planning.group, env.frames).pose).solutions[
        0
    ]
    env.scene.set_robot_state(dict(zip(env.planning.group.joint_names, start)))
    truth = truth_checker(cell, env)
    blind = server.run(MoveRequest(mode="NPC", move="goal", execute=False), env)
    assert blind, blind.message
    assert not clears(truth, blind.trajectory.positions)  # the barrier is in the way, unseen
    seen = server.run(MoveRequest(mode="WPC", move="goal", execute=False), env)
    assert seen, seen.message
    assert seen.notes["octomap_voxels"] > 100 and seen.notes["points_clustered"] < seen.notes["points_received"]
    assert clears(truth, seen.trajectory.positions)


def test_a_straight_approach_blocked_from_the_solution_reached_is_planned_from_another(cell, env):
    server = MotionPipeline.from_file(PIPELINE)
    group = env.planning.group
    goal = resolve(server.config.moves["goal"], group, env.frames).pose
    pregoal = goal @ transform(None, (0.0, 0.0, -0.1))  # 10 cm back along the tool's z, as PointCloudPregoal puts it
    # start beside one IK solution of the pregoal: the plan is the straight line to it, no search
    solutions = group.ik(pregoal, max_solutions=16).solutions
    free = [q for q in solutions if env.planning.cartesian_path(goal, start=q).fraction == 1.0]
    assert len(free) >= 2
    near = free[0]
    env.scene.set_robot_state(dict(zip(group.joint_names, near + 0.02)))
    first = env.planning.plan_to_pose(pregoal, timed=False)
    assert first and len(first.path) == 2 and np.allclose(first.path[-1], near), first.message
    q = env.planning.cartesian_path(goal, start=first.path[-1]).path[-1]
    wrist = env.scene.body.tree.link_poses(dict(zip(group.joint_names, q)))["wrist_1_link"][:3, 3]
    # a snag where that solution's wrist ends: its straight approach is blocked, others' are not
    snag = make_object("snag", [(Box((0.06, 0.06, 0.06)), np.eye(4))], transform(None, tuple(wrist)))
    env.scene.add_object(snag)
    assert env.planning.plan_to_pose(pregoal, timed=False).path[-1] == pytest.approx(first.path[-1])  # still reached
    assert env.planning.cartesian_path(goal, start=first.path[-1]).fraction < 1.0
    steps = [{"PointCloudPregoal": {"offset": 0.1}}, {"Planning": {"planning_time": 2.0}}]
    pipeline = MotionPipeline(pipeline_from_dict({"pipeline": steps, "moves": read_yaml(PIPELINE)["moves"]}, "p.yaml"))
    result = pipeline.run(MoveRequest(mode="WPC", move="goal", execute=False), env)  # WPC: the pregoal runs
    assert result, result.message
    positions = result.trajectory.positions
    _, body, allowed = cell
    truth = PlanningScene(body, allowed)
    truth.add_objects([make_object("crate", [(CRATE.shape, np.eye(4))], CRATE.pose), snag])
    assert clears(CollisionChecker(body, truth.snapshot(), group.chain), positions)
    position, _ = pose_error(group.fk(positions[-1]), goal)
    assert position < 1e-4
    assert not np.allclose(positions[-1], q, atol=1e-3)  # another solution's line


@pytest.mark.parametrize(
    "request_, code",
    [
        (MoveRequest(mode="WPC", move="nowhere"), Code.UNKNOWN_MOVE),
        (MoveRequest(mode="XPC", move="goal"), Code.INVALID_REQUEST),
        (
            MoveRequest(target=MoveSpec("world", "gripper_tcp", (0.5, 0.0, math.nan, 1, 0, 0, 0))),
            Code.INVALID_GOAL_CONSTRAINTS,
        ),
        (
            MoveRequest(target=MoveSpec("no_frame", "gripper_tcp", (0.5, 0.0, 1.2, 1, 0, 0, 0))),
            Code.FRAME_TRANSFORM_FAILURE,
        ),
        (MoveRequest(target=MoveSpec("world", "table", (0.5, 0.0, 1.2, 1, 0, 0, 0))), Code.FRAME_TRANSFORM_FAILURE),
        (MoveRequest(mode="WPC", move="goal", planner_id="NoSuchPlanner"), Code.UNKNOWN_NAME),
        (MoveRequest(mode="WPC"), Code.INVALID_REQUEST),
    ],
)
def test_bad_goals_are_refused_before_anything_runs(env, request_, code):
    server = MotionPipeline.from_file(PIPELINE)
    result = server.run(request_, env)
    assert result.code == code, result.message
    assert result.timings == [] and env.clouds.asked == 0 and env.scene.snapshot().octomap is None


def test_cloud_problems_have_their_own_codes_and_leave_the_scene_alone(env, tmp_path):
    server = MotionPipeline.from_file(PIPELINE)
    before = env.scene.snapshot()
    env.clouds = CameraSource(None)  # nothing publishes
    assert server.run(MoveRequest(mode="WPC", move="goal"), env).code == Code.POINT_CLOUD_TIMEOUT
    env.clouds = CameraSource(DepthCamera(CameraConfig(frame="unknown_optical"), SimWorld([BARRIER])))
    assert server.run(MoveRequest(mode="WPC", move="goal"), env).code == Code.UNKNOWN_CLOUD_FRAME
    empty = DepthCamera(CAMERA, SimWorld([]))  # looks at nothing: every ray misses
    env.clouds = CameraSource(empty)
    result = server.run(MoveRequest(mode="WPC", move="goal"), env)
    assert result.code == Code.EMPTY_POINT_CLOUD and "PointCloudRetrieval" in result.message
    assert env.scene.snapshot() is before


def test_a_cloud_filtered_to_nothing_is_its_own_error(env, tmp_path):
    far = SimObject("far_wall", Box((0.05, 6.0, 6.0)), transform(None, (-2.5, 0.0, 1.0)))  # beyond max_range
    env.clouds = CameraSource(
        DepthCamera(replace(CAMERA, pose=look_at(np.array([1.3, 0.0, 1.2]), (-2.5, 0, 1.0))), SimWorld([far]))
    )
    server = MotionPipeline.from_file(PIPELINE)
    before = env.scene.snapshot()
    result = server.run(MoveRequest(mode="WPC", move="goal"), env)
    assert result.code == Code.EMPTY_POINT_CLOUD and result.message.startswith("PointCloudOctomap")
    assert env.scene.snapshot() is before


def test_the_goal_names_the_planner(env):
    server = MotionPipeline.from_file(PIPELINE)
    group = env.planning.group
    start = group.ik(resolve(server.config.moves["scan"], group, env.frames).pose).solutions[0]
    env.scene.set_robot_state(dict(zip(group.joint_names, start)))
    env.scene.add_object(make_object("wall", [(BARRIER.shape, np.eye(4))], BARRIER.pose))  # a search is needed
    result = server.run(MoveRequest(move="goal", execute=False, planner_id="RRTConnect"), env)
    assert result and result.notes["planner"] == "RRTConnect"


def test_move_robot_straight_to_the_controller_on_the_simulated_cell(cell, env):
    robot = cell[0]
    sim_doc = read_yaml(ROOT / "config" / "cells" / "ur10" / "sim.yaml")
    sim = SimCell(robot, SimConfig.from_dict(sim_doc["sim"], base_dir=ROOT / "config" / "cells" / "ur10"))
    sim.start()
    try:
        env.move = direct_mover(SimTrajectoryExecutor(sim), SimJointStates(sim), "pos_joint_traj_controller")
        result = MotionPipeline.from_file(PIPELINE).run(MoveRequest(move="scan"), env)
        assert result and result.executed, result.message
        reached = SimJointStates(sim).positions(env.planning.group.joint_names)
        position, angle = pose_error(env.planning.group.fk(reached), result.target)
        assert position < 1e-4 and math.degrees(angle) < 0.01
    finally:
        sim.close()
