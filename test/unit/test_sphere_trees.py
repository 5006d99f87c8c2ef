"""Sphere trees are conservative: every point of a shape lies in a leaf; every node holds its leaves."""

from __future__ import annotations

import numpy as np
import pytest

from manipulation_framework.collision.sphere_trees import build_tree, shape_leaves, shapes_tree
from manipulation_framework.model.shapes import Box, Cylinder, Mesh, Sphere
from manipulation_framework.robot.resources import resolve_uri

MESH = resolve_uri("package://example-robot-data/robots/ur_description/meshes/ur5/collision/forearm.stl")


def _covered(points: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(points[:, None, :] - centers[None], axis=2)
    return np.any(d <= radii[None] + 1e-12, axis=1)


def _solid_points(shape, rng, n=4000) -> np.ndarray:
    if isinstance(shape, Box):
        return (rng.random((n, 3)) - 0.5) * np.asarray(shape.size)
    if isinstance(shape, Cylinder):
        p = (rng.random((n, 3)) - 0.5) * np.array([2 * shape.radius, 2 * shape.radius, shape.length])
        return p[np.hypot(p[:, 0], p[:, 1]) <= shape.radius]
    p = (rng.random((n, 3)) - 0.5) * 2 * shape.radius
    return p[np.linalg.norm(p, axis=1) <= shape.radius]


@pytest.mark.parametrize("shape", [Box((0.3, 0.05, 0.12)), Cylinder(0.04, 0.4), Sphere(0.07), Box((2.0, 1.0, 0.02))])
@pytest.mark.parametrize("padding", [0.0, 0.01])
def test_solid_covers_hold_every_point_of_the_padded_solid(shape, padding):
    rng = np.random.default_rng(3)
    centers, radii = shape_leaves(shape, padding)
    grown = {
        Box: lambda s: Box(tuple(x + 2 * padding for x in s.size)),
        Cylinder: lambda s: Cylinder(s.radius + padding, s.length + 2 * padding),
        Sphere: lambda s: Sphere(s.radius + padding),
    }[type(shape)](shape)
    points = _solid_points(grown, rng)
    # the corners and rims too, where a cover is most likely to leave a gap
    if isinstance(grown, Box):
        corners = np.array(np.meshgrid(*[[-0.5 * s, 0.5 * s] for s in grown.size])).reshape(3, -1).T
        points = np.vstack([points, corners])
    assert np.all(_covered(points, centers, radii))


def test_mesh_cover_holds_the_surface():
    import trimesh

    mesh = trimesh.load(MESH, force="mesh")
    points, _ = trimesh.sample.sample_surface(mesh, 5000, seed=4)
    points = np.vstack([points, mesh.vertices])
    centers, radii = shape_leaves(Mesh(str(MESH)), 0.0)
    assert np.all(_covered(points, centers, radii))
    assert radii.max() < 0.012  # leaves stay small: that is what clears near pairs


def test_every_node_encloses_all_leaves_below_it():
    rng = np.random.default_rng(5)
    centers, radii = rng.normal(size=(301, 3)), rng.random(301) * 0.1
    tree = build_tree(centers, radii)
    below: dict[int, list[int]] = {}

    def collect(n: int) -> list[int]:
        below[n] = [n] if tree.left[n] < 0 else collect(int(tree.left[n])) + collect(int(tree.right[n]))
        return below[n]

    collect(tree.root)
    assert sorted(below) == list(range(len(tree.radii)))  # every node reached once from the root
    assert len(below[tree.root]) == 301
    for node, leaves in below.items():
        reach = np.linalg.norm(tree.centers[leaves] - tree.centers[node], axis=1) + tree.radii[leaves]
        assert np.all(reach <= tree.radii[node] + 1e-9)
    # the leaves are the input spheres
    got = sorted(zip(*np.round(tree.centers[tree.leaves].T, 9), np.round(tree.radii[tree.leaves], 9)))
    assert got == sorted(zip(*np.round(centers.T, 9), np.round(radii, 9)))


def test_posed_shapes_share_one_tree_in_the_common_frame():
    pose = np.eye(4)
    pose[:3, 3] = [1.0, 2.0, 3.0]
    tree = shapes_tree([(Sphere(0.1), np.eye(4)), (Sphere(0.1), pose)])
    leaves = tree.centers[tree.leaves]
    assert sorted(map(tuple, leaves.round(9))) == [(0.0, 0.0, 0.0), (1.0, 2.0, 3.0)]
