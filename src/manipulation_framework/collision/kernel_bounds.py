"""The cheap bounds the kernel tests before a tree: a capsule holding a set of balls, and per crowded
joint a sphere and a capsule holding all its bodies' capsules."""

from __future__ import annotations

import numpy as np

#: joints carrying at least this many bodies get a group sphere (fewer: their own tests are cheaper)
GROUP_FROM = 3
#: a group's capsule is tested where the sphere does not clear a box or a body only when its
#: radius is at most this share of the sphere's (the UR gripper's 0.55, the Panda hand's 0.79)
HULL_SHARE = 2 / 3


def joint_groups(body_joint: np.ndarray, capsules: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Group joints (G,), a sphere (G, 4: centre, radius) and a capsule (G, 7: segment ends,
    radius; -1: none, where it would not be under HULL_SHARE of the sphere's) holding each
    group's capsules, and each body's group (B,), -1 for bodies on joints with fewer than
    GROUP_FROM bodies."""
    body_joint = np.asarray(body_joint, dtype=int)
    joints, counts = np.unique(body_joint, return_counts=True) if len(body_joint) else (np.zeros(0, int), [])
    joints = joints[np.asarray(counts) >= GROUP_FROM]
    body_group = np.full(len(body_joint), -1)
    spheres, group_capsules = np.zeros((len(joints), 4)), np.zeros((len(joints), 7))
    for k, joint in enumerate(joints):
        members = np.nonzero(body_joint == joint)[0]
        ends = capsules[members, :6].reshape(-1, 3)
        lo, hi = ends.min(axis=0), ends.max(axis=0)
        centre = 0.5 * (lo + hi)
        reach = np.linalg.norm(capsules[members, :6].reshape(-1, 2, 3) - centre, axis=2).max(axis=1)
        spheres[k, :3] = centre
        spheres[k, 3] = float(np.max(reach + capsules[members, 6])) * (1 + 1e-9) + 1e-9
        group_capsules[k] = holding_capsule(ends, np.repeat(capsules[members, 6], 2))
        if group_capsules[k, 6] > HULL_SHARE * spheres[k, 3]:
            group_capsules[k, 6] = -1.0  # hardly tighter than the sphere: not worth its test
        body_group[members] = k
    return joints, spheres, group_capsules, body_group


def holding_capsule(centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """A capsule (7,: segment ends, radius) along the balls' main axis holding every ball
    (centers, radii). A capsule lies within it when both its ends' balls do (the distance to a
    segment is convex)."""
    mean = centers.mean(axis=0)
    axis = np.linalg.svd(centers - mean, full_matrices=False)[2][0] if len(centers) > 1 else np.array([1.0, 0, 0])
    along = (centers - mean) @ axis
    ends = mean + np.outer([along.min(), along.max()], axis)
    t = np.clip((centers - ends[0]) @ (ends[1] - ends[0]) / max(float(np.sum((ends[1] - ends[0]) ** 2)), 1e-18), 0, 1)
    off_axis = np.linalg.norm(centers - (ends[0] + t[:, None] * (ends[1] - ends[0])), axis=1)
    return np.concatenate([ends.ravel(), [float(np.max(off_axis + radii)) * (1 + 1e-9)]])
