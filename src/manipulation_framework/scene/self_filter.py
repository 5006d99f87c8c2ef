"""Which points of a cloud lie on the robot itself (as MoveIt's robot self filter)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.spatial import cKDTree

from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere
from .robot_body import RobotBody
from .sphere_trees import shapes_tree


def on_robot(body: RobotBody, robot_state: Mapping[str, float], points: np.ndarray, padding: float) -> np.ndarray:
    """True for the points (N, 3, planning frame) within `padding` of a robot link at `robot_state`.

    Boxes, cylinders and spheres are tested exactly (grown by the padding and the link's own);
    meshes through their sphere-tree leaves (millimetres wide), which hold every surface point."""
    inside = np.zeros(len(points), dtype=bool)
    if not len(points):
        return inside
    poses = body.tree.link_poses(robot_state)
    centers, radii = [], []
    for name, link in body.links.items():
        grow = padding + link.padding
        for shape, origin in link.shapes:
            pose = poses[name] @ origin
            if isinstance(shape, Mesh):
                tree = shapes_tree([(shape, np.eye(4))], link.padding)
                leaves = tree.leaves
                centers.append(tree.centers[leaves] @ pose[:3, :3].T + pose[:3, 3])
                radii.append(tree.radii[leaves])
            else:
                local = (points - pose[:3, 3]) @ pose[:3, :3]  # into the shape's frame
                inside |= _within(shape, local, grow)
    if centers:
        centers, radii = np.concatenate(centers), np.concatenate(radii)
        pairs = cKDTree(points).sparse_distance_matrix(
            cKDTree(centers), float(radii.max()) + padding, output_type="ndarray"
        )
        close = pairs["v"] <= radii[pairs["j"]] + padding
        inside[pairs["i"][close]] = True
    return inside


def _within(shape: Geometry, local: np.ndarray, grow: float) -> np.ndarray:
    """Points (shape frame) within `grow` of a primitive (a box's grown corners count as in)."""
    if isinstance(shape, Box):
        return np.all(np.abs(local) <= 0.5 * np.asarray(shape.size) + grow, axis=1)
    if isinstance(shape, Cylinder):
        radial = np.hypot(local[:, 0], local[:, 1])
        return (radial <= shape.radius + grow) & (np.abs(local[:, 2]) <= 0.5 * shape.length + grow)
    if isinstance(shape, Sphere):
        return np.linalg.norm(local, axis=1) <= shape.radius + grow
    raise TypeError(f"no self filter for {type(shape).__name__}")
