"""FK against the published UR10 DH geometry and KDL, Jacobian, limits and turn variants."""

import math

import numpy as np
import PyKDL as kdl
import pytest

from manipulation_framework.model.errors import InvalidJointStateError
from manipulation_framework.robot.kdl import jnt_array, matrix_from_frame, to_kdl_chain

# Universal Robots' published DH parameters of the UR10 (CB3).
UR10_D = [0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922]
UR10_A = [0.0, -0.612, -0.5723, 0.0, 0.0, 0.0]
UR10_ALPHA = [math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0]


def dh_fk(q):
    out = np.eye(4)
    for theta, d, a, alpha in zip(q, UR10_D, UR10_A, UR10_ALPHA):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        out = out @ np.array(
            [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]]
        )
    return out


KNOWN = [
    [0, 0, 0, 0, 0, 0],
    [0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0],
    [0.3, -1.1, 1.7, -2.2, 0.9, 2.5],
    [-2.0, -2.5, -1.0, 4.0, -5.5, 6.0],
]


@pytest.mark.parametrize("q", KNOWN)
def test_ur10_fk_matches_published_dh(ur10_model, ur10_chain, q):
    base_link_to_base = ur10_model.fixed_transform("base_link", "base")  # REP-199 base = DH frame 0
    expected = base_link_to_base @ dh_fk(q)
    actual = ur10_chain.fk(np.array(q, dtype=float))
    assert np.max(np.abs(actual[:3, 3] - expected[:3, 3])) < 1e-6
    assert np.max(np.abs(actual[:3, :3] - expected[:3, :3])) < 1e-6


def test_ur10_zero_pose_known_position(ur10_chain):
    # stretched arm: x = -(a2 + a3) rotated by the base's pi, y = d4 + d6 rotated, z = d1 - d5
    p = ur10_chain.fk(np.zeros(6))[:3, 3]
    assert p == pytest.approx([1.1843, 0.256141, 0.0116], abs=1e-6)


@pytest.mark.parametrize("chain_name", ["ur10_chain", "panda_chain"])
def test_numpy_fk_matches_kdl(request, chain_name, rng):
    chain = request.getfixturevalue(chain_name)
    kdl_chain = to_kdl_chain(chain)  # KDL solvers keep a reference, not a copy: keep it alive
    solver = kdl.ChainFkSolverPos_recursive(kdl_chain)
    qs = chain.random_configurations(200, rng)
    batch = chain.fk(qs)
    for q, T in zip(qs, batch):
        frame = kdl.Frame()
        assert solver.JntToCart(jnt_array(q), frame) >= 0
        assert np.max(np.abs(matrix_from_frame(frame) - T)) < 1e-12


@pytest.mark.parametrize("chain_name", ["ur10_chain", "panda_chain"])
def test_jacobian_matches_kdl_and_finite_differences(request, chain_name, rng):
    chain = request.getfixturevalue(chain_name)
    kdl_chain = to_kdl_chain(chain)
    jac_solver = kdl.ChainJntToJacSolver(kdl_chain)
    for q in chain.random_configurations(20, rng):
        J = chain.jacobian(q)
        kj = kdl.Jacobian(chain.dof)
        jac_solver.JntToJac(jnt_array(q), kj)
        kdl_J = np.array([[kj[r, c] for c in range(chain.dof)] for r in range(6)])
        assert np.max(np.abs(J - kdl_J)) < 1e-10
        eps = 1e-7
        for i in range(chain.dof):
            dq = np.zeros(chain.dof)
            dq[i] = eps
            dp = (chain.fk(q + dq)[:3, 3] - chain.fk(q - dq)[:3, 3]) / (2 * eps)
            assert np.max(np.abs(dp - J[:3, i])) < 1e-6


def test_turn_variants_respect_limits(ur10_chain):
    q = np.array([0.5, -1.0, 1.0, 0.2, -0.3, 3.0])
    variants = ur10_chain.turn_variants(q)
    # joints 1,2,4,5,6 have +-2pi limits (two turns each), the elbow +-pi (one)
    assert len(variants) == 2**5
    assert np.all(ur10_chain.within_limits(variants))
    assert np.allclose(np.mod(variants - q + math.pi, 2 * math.pi) - math.pi, 0, atol=1e-12)
    near = ur10_chain.nearest_within_limits(q + 2 * math.pi, np.zeros(6))
    assert near is not None and np.allclose(near, q)


def test_nearest_within_limits_rejects_unreachable_turn(panda_chain):
    q = panda_chain.middle_configuration()
    q[3] = 0.5  # joint 4 is limited to [-3.07, -0.07]: no whole turn brings 0.5 inside
    assert panda_chain.nearest_within_limits(q, q) is None


@pytest.mark.parametrize("bad", [np.zeros(5), np.array([0, 0, 0, np.nan, 0, 0]), np.array([np.inf] * 6)])
def test_fk_rejects_bad_configurations(ur10_chain, bad):
    with pytest.raises(InvalidJointStateError):
        ur10_chain.fk(bad)
