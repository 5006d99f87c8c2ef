"""Which points of a cloud lie on the robot itself (as MoveIt's robot self filter)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.spatial import cKDTree

from .robot_body import RobotBody
from .sphere_trees import shapes_tree


def on_robot(body: RobotBody, robot_state: Mapping[str, float], points: np.ndarray, padding: float) -> np.ndarray:
    """True for the points (N, 3, planning frame) within `padding` of a robot link at `robot_state`.

    Conservative: a link's sphere-tree leaves hold all of its shapes, so every point on the robot's
    surface is caught; a point up to a leaf's size off the surface may be caught too."""
    poses = body.tree.link_poses(robot_state)
    centers, radii = [], []
    for name, link in body.links.items():
        if not link.shapes:
            continue
        tree = shapes_tree(list(link.shapes), link.padding)
        leaves = tree.leaves
        pose = poses[name]
        centers.append(tree.centers[leaves] @ pose[:3, :3].T + pose[:3, 3])
        radii.append(tree.radii[leaves])
    inside = np.zeros(len(points), dtype=bool)
    if not centers or not len(points):
        return inside
    centers, radii = np.concatenate(centers), np.concatenate(radii)
    reach = float(radii.max()) + padding
    pairs = cKDTree(points).sparse_distance_matrix(cKDTree(centers), reach, output_type="ndarray")
    close = pairs["v"] <= radii[pairs["j"]] + padding
    inside[pairs["i"][close]] = True
    return inside
