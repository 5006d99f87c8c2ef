"""Planning: OMPL planners by name, goal sets, start checks, dense re-check, timing limits, Cartesian lines."""

import ctypes
import logging
import time

import numpy as np
import pytest
from conftest import ROOT, urdf_joint, urdf_link

from manipulation_framework.collision import CHECKERS, CollisionChecker, EdgeCheck, path_free
from manipulation_framework.model.codes import Code
from manipulation_framework.model.errors import ConfigError
from manipulation_framework.model.geometry import Pose, transform
from manipulation_framework.model.shapes import Box
from manipulation_framework.planning import escape
from manipulation_framework.planning.blended_path import BlendedPath
from manipulation_framework.planning.compiled_planners import CompiledRRTConnect, SearchSlots
from manipulation_framework.planning.context import PlanningContext
from manipulation_framework.planning.motion_planner import START_IS_GOAL, STRAIGHT_LINE, MotionPlanner
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.planning.paths import densify, path_length
from manipulation_framework.planning.planners import NEEDS_LAST_VALID, PLANNERS
from manipulation_framework.planning.shortcut import (
    RememberedEdges,
    join_collinear,
    random_shortcuts,
    reduce_vertices,
    shorten,
)
from manipulation_framework.planning.time_parameterization import grid, rest_to_rest, time_optimal
from manipulation_framework.robot.body import RobotBody
from manipulation_framework.robot.chain import KinematicChain
from manipulation_framework.robot.config import load_robot
from manipulation_framework.robot.urdf_model import parse_urdf
from manipulation_framework.scene.acm import AllowedCollisions, default_allowed
from manipulation_framework.scene.objects import make_object
from manipulation_framework.scene.planning_scene import PlanningScene

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
GOAL = np.array([1.5, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
MID = np.array([0.75, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])


@pytest.fixture(scope="module")
def cell(ur10_cell):
    body = RobotBody(ur10_cell.model)
    return ur10_cell, body, default_allowed(body, ur10_cell.urdf, samples=300)


def world_tcp(cell, q):
    robot = cell[0]
    return robot.model.rigid_transform("world", "base_link") @ robot.group("manipulator").fk(q)


@pytest.fixture
def context(cell):
    robot, body, allowed = cell
    scene = PlanningScene(body, allowed)
    wall = make_object("wall", [(Box((0.1, 0.1, 0.6)), np.eye(4))], transform(None, world_tcp(cell, MID)[:3, 3]))
    scene.add_object(wall)
    params = PlanningParams(planner_id="RRTConnect", planning_time=2.0, random_seed=3)
    return PlanningContext(scene, robot.group("manipulator"), params)


def own_checker(context) -> CollisionChecker:
    """A checker of the context's scene that no other plan shares."""
    return CollisionChecker(context.scene.body, context.scene.snapshot(), context.group.chain)


def trajectory_free(context, trajectory, resolution=0.001):
    """What executes is free: every state of the timed trajectory, sampled every `resolution` rad
    (denser than the planner's edges and its own re-check)."""
    return bool(np.all(context.checker().valid_states(densify(trajectory.positions, resolution))))


def densely_free(context, path, resolution=0.004):
    checker = context.checker()
    return all(checker.motion_valid(a, b, resolution) for a, b in zip(path[:-1], path[1:]))


def test_plan_around_an_obstacle_is_free_when_rechecked_densely(context):
    # the path must be free between its samples, at a density above the planner's
    assert not context.checker().motion_valid(HOME, GOAL, 0.01)  # the straight move is blocked
    result = context.plan_to_joints(GOAL[None], start=HOME)
    assert result, result.message
    assert np.allclose(result.path[0], HOME) and np.allclose(result.path[-1], GOAL)
    assert densely_free(context, result.path)
    assert result.trajectory is not None and np.allclose(result.trajectory.positions[-1], GOAL)
    assert result.planning_time > 0 and result.planner == "RRTConnect"


def test_trajectory_stays_within_velocity_and_acceleration_limits(context):
    result = context.plan_to_joints(GOAL[None], start=HOME)
    chain = context.group.chain
    vmax, amax = chain.velocity_limits, np.full(chain.dof, context.params.default_acceleration_limit)
    for traj in (
        result.trajectory,
        rest_to_rest(result.path, chain.joint_names, vmax * 0.5, amax * 0.5, 0.01),
        time_optimal(result.path, chain.joint_names, vmax * 0.5, amax * 0.5, 0.01),
    ):
        scale = 1.0 if traj is result.trajectory else 0.5
        assert np.all(np.abs(traj.velocities) <= vmax * scale * (1 + 1e-6))
        assert np.all(np.abs(traj.accelerations) <= amax * scale * (1 + 1e-6))
        assert np.all(np.diff(traj.times) > 0)
        assert np.allclose(traj.velocities[[0, -1]], 0.0)
        assert np.allclose(traj.positions[0], result.path[0]) and np.allclose(traj.positions[-1], result.path[-1])
        # velocities are the derivative of the positions (to the sampling error)
        fd = np.diff(traj.positions, axis=0) / np.diff(traj.times)[:, None]
        mid = 0.5 * (traj.velocities[1:] + traj.velocities[:-1])
        assert np.max(np.abs(fd - mid)) < 0.05


def test_time_optimal_samples_what_toppra_itself_would():
    # the sampling runs vectorized here: it must give toppra's own answers on the same blended path
    # and grid (its path velocities are compared with the compiled passes' in the next test)
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    from manipulation_framework.planning.time_parameterization import _sampled

    rng = np.random.default_rng(2)
    vmax = amax = np.full(6, 3.0)
    for _ in range(10):
        path = np.cumsum(rng.normal(scale=0.5, size=(int(rng.integers(2, 8)), 6)), axis=0)
        blended = BlendedPath(path, np.full(len(path) - 2, 0.05))
        points = grid(blended)
        limits = [np.stack([-vmax, vmax], axis=1), np.stack([-amax, amax], axis=1)]
        instance = algo.TOPPRA(
            [constraint.JointVelocityConstraint(limits[0]), constraint.JointAccelerationConstraint(limits[1])],
            blended,
            gridpoints=points,
            parametrizer="ParametrizeConstAccel",
        )
        theirs = instance.compute_trajectory(0.0, 0.0)
        t, positions, velocities, accelerations, _ = _sampled(blended, points, instance.problem_data.sd_vec, 0.01)
        assert t[-1] == pytest.approx(theirs.duration)
        assert np.allclose(positions[1:-1], theirs(t[1:-1]))
        assert np.allclose(velocities[1:-1], theirs(t[1:-1], 1))
        inside = (t > 0) & (t < t[-1])  # toppra's own accelerations at the knots take one side
        assert np.mean(np.all(np.isclose(accelerations[inside], theirs(t[inside], 2)), axis=1)) > 0.95
        # and time_optimal itself keeps within the limits
        ours = time_optimal(path, [f"j{k}" for k in range(6)], vmax, amax, 0.01)
        assert ours is not None and np.all(np.abs(ours.velocities) <= vmax * (1 + 1e-9))
        assert np.all(np.abs(ours.accelerations) <= amax * (1 + 1e-9))


def test_compiled_reachability_passes_give_toppras_velocities():
    # the C passes solve the LPs toppra's passes solve, exactly: the same path velocities
    import toppra as ta
    from toppra.interpolator import propose_gridpoints

    from manipulation_framework.planning import reachability
    from manipulation_framework.planning.time_parameterization import _toppra_velocities

    rng = np.random.default_rng(7)
    for trial in range(12):
        dof = 6 + trial % 2
        waypoints = np.cumsum(rng.uniform(-0.6, 0.6, (int(rng.integers(3, 10)), dof)), axis=0)
        if trial % 3:
            path = BlendedPath(waypoints, np.full(len(waypoints) - 2, 0.05))
            points = grid(path)
        else:  # toppra's own spline: the passes take any path
            s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))])
            path = ta.SplineInterpolator(s / s[-1], waypoints, bc_type="clamped")
            points = propose_gridpoints(path, max_err_threshold=1e-3, min_nb_points=100)
        vmax, amax = rng.uniform(1.0, 3.0, dof), rng.uniform(2.0, 8.0, dof)
        ours = reachability.path_velocities(points, path(points, 1), path(points, 2), vmax, amax)
        theirs = _toppra_velocities(path, points, vmax, amax)
        assert theirs is not None and ours[0] == 0.0 and ours[-1] == 0.0
        # where a blend meets a straight piece the forward pass may settle a hair lower than toppra's
        # solver (both within the limits); the durations agree
        assert np.max(np.abs(ours - theirs)) <= 5e-4 * np.max(theirs), trial
        duration = [float(np.sum(2 * np.diff(points) / (v[:-1] + v[1:]))) for v in (ours, theirs)]
        assert duration[0] == pytest.approx(duration[1], rel=1e-5)


def test_timing_many_paths_adds_no_log_handlers(context):
    # a soak found toppra's setup_logging() called per path: one more handler (and copy of each
    # warning) every time, for the life of the process
    result = context.plan_to_joints(GOAL[None], start=HOME)
    chain = context.group.chain
    vmax, amax = chain.velocity_limits, np.full(chain.dof, context.params.default_acceleration_limit)
    toppra_log = logging.getLogger("toppra")
    time_optimal(result.path, chain.joint_names, vmax, amax, 0.01)
    before = (list(toppra_log.handlers), list(logging.getLogger().handlers))
    for _ in range(3):
        time_optimal(result.path, chain.joint_names, vmax, amax, 0.01)
    assert (list(toppra_log.handlers), list(logging.getLogger().handlers)) == before


def distance_to_polyline(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Each point's joint-space distance to the nearest edge of `path`."""
    best = np.full(len(points), np.inf)
    for a, b in zip(path[:-1], path[1:]):
        u = np.clip((points - a) @ (b - a) / float((b - a) @ (b - a)), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(a + u[:, None] * (b - a) - points, axis=1))
    return best


def test_a_blended_path_keeps_to_its_edges_but_within_the_tolerance_of_its_corners():
    rng = np.random.default_rng(5)
    for _ in range(20):
        waypoints = np.cumsum(rng.normal(scale=0.4, size=(int(rng.integers(3, 8)), 6)), axis=0)
        tolerance = float(rng.uniform(0.01, 0.2))
        blended = BlendedPath(waypoints, np.full(len(waypoints) - 2, tolerance))
        s = np.linspace(0.0, blended.length, 4001)
        points, tangents = blended(s), blended(s, 1)
        assert np.allclose(points[[0, -1]], waypoints[[0, -1]])
        assert np.allclose(np.linalg.norm(tangents, axis=1), 1.0)
        # by arc length (chords no longer than the arcs), and no jump in the tangent
        h, curvature = s[1] - s[0], np.max(np.linalg.norm(blended(s, 2), axis=1))
        assert np.max(np.linalg.norm(np.diff(points, axis=0), axis=1)) <= h * (1 + 1e-9)
        assert np.max(np.linalg.norm(np.diff(tangents, axis=0), axis=1)) <= h * curvature * (1 + 1e-6)
        on_blend = np.zeros(len(s), dtype=bool)
        for corner in blended.corners:
            on_blend |= (s > corner.start) & (s < corner.end)
            middle = blended(0.5 * (corner.start + corner.end))[0]
            assert np.linalg.norm(middle - waypoints[corner.waypoint]) <= tolerance * (1 + 1e-9)
        off = distance_to_polyline(points, waypoints)
        assert np.max(off[~on_blend]) < 1e-9  # off the blends, on the path's own edges
        assert np.max(off[on_blend]) <= tolerance * (1 + 1e-9) and np.max(off[on_blend]) > 0.0


def test_a_blend_into_an_obstacle_is_narrowed_or_its_corner_taken_at_rest(cell):
    # a corner's blend cuts through a small box that both edges of the corner pass clear of: the
    # trajectory timed without its check would hit it; the certified one keeps clear
    robot, body, allowed = cell
    scene = PlanningScene(body, allowed)
    corner = HOME + np.array([0.0, -0.6, 0.0, 0.0, 0.0, 0.0])  # the shoulder, then the elbow
    path = np.stack([HOME, corner, corner + np.array([0.0, 0.0, 0.8, 0.0, 0.0, 0.0])])
    blended = BlendedPath(path, np.array([0.5]))
    inside = blended(0.5 * (blended.corners[0].start + blended.corners[0].end))[0]
    post = make_object("post", [(Box((0.03, 0.03, 0.03)), np.eye(4))], transform(None, world_tcp(cell, inside)[:3, 3]))
    scene.add_object(post)
    context = PlanningContext(scene, robot.group("manipulator"), PlanningParams(path_tolerance=0.5))
    checker = context.checker()
    edges = checker.edge_check(0.01)
    assert edges(path[0], path[1]) and edges(path[1], path[2])  # the path itself is free
    assert not checker.is_valid(inside)
    chain = context.group.chain
    vmax, amax = chain.velocity_limits, np.full(chain.dof, context.params.default_acceleration_limit)
    unchecked = time_optimal(path, chain.joint_names, vmax, amax, 0.01, tolerance=0.5)
    assert not trajectory_free(context, unchecked)
    certified = context.parameterize(path, checker)
    assert trajectory_free(context, certified)
    assert np.allclose(certified.positions[[0, -1]], path[[0, -1]])
    # it comes closer to the corner than the blend that failed
    closest = np.min(np.linalg.norm(certified.positions - corner, axis=1))
    assert closest < np.min(np.linalg.norm(unchecked.positions - corner, axis=1))


def test_velocity_scaling_slows_the_trajectory(context):
    fast = context.plan_to_joints(MID[None] * 0 + HOME + 0.3, start=HOME)
    context.params = PlanningParams(max_velocity_scaling_factor=0.25, max_acceleration_scaling_factor=0.25)
    slow = context.plan_to_joints(HOME[None] + 0.3, start=HOME)
    # a move this short is bound by acceleration alone: a quarter of it takes 1 / sqrt(0.25) = 2
    # times as long (toppra's own passes gave a hair more by rounding)
    assert fast and slow and slow.trajectory.duration == pytest.approx(2.0 * fast.trajectory.duration, rel=1e-3)


def test_goal_set_reaches_a_free_goal(context, cell):
    blocked = world_tcp(cell, GOAL)
    context.scene.add_object(make_object("on_goal", [(Box((0.2, 0.2, 0.2)), np.eye(4))], blocked))
    other = HOME.copy()
    other[0] = -1.0
    result = context.plan_to_joints(np.stack([GOAL, other]), start=HOME)
    assert result and result.goal_index == 1 and np.allclose(result.path[-1], other)
    only_blocked = context.plan_to_joints(GOAL[None], start=HOME)
    assert only_blocked.code == Code.GOAL_IN_COLLISION and "on_goal" in only_blocked.message


def test_bad_starts_and_goals_get_clear_codes(context, cell):
    chain = context.group.chain
    slightly = HOME.copy()
    slightly[5] = chain.upper[5] + 1e-3  # a driver's reading a hair past the limit: planned from the limit
    res = context.plan_to_joints(GOAL[None], start=slightly)
    assert res, res.message
    assert res.path[0][5] == chain.upper[5] and "start: joint 'wrist_3_joint'" in res.message
    assert "within start_state_max_bounds_error" in res.message
    slightly[5] = chain.upper[5] + 0.1
    res = context.plan_to_joints(GOAL[None], start=slightly)
    assert res.code == Code.INVALID_ROBOT_STATE and "outside its limits" in res.message
    assert "wrist_3_joint" in res.message and "it is not moved" in res.message
    touching = context.plan_to_joints(GOAL[None], start=MID)
    assert touching.code == Code.START_STATE_IN_COLLISION and "wall" in touching.message
    beyond = GOAL.copy()
    beyond[2] = 4.0
    res = context.plan_to_joints(beyond[None], start=HOME)
    assert res.code == Code.INVALID_GOAL_CONSTRAINTS and "outside its limits" in res.message
    res = context.plan_to_joints(np.array([[np.nan] * 6]), start=HOME)
    assert res.code == Code.INVALID_GOAL_CONSTRAINTS
    res = context.plan_to_joints(GOAL[None], start=np.zeros(3))
    assert res.code == Code.INVALID_ROBOT_STATE


def test_plan_to_pose_and_unreachable_pose(context):
    target = context.group.fk(GOAL)
    result = context.plan_to_pose(Pose.from_matrix(target), start=HOME)
    assert result, result.message
    assert np.allclose(context.group.fk(result.path[-1]), target, atol=1e-6)
    far = context.plan_to_pose(Pose((4.0, 0.0, 0.0)), start=HOME)
    assert far.code == Code.NO_IK_SOLUTION
    bad = context.plan_to_pose(Pose((0, 0, 0), (0, 0, 0, 0)), start=HOME)
    assert bad.code == Code.INVALID_GOAL_CONSTRAINTS


@pytest.mark.parametrize("planner", PLANNERS.names())
def test_every_planner_by_name_plans_past_a_block(context, cell, planner):
    # the straight line is blocked, so the path comes from a search by the planner named
    settings = {"range": 0.6} if "range" in PLANNERS.get(planner).settings else {}  # OMPL's ~6 rad is slow here
    # one tree in 6 joints of 4 pi each: RRT and RRT* find the way round in about 3 of 4 one-second
    # attempts (the optimising ones always use the whole second); the best of six is kept
    attempts = 6 if planner in ("RRT", "RRTstar", "InformedRRTstar") else 1
    # PRM grows its roadmap in a thread of its own and stops when it connects (60 ms here, idle):
    # on a busy machine that thread may get little of the second
    budget = 5.0 if planner == "PRM" else 1.0
    context.params = PlanningParams(
        planner_id=planner,
        planner_settings=settings,
        planning_time=budget,
        num_planning_attempts=attempts,
        random_seed=3,
    )
    context.scene.remove_object("wall")  # a block at the TCP halfway: a detour the one-tree planners find
    block = make_object("block", [(Box((0.08, 0.08, 0.08)), np.eye(4))], transform(None, world_tcp(cell, MID)[:3, 3]))
    context.scene.add_object(block)
    assert not context.checker().motion_valid(HOME, GOAL, 0.01)
    result = context.plan_to_joints(GOAL[None], start=HOME)
    if planner in NEEDS_LAST_VALID and not result:
        # these check state by state through Python (see planners.NEEDS_LAST_VALID): they may run
        # out of time, and must then say so
        assert result.code == Code.TIMED_OUT and planner in result.message
        return
    assert result, f"{planner}: {result.message}"
    assert result.planner == planner and planner in result.message
    assert len(result.path) > 2 and np.array_equal(result.path[-1], GOAL)
    assert trajectory_free(context, result.trajectory)


def test_a_plan_with_a_random_seed_is_reproducible(context):
    # the default planner, its search and its shortcuts: a generator per plan, none per process
    paths = []
    for seed in (11, 11, 12):
        context.params = PlanningParams(random_seed=seed)
        result = context.plan_to_joints(GOAL[None], start=HOME)
        assert result and result.planner == "CompiledRRTConnect", result.message
        paths.append(result.path)
    assert np.array_equal(paths[0], paths[1])
    assert not (paths[2].shape == paths[0].shape and np.array_equal(paths[2], paths[0]))


def test_importing_the_planning_layer_changes_nothing_of_ompl():
    import subprocess
    import sys

    script = (
        "from ompl import util as ou; before = ou.getLogLevel()\n"
        "import manipulation_framework.planning.context, manipulation_framework.planning.planners\n"
        "print(before == ou.getLogLevel())"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True", out.stderr


def test_the_result_names_who_planned(context):
    context.params = PlanningParams(random_seed=3)
    assert context.plan_to_joints(GOAL[None], start=HOME).planner == "CompiledRRTConnect"  # the default
    near = HOME + np.array([0.2, 0, 0, 0, 0, 0])
    assert context.plan_to_joints(near[None], start=HOME).planner == STRAIGHT_LINE
    assert context.plan_to_joints(HOME[None], start=HOME).planner == START_IS_GOAL


def test_unknown_planner(context):
    context.params = PlanningParams(planner_id="Teleport")
    result = context.plan_to_joints(GOAL[None], start=HOME)
    assert result.code == Code.FAILURE and "unknown planner 'Teleport'" in result.message


def test_cartesian_line_is_straight(context):
    group = context.group
    start_pose = group.fk(HOME)
    target = start_pose @ transform(None, (0.0, 0.0, -0.25))
    line = context.cartesian_path(target, start=HOME, max_step=0.01)
    assert line.fraction == 1.0 and len(line.path) == 26
    a, b = start_pose[:3, 3], target[:3, 3]
    for q in line.path:
        p = group.fk(q)
        offset = p[:3, 3] - a
        along = offset @ (b - a) / np.linalg.norm(b - a)
        assert np.linalg.norm(offset - along * (b - a) / np.linalg.norm(b - a)) < 1e-6
        assert np.allclose(p[:3, :3], start_pose[:3, :3], atol=1e-6)
    assert np.max(np.abs(np.diff(line.path, axis=0))) < 0.1


def test_cartesian_line_stops_at_an_obstacle(context, cell):
    group = context.group
    start_pose = group.fk(HOME)
    target = start_pose @ transform(None, (0.0, 0.0, 0.3))  # along the tool axis
    ahead = cell[0].model.rigid_transform("world", "base_link") @ start_pose @ transform(None, (0, 0, 0.2))
    context.scene.add_object(make_object("ahead", [(Box((0.2, 0.2, 0.05)), np.eye(4))], ahead))
    line = context.cartesian_path(target, start=HOME, max_step=0.01)
    assert 0.2 < line.fraction < 0.6 and "collision" in line.message


def test_planning_params_from_yaml_mapping():
    params = PlanningParams.from_dict({"planner_id": "PRMstar", "planning_time": 2.5})
    assert params.planner_id == "PRMstar" and params.planning_time == 2.5
    with pytest.raises(ConfigError, match="unknown key.*planing_time"):
        PlanningParams.from_dict({"planing_time": 1.0})
    with pytest.raises(ConfigError, match="max_velocity_scaling_factor must be in"):
        PlanningParams(max_velocity_scaling_factor=0.0)


def test_planner_settings_by_name(context):
    from ompl import base as ob

    from manipulation_framework.planning.planners import make_planner

    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(-1)
    bounds.setHigh(1)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    assert make_planner("RRTConnectkConfigDefault", si, {"range": 0.25}).getRange() == 0.25
    with pytest.raises(ConfigError, match="no parameter 'warp_speed'"):
        make_planner("RRTConnect", si, {"warp_speed": 9})
    context.params = PlanningParams(planner_settings={"warp_speed": 9})
    result = context.plan_to_joints(GOAL[None], start=HOME)
    assert result.code == Code.FAILURE and "warp_speed" in result.message


def test_pieces_and_collinear_unions_of_certified_edges_need_no_check():
    # a certified edge is free in the continuum: its pieces are, and so is the union of two free
    # edges on one line; both are remembered as free without a check
    calls = []

    def valid(a, b):
        calls.append((a, b))
        return bool(max(a[0], b[0]) < 1.0)  # a wall at x = 1

    edges = RememberedEdges(valid)
    line = np.array([[0.0, 0.0], [0.25, 0.5], [0.5, 1.0], [0.4, 0.8], [0.5, 0.0]])
    joined = join_collinear(line, edges)
    # (0.25, 0.5) lies on the line between its neighbours; where the path turns, waypoints stay
    assert np.array_equal(joined, line[[0, 2, 3, 4]]) and not calls
    assert edges(line[0], line[2]) and not calls  # the union, remembered
    # random shortcuts check only the new edges between two segments, never the pieces kept
    path = np.array([[0.0, 0.0], [0.0, 0.9], [0.9, 0.9], [0.9, 0.0]])
    rng = np.random.default_rng(2)
    short = random_shortcuts(path, edges, rng, time.perf_counter() + 1.0)
    assert path_length(short) < path_length(path) and len(calls) > 0

    def cross(u, v):
        return u[0] * v[1] - u[1] * v[0]

    for a, b in calls:
        on_one = [
            np.isclose(cross(q - p, a - p), 0) and np.isclose(cross(q - p, b - p), 0)
            for p, q in zip(path[:-1], path[1:])
        ]
        assert not any(on_one), (a, b)


def test_shortcuts_taken_on_a_screen_are_certified_before_they_are_kept():
    # with a screen the shortcutter takes shortcuts on it and certifies the edges it keeps at the
    # end: a screen blind to a wall lets shortcuts through it, their whole check refuses them, and
    # the passes run again without them; a screen that sees it gives the path of the whole check
    wall = [(0.5, -1.0, 0.5, 0.3)]
    path = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]])
    whole = []

    def valid(a, b):
        whole.append((a, b))
        return not crosses_trap(a, b, wall)

    def screens_for(sees: bool):
        return lambda a, b: int(not (sees and crosses_trap(a, b, wall)))

    plain = shorten(path, RememberedEdges(valid), 1.0, seed=4)
    for sees in (True, False):
        whole.clear()
        short = shorten(path, RememberedEdges(valid, screens_for(sees)), 1.0, seed=4)
        assert not any(crosses_trap(a, b, wall) for a, b in zip(short[:-1], short[1:]))
        assert path_length(short) < 0.9 * path_length(path)
        refused = [1 for a, b in whole if crosses_trap(a, b, wall)]
        if sees:  # no refusal left to the whole check: the same path as without a screen
            assert np.array_equal(short, plain) and not refused
        else:
            assert refused


def test_shortcuts_on_a_screen_end_when_the_given_path_itself_is_blocked():
    # the passes run again only while a pass refuses something new: an edge of the given path
    # that is blocked (a planner's bug) cannot be shortcut away, and the caller's check of the
    # path is left to report it
    wall = [(0.5, -1.0, 0.5, 1.5)]  # across every edge from the left half to the right one
    path = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]])

    def valid(a, b):
        return not crosses_trap(a, b, wall)

    edges = RememberedEdges(valid, lambda a, b: 1)  # a screen that sees nothing
    short = shorten(path, edges, 1.0, seed=4)
    assert not path_free(edges, short) and edges.refused >= 1


def test_shortened_path_stays_free_and_gets_shorter(context):
    checker = context.checker()
    check = checker.edge_check(0.02)
    detour = np.array([HOME, HOME + [0.0, -0.6, 0.3, 0.0, 0.0, 0.0], MID + [0.0, -0.6, 0.3, 0.3, 0.0, 0.0], GOAL])
    assert all(check(a, b) for a, b in zip(detour[:-1], detour[1:]))
    short = shorten(detour, check, 0.5, seed=1)
    assert np.allclose(short[0], HOME) and np.allclose(short[-1], GOAL)
    assert all(checker.motion_valid(a, b, 0.02) for a, b in zip(short[:-1], short[1:]))
    assert path_length(short) < path_length(detour)


class RecordingEdges:
    """An edge check that records the edges it is asked about, whole (`seen`) and by its triage
    (`triaged`); everything else is the check's own."""

    def __init__(self, check: EdgeCheck, seen: list, triaged: list) -> None:
        self.check, self.seen, self.triaged = check, seen, triaged

    def __call__(self, a, b):
        self.seen.append((a.tobytes(), b.tobytes()))
        return self.check(a, b)

    def triage(self, a, b):
        self.triaged.append((a.tobytes(), b.tobytes()))
        return self.check.triage(a, b)

    def __getattr__(self, name):
        return getattr(self.check, name)


def test_no_edge_is_checked_twice_in_one_plan(context):
    # the planner, the shortcuts and the final check share one memory of checked edges, in
    # either direction; the pieces kept of certified edges count as checked; an edge the
    # shortcuts took on the triage gets its whole check once, at the end
    context.params = PlanningParams(planning_time=2.0, random_seed=3)
    checker = own_checker(context)  # patched below: not the context's kept one
    checked, triaged, made = [], [], []
    original = checker.edge_check

    def recording(*args, **kwargs):
        made.append(RecordingEdges(original(*args, **kwargs), checked, triaged))
        return made[-1]

    checker.edge_check = recording
    result = MotionPlanner(checker, context.params).plan(HOME, GOAL[None])
    assert result, result.message
    assert len(made) == 1, "one edge check per plan"
    assert len(result.path) > 2 and len(triaged) > 5  # it planned around the wall and shortened
    for asked in (checked, triaged):
        unordered = [frozenset(pair) for pair in asked]
        assert len(set(unordered)) == len(unordered)
    # and the path is made of checked edges, or of pieces of one
    assert all(checker.motion_valid(a, b, 0.02) for a, b in zip(result.path[:-1], result.path[1:]))


def test_remembered_edges_answer_both_directions_from_memory():
    calls = []

    def valid(a, b):
        calls.append(1)
        return bool(a[0] < 1.0 and b[0] < 1.0)

    edges = RememberedEdges(valid)
    a, b, c = np.zeros(2), np.array([0.5, 0.0]), np.array([2.0, 0.0])
    assert edges(a, b) and edges(b, a) and len(calls) == 1
    assert not edges(b, c) and not edges(c, b) and len(calls) == 2  # blocked answers too
    edges.cover(a, c)  # covered without a check
    assert edges(c, a) and len(calls) == 2


# ---- the compiled RRT-Connect ------------------------------------------------------------------


def compiled_params(**overrides) -> PlanningParams:
    settings = dict(planner_id="CompiledRRTConnect", planning_time=2.0, random_seed=3, simplify=False)
    settings.update(overrides)
    return PlanningParams(**settings)


def test_compiled_rrt_connect_plans_around_the_wall(context):
    context.params = compiled_params(planner_settings={"range": 0.4})
    checker = context.checker()
    assert not checker.motion_valid(HOME, GOAL, 0.02)
    result = MotionPlanner(checker, context.params).plan(HOME, GOAL[None])
    assert result, result.message
    path = result.path
    assert np.array_equal(path[0], HOME) and np.array_equal(path[-1], GOAL)
    assert len(path) > 2 and np.all(np.linalg.norm(np.diff(path, axis=0), axis=1) <= 0.4 + 1e-9)  # range
    assert np.all(context.group.chain.within_limits(path))
    assert densely_free(context, path)  # continuous checks, denser than the planner's 0.02 rad samples
    # shortened, it stays free and gets shorter
    context.params = compiled_params(planner_settings={"range": 0.4}, simplify=True)
    short = MotionPlanner(checker, context.params).plan(HOME, GOAL[None])
    assert short and densely_free(context, short.path) and path_length(short.path) < path_length(path)


def test_compiled_rrt_connect_reaches_one_of_several_goals(context, cell):
    # all goals root the goal tree at once, all behind the wall; the path ends exactly at one of them
    goals = np.stack([GOAL + np.array([0.0, d, -d, 0.0, 0.0, 0.0]) for d in (0.0, 0.1, 0.2)])
    checker = context.checker()
    assert not any(checker.motion_valid(HOME, g, 0.01) for g in goals)
    result = MotionPlanner(checker, compiled_params()).plan(HOME, goals)
    assert result, result.message
    assert result.planner == "CompiledRRTConnect" and len(result.path) > 2
    assert np.array_equal(result.path[-1], goals[result.goal_index])


def test_compiled_rrt_connect_reports_what_it_cannot_do(context, cell):
    checker = context.checker()
    unknown = MotionPlanner(checker, compiled_params(planner_settings={"goal_bias": 0.1})).plan(HOME, GOAL[None])
    assert unknown.code == Code.FAILURE and "goal_bias" in unknown.message and "range" in unknown.message
    bad_range = MotionPlanner(checker, compiled_params(planner_settings={"range": -1.0})).plan(HOME, GOAL[None])
    assert bad_range.code == Code.FAILURE and "range must be > 0" in bad_range.message
    # trees full before they meet: no path, and it says so without waiting for the budget
    full = MotionPlanner(checker, compiled_params(planner_settings={"max_states": 2, "range": 0.1})).plan(
        HOME, GOAL[None]
    )
    assert full.code == Code.PLANNING_FAILED and "CompiledRRTConnect found no path" in full.message
    assert full.planning_time < 1.0
    # 2 ms cannot take 0.02 rad steps around the wall: out of time, and it says so
    params = compiled_params(planning_time=0.002, planner_settings={"range": 0.02})
    late = MotionPlanner(checker, params).plan(HOME, GOAL[None])
    assert late.code == Code.TIMED_OUT and late.planning_time >= 0.002


def test_a_removed_parameter_says_what_took_its_place():
    with pytest.raises(ConfigError, match="'continuous_motion_check' was removed .*trajectory_check_resolution"):
        PlanningParams.from_dict({"continuous_motion_check": 0.02})


# ---- the search itself, over a joint-space bug trap ---------------------------------------------

#: walls of a square cage around the origin of a 2-joint space, open on the side away from the
#: start (x = 0.5, |y| < 0.015): segments (x0, y0, x1, y1)
TRAP = np.array(
    [
        (-0.5, -0.5, 0.5, -0.5),
        (-0.5, 0.5, 0.5, 0.5),
        (-0.5, -0.5, -0.5, 0.5),
        (0.5, -0.5, 0.5, -0.015),
        (0.5, 0.015, 0.5, 0.5),
    ]
)
TRAP_WALLS = [tuple(map(float, wall)) for wall in TRAP]
TRAP_START, TRAP_GOAL, TRAP_LIMITS = np.array([-2.5, 0.0]), np.array([0.0, 0.0]), np.array([[-3.0, -3.0], [3.0, 3.0]])
MOTION_FN = ctypes.CFUNCTYPE(
    ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)
)


def crosses_trap(a, b, walls=TRAP_WALLS) -> bool:
    """Does the segment a -> b cross a wall of TRAP? (Plain floats: the search calls it per edge.)"""
    rx, ry = b[0] - a[0], b[1] - a[1]
    for x0, y0, x1, y1 in walls:
        sx, sy = x1 - x0, y1 - y0
        denom = rx * sy - ry * sx
        if denom == 0.0:
            continue
        qx, qy = x0 - a[0], y0 - a[1]
        t, u = (qx * sy - qy * sx) / denom, (qx * ry - qy * rx) / denom
        if 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0:
            return True
    return False


class TrapEdges:
    """An edge check of the bug trap (`blocked`: of a wall everywhere), in the form compiled
    planners take (`function`, `screen`, `pointer`). Its screen sees the walls but `blind` ones
    (indices into TRAP) and answers 1: the whole check (`function`, counted in `calls`) decides
    (the screen's calls: `screens`).
    With `raise_stop` (a race's flag), its first whole check raises it, as a racer's path would;
    once a race's flag it was given (`give_up_on`) is up, it answers blocked, as the kernel's does."""

    def __init__(self, blocked: bool = False, blind: tuple[int, ...] = (), raise_stop=None) -> None:
        self.errors: list[BaseException] = []
        self.calls = self.screens = 0
        self._stop = None
        seen = [w for k, w in enumerate(TRAP_WALLS) if k not in blind]

        def given_up() -> bool:
            return self._stop is not None and bool(self._stop[0])

        def motion(_context, a, b) -> int:
            self.calls += 1
            if raise_stop is not None:
                raise_stop[0] = 1
            return 0 if blocked or given_up() else int(not crosses_trap(a, b))

        def screen(_context, a, b) -> int:
            self.screens += 1
            return 0 if blocked or given_up() else int(not crosses_trap(a, b, seen))

        self._callbacks = MOTION_FN(motion), MOTION_FN(screen)
        self.function, self.screen = (ctypes.cast(f, ctypes.c_void_p).value for f in self._callbacks)
        self.pointer = None

    def give_up_on(self, stop) -> None:
        """Answers blocked once `stop` (a race's flag; None: never) is up."""
        self._stop = stop


def test_the_smaller_tree_grows_so_a_boxed_in_goal_gets_out():
    # the goal's tree is trapped most of the time: taking turns, the start's tree fills the space
    # (here up to max_states) while the goal's hardly grows; the smaller growing first, both grow
    # alike and the goal's leaves the trap through its opening
    edges, runs = TrapEdges(), {}
    for balance in (True, False):
        planner = CompiledRRTConnect(range=0.3, max_states=2000, balance=balance)
        for seed in range(1, 11):
            path, stats = planner.solve(edges, TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 30.0, seed)
            runs[balance, seed] = path, stats
            if path is not None:
                assert np.array_equal(path[0], TRAP_START) and np.array_equal(path[-1], TRAP_GOAL)
                assert not any(crosses_trap(a, b) for a, b in zip(path[:-1], path[1:]))
    balanced = [runs[True, seed] for seed in range(1, 11)]
    turns = [runs[False, seed] for seed in range(1, 11)]
    assert all(path is not None and stats.goal_tree >= 0.6 * stats.start_tree for path, stats in balanced)
    assert sum(path is None for path, _ in turns) >= 2  # the start's tree filled up first
    assert sum(s.goal_tree for _, s in turns) < 0.1 * sum(s.start_tree for _, s in turns)


def test_dynamic_domains_spare_a_boxed_in_tree_its_hopeless_edges():
    # a state whose extension was trapped takes samples only within its domain: the goal's tree,
    # boxed in, stops checking edges towards the far samples its walls block, and still gets out
    calls, samples = {}, {}
    for radius in (0.0, 0.6):
        edges = TrapEdges()
        planner = CompiledRRTConnect(range=0.3, dd_radius=radius, dd_min_radius=0.3, lazy=False)  # every edge whole
        samples[radius] = 0
        for seed in range(1, 11):
            path, stats = planner.solve(edges, TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 30.0, seed)
            assert path is not None and np.array_equal(path[-1], TRAP_GOAL)
            assert not any(crosses_trap(a, b) for a, b in zip(path[:-1], path[1:]))
            samples[radius] += stats.iterations
        calls[radius] = edges.calls
    assert samples[0.0] <= calls[0.0] and samples[0.6] > calls[0.6]  # samples turned away unchecked
    assert calls[0.6] < 0.3 * calls[0.0], calls  # 12x fewer, measured
    for bad, message in (
        ({"dd_radius": -1.0}, "dd_radius must be >= 0"),
        ({"dd_alpha": 1.0}, "dd_alpha must be in"),
        ({"dd_radius": 2.0, "dd_min_radius": 3.0}, "dd_min_radius must be in"),
    ):
        with pytest.raises(ConfigError, match=message):
            CompiledRRTConnect.from_settings(bad)


def test_a_search_whose_domains_turn_every_sample_away_still_ends_at_its_budget():
    # every edge blocked: both roots are trapped at once, and their domains (1 mm) turn every later
    # sample away unchecked, an iteration that reads the clock only every 64th; the budget holds
    edges = TrapEdges(blocked=True)
    planner = CompiledRRTConnect(range=0.3, dd_radius=1e-3, dd_min_radius=1e-3)
    t0 = time.perf_counter()
    path, stats = planner.solve(edges, TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 0.05, 1)
    took = time.perf_counter() - t0
    assert path is None and 0.05 <= took < 0.2, took
    assert edges.screens + edges.calls <= 3 and stats.iterations > 10_000  # all but the first turned away


def test_a_lazy_search_checks_whole_only_the_edges_of_its_path():
    # the trees grow over screened edges; only a path's edges get the whole check, each once
    whole = {}
    for lazy in (False, True):
        edges = TrapEdges()
        planner = CompiledRRTConnect(range=0.3, lazy=lazy)
        for seed in range(1, 11):
            path, stats = planner.solve(edges, TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 30.0, seed)
            assert path is not None and not any(crosses_trap(a, b) for a, b in zip(path[:-1], path[1:]))
            if lazy:  # a screen that sees every wall: no edge fails its whole check
                assert stats.lazy_checks == len(path) - 1 and stats.lazy_failures == 0, stats
        whole[lazy] = edges.calls
    assert whole[True] < 0.1 * whole[False], whole


def test_a_lazy_search_cuts_the_edges_its_screen_passed_wrongly():
    # a screen blind to the trap's wall facing the start lets the trees grow through it; the
    # whole check of a path's edges cuts those from their trees, and the states they grew from
    # check their children's edges whole from then on, so the search goes on around the wall
    failures = 0
    planner = CompiledRRTConnect(range=0.3)
    for seed in range(1, 11):
        edges = TrapEdges(blind=(2,))  # TRAP[2]: the wall at x = -0.5
        path, stats = planner.solve(edges, TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 30.0, seed)
        assert path is not None and np.array_equal(path[-1], TRAP_GOAL)
        assert not any(crosses_trap(a, b) for a, b in zip(path[:-1], path[1:]))
        failures += stats.lazy_failures
    # at least the first path of each search went through the wall; without the whole checks at
    # once where the screen erred, its trees kept growing through it: 45,514 cuts (measured)
    assert 10 <= failures < 200, failures


def test_a_lazy_racer_stops_between_the_whole_checks_of_its_path():
    # a racer that found a path checks its edges whole; when another racer's path wins meanwhile
    # it stops at the next edge, not after its path's last (the race waits for every racer)
    goal = np.array([-2.5, 2.5])  # beside the trap: every edge of the first path is free
    alone, _ = CompiledRRTConnect(range=0.3).solve(TrapEdges(), TRAP_START, goal[None], TRAP_LIMITS, 5.0, 1)
    assert len(alone) - 1 >= 8  # whole checks the path's edges need
    stop = np.zeros(1, dtype=np.int32)
    edges = TrapEdges(raise_stop=stop)
    path, stats = CompiledRRTConnect(range=0.3).solve(edges, TRAP_START, goal[None], TRAP_LIMITS, 5.0, 1, stop=stop)
    assert path is None and edges.calls == 1, (edges.calls, stats)


def test_a_reduced_path_checks_whole_only_the_tree_edges_it_keeps():
    # a plan that simplifies gets its path reduced in C as the shortcutter's first pass would
    # reduce it (the same path, from an eager search), and of a lazy search's edges only those the
    # reduced path keeps get the whole check: a screen blind to a wall still never returns a path
    # through it
    def valid(a, b):
        return not crosses_trap(a, b)

    eager = CompiledRRTConnect(range=0.3, lazy=False)
    for seed in range(1, 6):
        raw, _ = eager.solve(TrapEdges(), TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 30.0, seed)
        reduced, _ = eager.solve(TrapEdges(), TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 30.0, seed, reduce=True)
        memory = RememberedEdges(valid)
        assert np.array_equal(reduced, reduce_vertices(join_collinear(raw, memory), memory))
        assert len(reduced) < len(raw)
    whole = {False: 0, True: 0}
    lazy = CompiledRRTConnect(range=0.3)
    for seed in range(1, 11):
        for reduce in (False, True):
            edges = TrapEdges(blind=(2,))  # TRAP[2]: the wall at x = -0.5
            path, stats = lazy.solve(edges, TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 30.0, seed, reduce=reduce)
            assert path is not None and np.array_equal(path[0], TRAP_START) and np.array_equal(path[-1], TRAP_GOAL)
            assert not any(crosses_trap(a, b) for a, b in zip(path[:-1], path[1:]))
            whole[reduce] += stats.lazy_checks
    assert whole[True] < 0.8 * whole[False], whole  # 158 against 250, measured
    # a racer stops between its reduction's checks when another racer's path has won (its first,
    # start to goal through the walls, is refused)
    stop = np.zeros(1, dtype=np.int32)
    edges = TrapEdges(raise_stop=stop)
    path, _ = lazy.solve(edges, TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 30.0, 1, stop=stop, reduce=True)
    assert path is None and edges.calls == 1


def test_racing_searches_stop_at_the_first_path():
    planner = CompiledRRTConnect(range=0.3)
    raised = np.ones(1, dtype=np.int32)  # a stop flag already up: the search ends before it starts
    path, stats = planner.solve(TrapEdges(), TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 5.0, 1, stop=raised)
    assert path is None and stats.iterations == 0
    # one search over a check that refuses every edge never finds a path: it ends when the
    # other does, long before its 5 s (its edge checks cost what the winner's do; its iterations,
    # most turned away by its trapped root's domain unchecked, far less)
    walled, edges = TrapEdges(blocked=True), TrapEdges()
    planner.solve(edges, TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 5.0, 2)
    alone = edges.calls + edges.screens
    path, _ = planner.race([walled, TrapEdges()], TRAP_START, TRAP_GOAL[None], TRAP_LIMITS, 5.0, [1, 2])
    assert path is not None and np.array_equal(path[-1], TRAP_GOAL)
    assert not any(crosses_trap(a, b) for a, b in zip(path[:-1], path[1:]))
    assert walled.calls + walled.screens < 20 * alone, (walled.calls, walled.screens, alone)


def test_racers_start_only_while_cores_run_no_other_search():
    # plans made at once (the plan service's clients) share the cores: the first of two on two
    # cores may race one search beside its own, the second none, until the first is done
    slots = SearchSlots()
    assert slots.claim(3, cores=2) == 1 and slots.running == 2
    assert slots.claim(1, cores=2) == 0 and slots.running == 3  # its own search still runs
    slots.release(1)
    assert slots.claim(1, cores=2) == 0  # the second plan's search holds the second core
    slots.release(0)
    slots.release(0)
    assert slots.running == 0 and slots.claim(1, cores=2) == 1


def test_an_unseeded_plan_races_searches_over_the_real_checker(context):
    context.params = PlanningParams(planner_settings={"searches": 2})
    checker = context.checker()
    result = MotionPlanner(checker, context.params).plan(HOME, GOAL[None])
    assert result and result.planner == "CompiledRRTConnect", result.message
    assert densely_free(context, result.path)
    with pytest.raises(ConfigError, match="searches must be an integer >= 1, got 0"):
        CompiledRRTConnect.from_settings({"searches": 0})


def test_compiled_rrt_connect_surfaces_an_edge_check_error(context):
    # an exception cannot cross the C search: it ends the search and comes back as a failure
    checker = own_checker(context)  # patched below: not the context's kept one

    def broken(frames, suspects):
        raise RuntimeError("FCL went away")

    checker.any_contact = broken  # what the compiled edge check asks about its suspects
    result = MotionPlanner(checker, compiled_params()).plan(HOME, GOAL[None])
    assert result.code == Code.FAILURE and "FCL went away" in result.message


def test_a_goal_within_the_tolerance_past_a_limit_is_planned_to_the_limit(context):
    chain = context.group.chain
    goal = GOAL.copy()
    goal[5] = chain.lower[5] - 2.6e-6  # as a saved configuration writes the limit, rounded outwards
    result = context.plan_to_joints(goal[None], start=HOME)
    assert result, result.message
    assert result.path[-1][5] == chain.lower[5] and np.allclose(result.path[-1][:5], GOAL[:5])
    assert f"joint {chain.joint_names[5]!r}" in result.message and "planned to its limit" in result.message
    goal[5] = chain.lower[5] - 2e-4  # beyond goal_joint_tolerance (1e-4): refused, as before
    refused = context.plan_to_joints(goal[None], start=HOME)
    assert refused.code == Code.INVALID_GOAL_CONSTRAINTS and "outside its limits" in refused.message


def test_a_checker_is_reused_while_the_world_is_unchanged(context, cell):
    scene, group = context.scene, context.group
    first = context.checker()
    built = CHECKERS.built
    scene.set_robot_state(dict(zip(group.joint_names, MID)))  # the group moves: nothing it depends on
    assert context.checker() is first and CHECKERS.built == built
    assert context.plan_to_joints(GOAL[None], start=HOME) and CHECKERS.built == built  # a plan pays no build
    post = make_object("post", [(Box((0.05, 0.05, 0.4)), np.eye(4))], transform(None, world_tcp(cell, HOME)[:3, 3]))
    scene.add_object(post)
    second = context.checker()
    assert second is not first and CHECKERS.built == built + 1
    assert not second.is_valid(HOME) and first.is_valid(HOME)  # the new one sees the post
    outside = [j for j in scene.body.tree.variable_joints if j not in group.joint_names]
    if outside:  # a joint outside the group (a finger) moves the bodies it carries
        scene.set_robot_state({outside[0]: scene.snapshot().robot_state[outside[0]] + 0.01})
        assert context.checker() is not second
    scene.remove_object("post")
    assert context.checker() is not second  # a new world, even if it equals an older one


# ---- mixed units: a prismatic joint in the chain --------------------------------------------


#: an arm of primitives on a torso lift (+-0.3 m): metres and radians in one chain
LIFT_ARM = "".join(
    [
        '<robot name="lift_arm"><link name="world"/>',
        urdf_link("column", '<cylinder radius="0.08" length="0.4"/>', "0 0 0.2"),
        urdf_joint("lift", "prismatic", "world", "column", "0 0 0.3", "0 0 1", -0.3, 0.3),
        urdf_link("upper", '<box size="0.5 0.08 0.08"/>', "0.25 0 0"),
        urdf_joint("shoulder", "revolute", "column", "upper", "0 0 0.45", "0 0 1", -3.1416, 3.1416),
        urdf_link("fore", '<box size="0.4 0.06 0.06"/>', "0.2 0 0"),
        urdf_joint("elbow", "revolute", "upper", "fore", "0.5 0 0.1", "0 0 1", -2.8, 2.8),
        urdf_link("hand", '<box size="0.06 0.06 0.25"/>', "0 0 -0.1"),
        urdf_joint("wrist", "revolute", "fore", "hand", "0.4 0 0", "1 0 0", -3.1416, 3.1416),
        "</robot>",
    ]
)


@pytest.fixture(scope="module")
def lift_arm():
    """The arm of primitives on its lift: its body, allowed pairs and chain."""
    model = parse_urdf(LIFT_ARM)
    body = RobotBody(model)
    return body, default_allowed(body, LIFT_ARM, samples=300), KinematicChain(model, "world", "hand")


def test_a_prismatic_joint_counts_as_the_turn_that_moves_the_arm_as_far(lift_arm):
    body, allowed, chain = lift_arm
    weights = chain.distance_weights
    assert chain.joint_names[0] == "lift" and not chain.revolute[0]
    reach = np.hypot(0.5, 0.1) + 0.4  # the segments after the shoulder
    assert np.all(weights[1:] == 1.0) and weights[0] == pytest.approx(1 / reach)
    # the compiled search measures its range with them: no edge is longer, weighted; a lift
    # that costs little moves farther per edge than the range in metres
    checker = CollisionChecker(body, PlanningScene(body, allowed).snapshot(), chain)
    edges = checker.edge_check(0.01)
    start = np.array([-0.1, 0.0, 0.5, 0.0])
    goal = start + np.eye(4)[0] * 0.25
    limits, planner = np.stack([chain.lower, chain.upper]), CompiledRRTConnect(range=0.1)
    lift_steps = {}
    for name, w in (("ones", np.ones(4)), ("chain", weights), ("cheap lift", np.r_[0.02, np.ones(3)])):
        path, _ = planner.solve(edges.compiled, start, goal[None], limits, 1.0, 3, w)
        assert path is not None and np.allclose(path[-1], goal)
        assert np.all(np.linalg.norm(np.diff(path, axis=0) * w, axis=1) <= 0.1 + 1e-9)
        lift_steps[name] = np.abs(np.diff(path[:, 0])).max()
    assert lift_steps["cheap lift"] > 0.1 >= lift_steps["ones"]
    edges.close()


def farthest_motion(checker: CollisionChecker, q: np.ndarray, step: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How far the points of each body's sphere tree (the centres and six poles of up to 64 of its
    leaves) move over half of `step` either way from q, against the planning frame (B,) and, for
    each body pair, the outer body's in the inner body's frame (pairs,), sampled finely."""
    s = np.linspace(-0.5, 0.5, 21)
    frames = checker.joint_frames(q + s[:, None] * step)  # (S, dof, 4, 4)
    middle = len(s) // 2
    points = []
    for body in checker.bodies:
        leaves = body.tree.leaves
        leaves = leaves[:: max(1, len(leaves) // 64)]
        poles = np.concatenate([np.eye(3), -np.eye(3)])
        local = body.tree.centers[leaves][:, None] + body.tree.radii[leaves][:, None, None] * poles
        local = np.concatenate([body.tree.centers[leaves], local.reshape(-1, 3)])
        joint = frames[:, body.joint]
        points.append(np.einsum("sij,nj->sni", joint[:, :3, :3], local) + joint[:, None, :3, 3])
    moved = np.array([np.linalg.norm(p - p[middle], axis=2).max() for p in points])
    apart = []
    chain = checker.chain
    for i, j in checker.body_pairs:
        inner, outer = sorted((i, j), key=lambda k: checker.bodies[k].joint)
        if checker.bodies[inner].joint not in chain.ancestors(checker.bodies[outer].joint):
            apart.append(moved[i] + moved[j])  # two branches (two arms of one group): each moves on its own
            continue
        t = frames[:, checker.bodies[inner].joint]
        rel = np.einsum("sji,snj->sni", t[:, :3, :3], points[outer] - t[:, None, :3, 3])  # in the inner frame
        apart.append(np.linalg.norm(rel - rel[middle], axis=2).max())
    return moved, np.array(apart)


@pytest.mark.parametrize("robot", ["ur10", "lift_arm", "both_arms"])
def test_a_samples_margin_bounds_how_far_half_a_step_moves_each_body(robot, cell, lift_arm):
    # the edge check certifies a sample when every pair is farther apart than its margin: how far
    # half the step to a neighbour can move the pair. The kernel takes each state's own bound (the
    # body's speed there, its joints' motions adding as vectors); it must hold for every point of
    # the body, and it should not be loose. both_arms: a group of two chains (the two-arm cell's)
    if robot == "ur10":
        cell_robot, body, allowed = cell
        chain = cell_robot.group("manipulator").chain
    elif robot == "lift_arm":
        body, allowed, chain = lift_arm
    else:
        two_arms = load_robot(ROOT / "config" / "cells" / "two_arm" / "cell.yaml")
        body, allowed = RobotBody(two_arms.model), AllowedCollisions()
        chain = two_arms.group("both_arms").chain
        assert chain.parents[6] == -1  # the right arm's first joint hangs from the base, not the left wrist
    checker = CollisionChecker(body, PlanningScene(body, allowed).snapshot(), chain)
    rng = np.random.default_rng(7)
    lower, upper = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
    ratios = []
    for trial in range(30):
        q = rng.uniform(lower, upper)
        step = rng.uniform(-1.0, 1.0, chain.dof) * (0.01 if trial % 2 else 0.08)
        body_margin, pair_margin = checker.motion_margins(q, step)
        moved, apart = farthest_motion(checker, q, step)
        assert np.all(moved <= body_margin + 1e-12), (trial, moved - body_margin)
        assert np.all(apart <= pair_margin + 1e-12), (trial, apart - pair_margin)
        ratios += list(moved / body_margin)
    assert np.median(ratios) > 0.7, np.median(ratios)  # 0.89 (UR10) and 0.96 (lift arm), measured


@pytest.mark.parametrize("planner_id", ["CompiledRRTConnect", "RRTConnect"])
def test_an_arm_on_a_lift_plans_over_a_wall(lift_arm, planner_id):
    # the goal holds the hand over a wall that only a raised lift clears; the start is under a
    # ceiling that keeps the lift down until the arm is out: the straight line is blocked
    body, allowed, chain = lift_arm
    scene = PlanningScene(body, allowed)
    scene.add_object(make_object("wall", [(Box((0.1, 1.0, 0.5)), np.eye(4))], transform(None, (0.6, 0.0, 0.5))))
    scene.add_object(make_object("ceiling", [(Box((0.6, 0.7, 0.2)), np.eye(4))], transform(None, (0.0, 0.75, 1.0))))
    checker = CollisionChecker(body, scene.snapshot(), chain)
    start = np.array([0.0, np.pi / 2, 0.0, 0.0])
    planner = MotionPlanner(checker, PlanningParams(planner_id=planner_id, random_seed=5))
    for lift in (0.2, 0.28):
        goal = np.array([lift, 0.0, np.arccos(0.25), 0.0])
        assert checker.is_valid(start) and checker.is_valid(goal) and not checker.is_valid(np.r_[0.0, goal[1:]])
        assert not checker.motion_valid(start, goal, 0.01)
        result = planner.plan(start, goal[None])
        assert result, result.message
        assert np.allclose(result.path[-1], goal) and chain.within_limits(result.path).all()
        assert checker.valid_states(densify(result.path, 0.001)).all()


# ---- a start or goal within a leaf of contact ------------------------------------------------


def post_beside_the_hand(lift_arm, q: np.ndarray, gap: float) -> CollisionChecker:
    """A checker of the lift arm's world with a 10 cm post `gap` (m) beside its hand at q."""
    body, allowed, chain = lift_arm
    wrist = chain.fk_frames(q)[3]  # the hand's box: 6 x 6 x 25 cm, centred 0.1 m below the wrist
    centre = wrist[:3, :3] @ np.array([0.0, 0.03 + gap + 0.05, -0.1]) + wrist[:3, 3]
    scene = PlanningScene(body, allowed)
    scene.add_object(make_object("post", [(Box((0.1, 0.1, 0.1)), np.eye(4))], transform(None, tuple(centre))))
    return CollisionChecker(body, scene.snapshot(), chain)


@pytest.mark.parametrize("end", ["start", "goal"])
def test_an_end_within_a_leaf_of_contact_is_left_by_an_edge_fcl_certifies(lift_arm, end):
    # the hand 3 mm from a post: free by FCL, but its sphere leaves touch the post, so the kernel
    # certifies no sample near it and no edge of its leaves it (MotionBenchMaker's Fetch has 34 of
    # 700 such starts and goals); the plan leaves it by an edge certified over FCL's distances
    near, far = np.zeros(4), np.array([0.0, 1.2, -0.6, 0.3])
    checker = post_beside_the_hand(lift_arm, near, 0.003)
    assert checker.is_valid(near) and checker.pair_distances("hand", "post", near)[0] == pytest.approx(0.003, abs=1e-4)
    assert escape.stuck(checker, np.stack([near, far])).tolist() == [True, False]
    rng = np.random.default_rng(1)
    steps = rng.normal(size=(16, 4)) * 0.03
    assert not any(checker.motion_valid(near, near + s, 0.01) for s in steps)  # the kernel's way out: none
    start, goal = (near, far) if end == "start" else (far, near)
    result = MotionPlanner(checker, PlanningParams(random_seed=2)).plan(start, goal[None])
    assert result, result.message
    assert np.array_equal(result.path[0], start) and np.array_equal(result.path[-1], goal)
    assert checker.valid_states(densify(result.path, 0.001)).all()
    # the edge at the stuck end is FCL's to certify, and the state it leads to is the kernel's
    first = result.path[:2] if end == "start" else result.path[-2:][::-1]
    exact = checker.exact_edge_check(0.01, 4)
    assert exact(*first) and not escape.stuck(checker, first[1])[0]
    # every other edge is the kernel's, each certified
    inner = result.path[1:] if end == "start" else result.path[:-1]
    assert all(checker.motion_valid(a, b, 0.01) for a, b in zip(inner[:-1], inner[1:]))


def test_the_exact_edge_check_refuses_an_edge_through_contact_and_passes_one_clear_of_it(lift_arm):
    checker = post_beside_the_hand(lift_arm, np.zeros(4), 0.003)
    exact = checker.exact_edge_check(0.01, 4)
    toward, away = np.array([0.0, 0.05, 0.0, 0.0]), np.array([0.0, -0.05, 0.0, 0.0])  # shoulder: the hand's side
    distances = checker.pair_distances("hand", "post", np.stack([toward, away]))
    assert distances[0] <= 0.0 < 0.003 < distances[1]  # +0.05 rad swings the hand into the post
    assert not exact(np.zeros(4), toward) and exact(np.zeros(4), away)
