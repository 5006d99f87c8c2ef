"""Conversion of a kinematic chain into PyKDL (Debian has no kdl_parser_py)."""

from __future__ import annotations

import numpy as np
import PyKDL as kdl

from .chain import KinematicChain


def frame_from_matrix(matrix: np.ndarray) -> kdl.Frame:
    """A KDL frame of a 4x4 transform."""
    m = matrix
    rot = kdl.Rotation(m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2])
    return kdl.Frame(rot, kdl.Vector(m[0, 3], m[1, 3], m[2, 3]))


def matrix_from_frame(frame: kdl.Frame) -> np.ndarray:
    """The 4x4 transform of a KDL frame."""
    out = np.eye(4)
    for r in range(3):
        for c in range(3):
            out[r, c] = frame.M[r, c]
        out[r, 3] = frame.p[r]
    return out


def to_kdl_chain(chain: KinematicChain) -> kdl.Chain:
    """A PyKDL chain with one segment per URDF joint of `chain`, as kdl_parser builds it."""
    out = kdl.Chain()
    for joint in chain.urdf_joints:
        origin = frame_from_matrix(joint.origin)
        axis = origin.M * kdl.Vector(*joint.axis)
        if joint.type == "fixed":
            kjoint = kdl.Joint(joint.name, kdl.Joint.Fixed)
        elif joint.type == "prismatic":
            kjoint = kdl.Joint(joint.name, origin.p, axis, kdl.Joint.TransAxis)
        else:
            kjoint = kdl.Joint(joint.name, origin.p, axis, kdl.Joint.RotAxis)
        out.addSegment(kdl.Segment(joint.child, kjoint, origin))
    return out


def jnt_array(values: np.ndarray) -> kdl.JntArray:
    """A KDL joint array of a vector."""
    out = kdl.JntArray(len(values))
    for i, v in enumerate(values):
        out[i] = float(v)
    return out


def to_numpy(values: kdl.JntArray) -> np.ndarray:
    """A numpy vector of a KDL joint array."""
    return np.array([values[i] for i in range(values.rows())])
