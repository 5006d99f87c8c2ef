"""Which points of a cloud lie on the robot itself (as MoveIt's robot self filter)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.spatial import cKDTree

from ..collision import SphereTree, shapes_tree
from ..model.shapes import Box, Cylinder, Geometry, Mesh, Sphere
from ..robot.body import RobotBody


def on_robot(body: RobotBody, robot_state: Mapping[str, float], points: np.ndarray, padding: float) -> np.ndarray:
    """True for the points (N, 3, planning frame) within `padding` of a robot link at `robot_state`.

    Boxes, cylinders and spheres are tested exactly (grown by the padding and the link's own);
    meshes through their sphere-tree leaves (millimetres wide), which hold every surface point."""
    inside = np.zeros(len(points), dtype=bool)
    if not len(points):
        return inside
    poses = body.tree.link_poses(robot_state)
    cloud = cKDTree(points, balanced_tree=False, compact_nodes=False)
    shapes = [(name, link, shape, origin) for name, link in body.links.items() for shape, origin in link.shapes]
    # primitives first: the points they hold (a fixture's many) are not tested again against mesh leaves
    shapes.sort(key=lambda entry: isinstance(entry[2], Mesh))
    for name, link, shape, origin in shapes:
        grow = padding + link.padding
        pose = poses[name] @ origin
        if isinstance(shape, Mesh):
            tree = shapes_tree([(shape, np.eye(4))], link.padding)
            centre = pose[:3, :3] @ tree.centers[tree.root] + pose[:3, 3]
            radius = tree.radii[tree.root] + padding  # the root holds every leaf
        else:
            centre, radius = pose[:3, 3], _bounding_radius(shape, grow)
        # only the points in a sphere around the shape are tested (most of a view is not)
        near = np.asarray(cloud.query_ball_point(centre, radius, return_sorted=False), dtype=np.int64)
        near = near[~inside[near]]
        if not len(near):
            continue
        if isinstance(shape, Mesh):
            inside[near[_near_leaves(tree, pose, points[near], padding)]] = True
        else:
            local = (points[near] - pose[:3, 3]) @ pose[:3, :3]  # into the shape's frame
            inside[near[_within(shape, local, grow)]] = True
    return inside


def _near_leaves(tree: SphereTree, pose: np.ndarray, points: np.ndarray, padding: float) -> np.ndarray:
    """Points within `padding` of a leaf of the tree placed at `pose`."""
    leaves = tree.leaves
    centers, radii = tree.centers[leaves] @ pose[:3, :3].T + pose[:3, 3], tree.radii[leaves]
    pairs = cKDTree(points).sparse_distance_matrix(
        cKDTree(centers), float(radii.max()) + padding, output_type="ndarray"
    )
    out = np.zeros(len(points), dtype=bool)
    out[pairs["i"][pairs["v"] <= radii[pairs["j"]] + padding]] = True
    return out


def _bounding_radius(shape: Geometry, grow: float) -> float:
    """Radius of a sphere about a primitive's centre that holds it grown by `grow` as `_within` does."""
    if isinstance(shape, Box):
        return float(np.linalg.norm(0.5 * np.asarray(shape.size) + grow))
    if isinstance(shape, Cylinder):
        return float(np.hypot(shape.radius + grow, 0.5 * shape.length + grow))
    if isinstance(shape, Sphere):
        return float(shape.radius + grow)
    raise TypeError(f"no self filter for {type(shape).__name__}")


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
