"""The compiled pre-check's model of an assembly: the chain, every sphere tree merged into one set
of node arrays, the obstacles' parts, the checked pairs and their lever arms."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from .assembly import Assembly, capsule, grid_part
from .kernel_model import KernelModel
from .scene_view import Occupancy
from .sphere_trees import SphereTree, probes


@dataclass
class TreeLayout:
    """Where each assembly member's tree starts in the kernel's merged arrays."""

    body_node: list[int] = field(default_factory=list)  # first kernel node of each body's tree
    body_triangle: list[int] = field(default_factory=list)  # first triangle of each body's tree
    obstacle_triangle: list[int] = field(default_factory=list)  # ... and of each obstacle's first part tree

    def triangles(self, pair: tuple[int, int, bool]) -> tuple[int, int]:
        """First kernel triangle of the pair's two trees (contact witnesses are stored relative to them)."""
        i, j, other_is_body = pair
        return self.body_triangle[i], (self.body_triangle if other_is_body else self.obstacle_triangle)[j]


@functools.lru_cache(maxsize=16)
def _merged_triangles(trees: tuple[SphereTree, ...]) -> np.ndarray:
    """The triangles of trees that hold some, in one (T, 9) array; cached on its own: the robot's mesh
    triangles (most of them) are the same whatever objects a scene holds or the robot carries."""
    out = np.ascontiguousarray(np.concatenate([t.triangles for t in trees]).reshape(-1, 9), dtype=np.float64)
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=4)
def _merged_trees(trees: tuple[SphereTree, ...]) -> dict[str, np.ndarray]:
    """All trees' nodes in one set of arrays (child and triangle indices shifted), as the kernel
    reads them; cached, since the robot's trees are the same for every checker of a scene. Only a
    few: an entry holds every robot node (3.4 MB for the UR10 cell) and a merge costs about 1 ms,
    while every object attached with a new grip makes a new tuple (64 entries grew a pick/place
    soak by 100 MB)."""
    offsets = np.cumsum([0] + [len(t.radii) for t in trees[:-1]])
    meshed = tuple(t for t in trees if t.triangles is not None and len(t.triangles))
    tri_offsets, start = {}, 0
    for t in meshed:
        tri_offsets[id(t)] = start
        start += len(t.triangles)
    no_tri = [np.zeros(len(t.radii), np.int32) for t in trees]
    out = {
        "node_c": np.concatenate([t.centers for t in trees]),
        "node_r": np.concatenate([t.radii for t in trees]),
        "node_l": np.concatenate([np.where(t.left >= 0, t.left + o, -1) for t, o in zip(trees, offsets)]),
        "node_rt": np.concatenate([np.where(t.right >= 0, t.right + o, -1) for t, o in zip(trees, offsets)]),
        "node_tri_start": np.concatenate(
            [z if t.tri_start is None else t.tri_start + tri_offsets.get(id(t), 0) for t, z in zip(trees, no_tri)]
        ),
        "node_tri_count": np.concatenate([z if t.tri_count is None else t.tri_count for t, z in zip(trees, no_tri)]),
    }
    dtypes = {"node_c": np.float64, "node_r": np.float64}
    for key, value in out.items():
        out[key] = np.ascontiguousarray(value, dtype=dtypes.get(key, np.int32))
        out[key].setflags(write=False)
    out["tri"] = _merged_triangles(meshed) if meshed else np.zeros((0, 9))
    return out


def kernel_model(assembly: Assembly, octomap: Occupancy | None) -> tuple[KernelModel, TreeLayout]:
    """The kernel's model of the assembly (without pair tables) and where its trees lie; the
    OctoMap's obstacle gets its occupancy grid, cropped to the group's workspace."""
    trees: list[SphereTree] = []
    layout = TreeLayout()
    nodes = triangles = 0  # over the trees added

    def add(tree: SphereTree) -> int:
        nonlocal nodes, triangles
        offset = nodes
        trees.append(tree)
        nodes += len(tree.radii)
        triangles += 0 if tree.triangles is None else len(tree.triangles)
        return offset + tree.root

    bodies, obstacles = assembly.bodies, assembly.obstacles
    body_roots = []
    for b in bodies:
        layout.body_triangle.append(triangles)
        body_roots.append(add(b.tree))
        layout.body_node.append(body_roots[-1] - b.tree.root)
    if assembly.octomap_index >= 0:
        grid = octomap.occupancy_grid(within=assembly.workspace())
        obstacles[assembly.octomap_index].parts = [grid_part(grid, np.eye(4))]
    kinds, owners, poses, sizes, roots, bounds, grids = [], [], [], [], [], [], []
    for index, obs in enumerate(obstacles):
        layout.obstacle_triangle.append(triangles)
        for part in obs.parts:
            kinds.append(part.kind), owners.append(index), poses.append(part.pose)
            sizes.append(part.size), bounds.append(part.bound)
            if part.grid is not None:
                roots.append(len(grids))
                grids.append(part.grid)
            else:
                roots.append(add(part.tree) if part.tree is not None else -1)
    merged = _merged_trees(tuple(trees))
    joints = assembly.chain.joints
    model = KernelModel(
        root=assembly.root_base,
        pre=np.array([j.pre for j in joints]),
        axis=np.array([j.axis for j in joints], dtype=float),
        prismatic=np.array([j.type == "prismatic" for j in joints]),
        parent=np.array(assembly.chain.parents),
        **merged,
        body_joint=np.array([b.joint for b in bodies]),
        body_root=np.array(body_roots),
        body_capsule=np.array([capsule(b.tree) for b in bodies]).reshape(-1, 7),
        body_probes=[probes(b.tree) for b in bodies],
        body_levers=assembly.levers,
        pair_levers=assembly.pair_levers,
        check=assembly.check,
        part_kind=np.array(kinds),
        part_owner=np.array(owners),
        part_pose=np.array(poses).reshape(-1, 4, 4),
        part_size=np.array(sizes).reshape(-1, 3),
        part_root=np.array(roots),
        part_bound=np.array(bounds).reshape(-1, 4),
        pair_a=np.array([i for i, _ in assembly.body_pairs]),
        pair_b=np.array([j for _, j in assembly.body_pairs]),
        grids=grids,
    )
    return model, layout
