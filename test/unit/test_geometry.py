"""Pose and transform helpers: validation, round trips and the accurate rotation distance."""

import math

import numpy as np
import pytest

from manipulation_framework.model.errors import InvalidPoseError
from manipulation_framework.model.geometry import (
    Pose,
    invert,
    matrix_to_pose,
    matrix_to_quaternion,
    matrix_to_rpy,
    pose_error,
    quaternion_to_matrix,
    rpy_to_matrix,
)


def test_quaternion_round_trip(rng):
    for _ in range(200):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        back = matrix_to_quaternion(quaternion_to_matrix(q))
        assert np.allclose(back, q if q[3] >= 0 else -q, atol=1e-12)


def test_rpy_round_trip(rng):
    for rpy in rng.uniform(-3, 3, size=(200, 3)):
        rpy[1] = np.clip(rpy[1], -1.5, 1.5)
        assert np.allclose(rpy_to_matrix(*matrix_to_rpy(rpy_to_matrix(*rpy))), rpy_to_matrix(*rpy), atol=1e-12)


def test_pose_matrix_inverse():
    T = Pose((1, 2, 3), (0.1, 0.2, 0.3, 0.9)).matrix()
    assert np.allclose(T @ invert(T), np.eye(4))
    pos, quat = matrix_to_pose(T)
    assert np.allclose(pos, [1, 2, 3]) and math.isclose(np.linalg.norm(quat), 1.0)


def test_pose_error_is_accurate_for_tiny_rotations():
    a = np.eye(4)
    b = np.eye(4)
    b[:3, :3] = rpy_to_matrix(1e-9, 0, 0)
    dp, dr = pose_error(a, b)
    assert dp == 0 and dr == pytest.approx(1e-9, rel=1e-6)


def test_from_list_checks_length():
    assert Pose.from_list([1, 2, 3, 0, 0, 0, 1]).position == (1, 2, 3)
    with pytest.raises(InvalidPoseError, match="7 values"):
        Pose.from_list([1, 2, 3])
