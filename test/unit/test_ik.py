"""IK: round trips on 1,000 random configurations, distinctness, batch, solver choice, bad input."""

import math

import numpy as np
import pytest

from manipulation_framework.model.errors import (
    ChainError,
    ConfigError,
    InvalidJointStateError,
    InvalidPoseError,
    UnknownLinkError,
    UnknownNameError,
)
from manipulation_framework.model.geometry import Pose, pose_error
from manipulation_framework.robot.ik import select_solver
from manipulation_framework.robot.ik.ur_geometry import derive_dh
from manipulation_framework.robot.move_group import MoveGroup, MoveGroupConfig

TOL = 1e-5


def _check_solutions(chain, solutions, target):
    assert np.all(chain.within_limits(solutions))
    for q in solutions:
        dp, dr = pose_error(chain.fk(q), target)
        assert dp < TOL and dr < TOL
    for i in range(len(solutions)):
        for j in range(i):
            assert np.max(np.abs(solutions[i] - solutions[j])) > 1e-6, "solutions are not distinct"


def test_ur10_gets_the_analytic_solver_and_panda_the_numeric(ur10_cell, panda_cell):
    assert ur10_cell.group("manipulator").solver.name == "ur_analytic"
    assert panda_cell.group("panda_arm").solver.name == "kdl_numeric"


def test_ur_geometry_derived_from_urdf(ur10_chain):
    dh = derive_dh(ur10_chain)
    assert dh.is_ur_like()
    assert dh.d[0] == pytest.approx(0.1273) and dh.d[3] == pytest.approx(0.163941)
    assert sorted(abs(a) for a in dh.a if abs(a) > 0) == pytest.approx([0.5723, 0.612])
    assert dh.d[4] == pytest.approx(0.1157, abs=1e-9) and dh.d[5] == pytest.approx(0.0922)


def test_panda_is_not_ur_like(panda_chain):
    dh = derive_dh(panda_chain)
    assert dh is None or not dh.is_ur_like()
    with pytest.raises(ConfigError, match="does not apply"):
        select_solver("ur_analytic", panda_chain)


def test_ur10_analytic_round_trip_1000(ur10_chain, rng):
    solver = select_solver("ur_analytic", ur10_chain)
    qs = ur10_chain.random_configurations(1000, rng)
    targets = ur10_chain.fk(qs)
    seed = ur10_chain.middle_configuration()
    counts = []
    for q, target in zip(qs, targets):
        sols = np.array(solver.solve(target, seed, 8, 0.0))
        _check_solutions(ur10_chain, sols, target)
        # the configuration the pose came from is one of the solutions, up to whole turns
        wrapped = np.mod(sols - q + math.pi, 2 * math.pi) - math.pi
        assert np.min(np.max(np.abs(wrapped), axis=1)) < 1e-6
        counts.append(len(sols))
    assert max(counts) == 8 and np.mean(counts) > 6


def test_ur10_batch_equals_single(ur10_chain, rng):
    solver = select_solver("ur_analytic", ur10_chain)
    targets = ur10_chain.fk(ur10_chain.random_configurations(300, rng))
    seed = ur10_chain.middle_configuration()
    batch = solver.solve_batch(targets, seed, 8, 0.0)
    for target, sols in zip(targets, batch):
        single = np.array(solver.solve(target, seed, 8, 0.0))
        assert single.shape == sols.shape
        assert np.allclose(single, sols, atol=1e-9)


def test_ur10_every_turn_variant_within_limits(ur10_chain):
    q = np.array([0.5, -1.0, 1.0, 0.2, -0.3, 3.0])
    assert len(ur10_chain.turn_variants(q)) == 32


def test_panda_numeric_round_trip_1000(panda_chain, rng):
    solver = select_solver("kdl_numeric", panda_chain)
    qs = panda_chain.random_configurations(1000, rng)
    targets = panda_chain.fk(qs)
    seed = panda_chain.middle_configuration()
    found = 0
    for target in targets:
        # a budget of 50 ms, not the 5 ms a group uses: what is asserted is what the solver finds,
        # not how fast (a busy machine made 11 of 1000 miss 5 ms)
        sols = np.array(solver.solve(target, seed, 1, 0.05)).reshape(-1, 7)
        _check_solutions(panda_chain, sols, target)
        found += len(sols) > 0
    assert found >= 990  # numeric: near-complete, and every answer exact and within limits


def test_panda_many_distinct_solutions(panda_chain, rng):
    solver = select_solver("kdl_numeric", panda_chain)
    for q in panda_chain.random_configurations(10, rng):
        target = panda_chain.fk(q)
        sols = np.array(solver.solve(target, q, 8, 0.05))
        assert len(sols) >= 4
        _check_solutions(panda_chain, sols, target)


def test_group_sorts_by_weighted_distance_to_preferred(ur10_cell):
    group = ur10_cell.group("manipulator")
    result = group.ik(group.fk(group.preferred))
    assert len(result) == 8 and result.costs[0] == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.diff(result.costs) >= 0)
    manual = np.sqrt(np.sum(group.weights * (result.solutions - group.preferred) ** 2, axis=1))
    assert np.allclose(manual, result.costs)


def test_group_ik_of_tcp_in_world_frame(ur10_cell):
    group = ur10_cell.group("manipulator")
    q = np.array([0.4, -1.3, 1.5, -1.7, -1.4, 0.2])
    world_to_tcp = ur10_cell.model.rigid_transform("world", "base_link") @ group.fk(q)
    result = group.ik(Pose.from_matrix(world_to_tcp, frame="world"))
    assert result
    for sol in result.solutions:
        dp, dr = pose_error(group.fk(sol), group.fk(q))
        assert dp < TOL and dr < TOL


def test_non_normalised_quaternion_is_normalised(ur10_cell):
    group = ur10_cell.group("manipulator")
    pose = Pose.from_matrix(group.fk(group.preferred))
    scaled = Pose(pose.position, tuple(3.0 * v for v in pose.orientation))
    a, b = group.ik(pose), group.ik(scaled)
    assert len(a) == len(b) == 8 and np.allclose(a.solutions, b.solutions)


def test_unreachable_pose_gives_empty_result(ur10_cell, panda_cell):
    for group in (ur10_cell.group("manipulator"), panda_cell.group("panda_arm")):
        result = group.ik(Pose((5.0, 0.0, 0.0), (0, 0, 0, 1)), timeout=0.01)
        assert not result and result.solutions.shape == (0, group.dof)


@pytest.mark.parametrize(
    "pose, fragment",
    [
        (Pose((math.nan, 0, 0), (0, 0, 0, 1)), "NaN or inf"),
        (Pose((0, math.inf, 0), (0, 0, 0, 1)), "NaN or inf"),
        (Pose((0, 0, 0), (0, 0, 0, 0)), "quaternion is zero"),
        (Pose((0, 0, 0), (0, 0, math.nan, 1)), "NaN or inf"),
        (Pose((0, 0), (0, 0, 0, 1)), "needs 3 values"),
    ],
)
def test_bad_poses_are_typed_errors(ur10_cell, pose, fragment):
    with pytest.raises(InvalidPoseError, match=fragment):
        ur10_cell.group("manipulator").ik(pose)


def test_bad_matrix_targets(ur10_cell):
    group = ur10_cell.group("manipulator")
    skewed = np.eye(4)
    skewed[0, 1] = 0.5
    with pytest.raises(InvalidPoseError, match="orthonormal"):
        group.ik(skewed)
    with pytest.raises(InvalidPoseError, match="finite"):
        group.ik_batch(np.full((2, 4, 4), np.nan))


def test_bad_frames_and_seeds(ur10_cell):
    group = ur10_cell.group("manipulator")
    pose = Pose.from_matrix(group.fk(group.preferred))
    with pytest.raises(UnknownLinkError, match="no_frame"):
        group.ik(Pose(pose.position, pose.orientation, "no_frame"))
    with pytest.raises(ChainError, match="not rigidly connected"):
        group.ik(Pose(pose.position, pose.orientation, "wrist_2_link"))
    with pytest.raises(InvalidJointStateError, match="expected 6"):
        group.ik(pose, seed=np.zeros(3))


def test_group_batch_matches_single(ur10_cell, rng):
    group = ur10_cell.group("manipulator")
    targets = group.fk(group.chain.random_configurations(50, rng))
    batch = group.ik_batch(targets)
    for target, res in zip(targets, batch):
        single = group.ik(target)
        assert np.allclose(single.solutions, res.solutions) and np.allclose(single.costs, res.costs)


def test_unknown_solver_and_parameter(ur10_chain, ur10_model):
    with pytest.raises(UnknownNameError, match="unknown IK solver 'magic'"):
        select_solver("magic", ur10_chain)
    with pytest.raises(ConfigError, match="unknown parameter.*not_a_parameter"):
        select_solver("kdl_numeric", ur10_chain, not_a_parameter=1)
    config = MoveGroupConfig("g", "base_link", "tool0", ik_solver="kdl_numeric", ik_parameters={"max_iterations": 50})
    assert MoveGroup(ur10_model, config).solver.name == "kdl_numeric"
