"""Planning scene: updates, attach/detach, clone isolation, OctoMap, and the checker's exactness."""

import ctypes
import dataclasses
import gc
import threading

import fcl
import numpy as np
import pytest
from conftest import PANDA_URDF, ROOT, urdf_joint, urdf_link

from manipulation_framework.collision import CollisionChecker, ReferenceChecker, pair_tables
from manipulation_framework.collision.edges import SPLIT_EDGES_FROM
from manipulation_framework.collision.exact import ObjectPool
from manipulation_framework.collision.fcl_shapes import fcl_transform
from manipulation_framework.collision.kernel_bounds import GROUP_FROM, HULL_SHARE, joint_groups
from manipulation_framework.collision.sphere_trees import PROBES, probes
from manipulation_framework.collision.swept import leaf_of_triangle, swept_solid
from manipulation_framework.model.errors import InvalidNameError, UnknownLinkError
from manipulation_framework.model.geometry import rpy_to_matrix, transform
from manipulation_framework.model.shapes import Box, Cylinder, Sphere
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.planning.paths import densify
from manipulation_framework.planning.time_parameterization import trajectory_free
from manipulation_framework.robot.body import RobotBody
from manipulation_framework.robot.cell import compose_cell, parse_cell
from manipulation_framework.robot.chain import KinematicChain, rotations
from manipulation_framework.robot.urdf_model import parse_urdf
from manipulation_framework.scene.acm import AllowedCollisions, adjacent_pairs, default_allowed
from manipulation_framework.scene.objects import SceneError, UnknownObjectError, make_object
from manipulation_framework.scene.planning_scene import PlanningScene
from manipulation_framework.scene.scene_yaml import load_joint_goal_request, load_planning_scene

MBM = ROOT / "test" / "data" / "mbm"


@pytest.fixture(scope="module")
def ur10(ur10_cell):
    body = RobotBody(ur10_cell.model)
    allowed = default_allowed(body, ur10_cell.urdf, samples=300)
    return ur10_cell, body, allowed


@pytest.fixture
def scene(ur10):
    _, body, allowed = ur10
    return PlanningScene(body, allowed)


def box(oid, xyz, size=(0.2, 0.2, 0.2)):
    return make_object(oid, [(Box(size), np.eye(4))], transform(None, xyz))


def checker(ur10, scene):
    cell, body, _ = ur10
    return CollisionChecker(body, scene.snapshot(), cell.group("manipulator").chain)


HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])


def tcp_world(ur10, q=HOME):
    cell = ur10[0]
    return cell.model.rigid_transform("world", "base_link") @ cell.group("manipulator").fk(q)


def test_add_move_remove_list(scene):
    scene.add_object(box("a", (1, 0, 1)))
    scene.add_object(box("b", (0, 1, 1)))
    assert scene.object_ids() == ["a", "b"]
    scene.move_object("a", transform(None, (2, 0, 1)))
    assert np.allclose(scene.get_object("a").pose[:3, 3], [2, 0, 1])
    scene.remove_object("b")
    assert scene.object_ids() == ["a"]


def test_bad_requests_change_nothing(scene):
    scene.add_object(box("a", (1, 0, 1)))
    before = scene.snapshot()
    with pytest.raises(SceneError, match="already exists"):
        scene.add_object(box("a", (0, 0, 0)))
    with pytest.raises(UnknownObjectError, match="no object 'zz'"):
        scene.move_object("zz", np.eye(4))
    with pytest.raises(UnknownObjectError):
        scene.remove_object("zz")
    bad = np.eye(4)
    bad[0, 3] = np.nan
    with pytest.raises(SceneError, match="finite"):
        scene.move_object("a", bad)
    with pytest.raises(SceneError, match="positive"):
        make_object("c", [(Box((0.1, -1, 0.1)), np.eye(4))], np.eye(4))
    with pytest.raises(InvalidNameError, match="non-empty"):
        make_object(" ", [(Sphere(0.1), np.eye(4))], np.eye(4))
    with pytest.raises(UnknownLinkError, match="'no_link' is not in robot"):
        scene.attach("a", "no_link")
    assert scene.snapshot() is before


def test_object_pose_in_a_robot_frame(scene, ur10):
    scene.add_object(box("on_table", (0.1, 0, 0.5)), frame="table")
    assert np.allclose(scene.get_object("on_table").pose[:3, 3], [0.1, 0, 0.9])


def test_collision_with_world_object(ur10, scene):
    assert checker(ur10, scene).is_valid(HOME)
    scene.add_object(box("at_tcp", tcp_world(ur10)[:3, 3], (0.1, 0.1, 0.1)))
    check = checker(ur10, scene)
    assert not check.is_valid(HOME)
    names = {c.b for c in check.contacts(HOME)}
    assert names == {"at_tcp"}


def test_a_new_checker_takes_the_fcl_objects_a_dropped_one_gave_back(ur10, scene):
    # a body's FCL objects cost ~0.1 ms each to make: a checker gives them back when dropped and
    # the next checker's queries take them, placed anew, with the same answers
    pool = ObjectPool()
    geometry, other = fcl.Box(0.1, 0.1, 0.1), fcl.Box(0.2, 0.2, 0.2)
    made = pool.take(geometry)
    pool.give(geometry, made)
    assert pool.take(other) is not made and pool.take(geometry) is made
    assert pool.take(geometry) is not made  # taken: a holder has it
    for _ in range(ObjectPool.KEPT + 2):
        pool.give(geometry, fcl.CollisionObject(geometry, fcl.Transform()))
    assert sum(pool.take(geometry) is not None for _ in range(ObjectPool.KEPT)) == ObjectPool.KEPT
    scene.add_object(box("at_tcp", tcp_world(ur10)[:3, 3], (0.1, 0.1, 0.1)))
    answers = []
    for _ in range(2):
        check = checker(ur10, scene)
        answers.append((sorted((c.a, c.b) for c in check.contacts(HOME)), check.is_valid(HOME)))
        del check
    assert answers[0] == answers[1] and answers[0][0] and not answers[0][1]


def test_which_pairs_are_checked_follows_the_acm_of_each_world(ur10, scene):
    # what an assembly checks is kept per ACM: allowing a link / object pair drops that pair (and
    # only it) from the next world's checker, checking it again brings it back, and another world
    # with the first ACM's content gets the first answer
    scene.add_object(box("crate", (0.6, 0.0, 0.3)))

    def checked() -> set[tuple[str, str]]:
        return {(p.a, p.b) for p in checker(ur10, scene).checked_pairs()}

    before = checked()
    link = next(a for a, b in sorted(before) if b == "crate")
    scene.allow([(link, "crate")])
    assert checked() == before - {(link, "crate")}
    scene.edit([scene.allowing([(link, "crate")], allowed=False)])
    assert checked() == before
    other = PlanningScene(ur10[1], ur10[2])  # a new world, an equal ACM of its own
    other.add_object(box("crate", (0.6, 0.0, 0.3)))
    assert {(p.a, p.b) for p in checker(ur10, other).checked_pairs()} == before


def test_a_mesh_vertex_inside_a_box_is_a_contact_found_without_a_descent(ur10, scene):
    # each body carries a few of its mesh's vertices, spread over it: one strictly inside a solid
    # box puts the surface in the box, a contact for certain (colliding states end there)
    check = checker(ur10, scene)
    frames = check.joint_frames(HOME[None])[0]
    meshed = [b for b in check.bodies if b.tree.triangles is not None and len(b.tree.triangles)]
    assert meshed
    for body in meshed:
        found = probes(body.tree)
        vertices = {tuple(v) for v in np.asarray(body.tree.triangles).reshape(-1, 3)}
        assert 1 < len(found) <= PROBES and all(tuple(v) in vertices for v in found)
        spread = np.linalg.norm(found[:, None] - found[None], axis=2).max()
        assert spread > 0.5 * np.ptp(np.asarray(body.tree.triangles).reshape(-1, 3), axis=0).max()
    body = meshed[-1]
    at = frames[body.joint] @ np.append(probes(body.tree)[0], 1.0)
    scene.add_object(box("speck", at[:3], (0.002, 0.002, 0.002)))
    check = checker(ur10, scene)
    assert not check.is_valid(HOME) and ("speck" in {c.b for c in check.contacts(HOME)})


def test_a_box_turned_any_way_with_a_corner_at_a_link_is_decided_as_fcl_decides(ur10, scene):
    # a link's capsule beside a box's edge or corner, where no face plane of the box separates
    # them: the bounds must not clear it (the exact capsule-box distance), nor a descent miss it
    cell = ur10[0]
    chain = cell.group("manipulator").chain
    rng = np.random.default_rng(11)
    bare = checker(ur10, scene)
    frames = bare.joint_frames(HOME[None])[0]
    meshed = [b for b in bare.bodies if b.tree.triangles is not None and len(b.tree.triangles)]
    answers = []
    for trial in range(24):
        body = meshed[trial % len(meshed)]
        vertices = np.asarray(body.tree.triangles).reshape(-1, 3)
        v = (frames[body.joint] @ np.append(vertices[rng.integers(len(vertices))], 1.0))[:3]
        turn = rpy_to_matrix(*rng.uniform(-np.pi, np.pi, 3))
        size = rng.uniform(0.02, 0.1, 3)
        corner = v + rng.normal(size=3) / np.sqrt(3) * rng.uniform(-0.004, 0.004)
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = turn, corner + turn @ (size / 2)
        world = PlanningScene(ur10[1], ur10[2])
        world.add_object(make_object("corner", [(Box(tuple(size)), np.eye(4))], pose))
        kernel = CollisionChecker(ur10[1], world.snapshot(), chain)
        assert kernel.uses_kernel
        reference = ReferenceChecker(ur10[1], world.snapshot(), chain)  # plain FCL
        answers.append(kernel.is_valid(HOME))
        assert answers[-1] == reference.valid(HOME), f"trial {trial}: {body.name}"
    assert 0 < sum(answers) < len(answers)  # both answers occur


#: an arm of primitives whose wrist carries a long tool of five links (a flange, a palm, two
#: fingers, a tip): a joint group whose capsule is much tighter than its sphere
LONG_TOOL_ARM = "".join(
    [
        '<robot name="long_tool_arm"><link name="world"/>',
        urdf_link("column", '<cylinder radius="0.06" length="0.3"/>', "0 0 0.15"),
        urdf_joint("turn", "revolute", "world", "column", "0 0 0"),
        urdf_link("upper", '<box size="0.45 0.07 0.07"/>', "0.225 0 0"),
        urdf_joint("shoulder", "revolute", "column", "upper", "0 0 0.35", "0 1 0"),
        urdf_link("fore", '<box size="0.06 0.06 0.06"/>', "0 0 0"),
        urdf_joint("wrist", "revolute", "upper", "fore", "0.5 0 0", "1 0 0"),
        urdf_link("flange", '<cylinder radius="0.035" length="0.04"/>', "0.02 0 0"),
        urdf_joint("to_flange", "fixed", "fore", "flange", "0.04 0 0"),
        urdf_link("palm", '<box size="0.08 0.06 0.05"/>', "0.04 0 0"),
        urdf_joint("to_palm", "fixed", "flange", "palm", "0.04 0 0"),
        urdf_link("finger_a", '<box size="0.1 0.015 0.02"/>', "0.05 0.02 0"),
        urdf_joint("to_finger_a", "fixed", "palm", "finger_a", "0.08 0 0"),
        urdf_link("finger_b", '<box size="0.1 0.015 0.02"/>', "0.05 -0.02 0"),
        urdf_joint("to_finger_b", "fixed", "palm", "finger_b", "0.08 0 0"),
        urdf_link("tip", '<sphere radius="0.015"/>', "0 0 0"),
        urdf_joint("to_tip", "fixed", "palm", "tip", "0.2 0 0"),
        "</robot>",
    ]
)


def test_a_long_tools_group_capsule_clears_only_what_fcl_finds_free():
    # the tool's links are cleared together where the group's capsule is farther from a box than
    # its radius: random states among boxes must be decided as plain FCL decides them
    model = parse_urdf(LONG_TOOL_ARM)
    body = RobotBody(model)
    chain = KinematicChain(model, "world", "fore")
    allowed = default_allowed(body, LONG_TOOL_ARM, samples=300)
    world = PlanningScene(body, allowed)
    rng = np.random.default_rng(21)
    for i in range(10):  # boards and posts about the tool's reach, turned any way
        pose = np.eye(4)
        pose[:3, :3] = rpy_to_matrix(*rng.uniform(-np.pi, np.pi, 3))
        direction = rng.normal(size=3)
        pose[:3, 3] = direction / np.linalg.norm(direction) * rng.uniform(0.4, 0.7) + np.array([0.0, 0.0, 0.35])
        size = tuple(rng.choice([0.02, 0.15, 0.3], 3, replace=False))
        world.add_object(make_object(f"board{i}", [(Box(size), np.eye(4))], pose))
    check = CollisionChecker(body, world.snapshot(), chain)
    assert check.uses_kernel
    k = check.kernel
    _, spheres, hulls, group = joint_groups(k.body_joint, k.body_capsule)
    assert (group >= 0).sum() >= 5 and 0 <= hulls[0, 6] <= HULL_SHARE * spheres[0, 3]
    states = chain.random_configurations(1500, rng)
    reference = ReferenceChecker(body, world.snapshot(), chain)  # plain FCL
    exact = np.array([reference.valid(q) for q in states])
    assert np.array_equal(check.valid_states(states), exact)
    assert 0.2 < exact.mean() < 0.9  # both answers occur


def test_attach_moves_with_robot_and_detach_restores(ur10, scene):
    cell = ur10[0]
    tcp = tcp_world(ur10)
    scene.add_object(make_object("part", [(Cylinder(0.03, 0.1), np.eye(4))], tcp))
    fingers = ["gripper_left_finger", "gripper_right_finger", "gripper_base_link"]
    scene.attach("part", "gripper_tcp", touch_links=fingers)
    assert scene.object_ids() == []
    check = checker(ur10, scene)
    assert check.is_valid(HOME)  # touching only its touch links
    # carried into the table: the part itself collides with the table
    low = np.array([0.0, -0.6, 2.2, -3.1, -1.5708, 0.0])
    contacts = check.contacts(low)
    assert any(c.a == "part" and c.b == "table" for c in contacts)
    scene.detach("part")
    assert np.allclose(scene.get_object("part").pose, tcp, atol=1e-9)
    with pytest.raises(UnknownObjectError, match="is not attached: it is a world object"):
        scene.detach("part")
    del cell


def test_grasps_at_ever_new_grips_keep_a_bounded_number_of_sphere_trees(ur10, scene):
    # every grasp holds the object at a new grip and the fingers at a new opening: a soak of 200
    # pick/place cycles found a sphere tree and a swept solid kept for each, for the process's life
    def live_trees() -> int:
        gc.collect()
        return sum(type(o).__name__ == "SphereTree" for o in gc.get_objects())

    fingers = ["gripper_left_finger", "gripper_right_finger", "gripper_base_link"]
    checker(ur10, scene).is_valid(HOME)
    before = live_trees()
    for k in range(40):
        grip = tcp_world(ur10) @ transform(None, (0.0, 0.0, 1e-4 * k))
        scene.add_object(make_object("part", [(Cylinder(0.03, 0.1), np.eye(4))], grip))
        scene.attach("part", "gripper_tcp", touch_links=fingers)
        scene.set_robot_state({"gripper_finger_joint": 0.03 + 1e-4 * k})
        check = checker(ur10, scene)
        assert check.is_valid(HOME)
        scene.detach("part")
        scene.remove_object("part")
    del check
    assert live_trees() <= before + 20


def test_clone_is_isolated_from_later_changes(scene):
    scene.add_object(box("a", (1, 0, 1)))
    clone = scene.clone()
    snap = scene.snapshot()
    scene.add_object(box("b", (0, 1, 1)))
    clone.remove_object("a")
    assert clone.object_ids() == [] and scene.object_ids() == ["a", "b"]
    assert sorted(snap.world) == ["a"]


def test_snapshot_is_consistent_while_another_thread_updates(scene):
    scene.add_object(box("a", (1, 0, 1)))
    snap = scene.snapshot()
    stop = threading.Event()

    def writer():
        i = 0
        while not stop.is_set() and i < 500:
            scene.add_object(box(f"x{i}", (0, 0, 3)))
            scene.move_object("a", transform(None, (1 + 0.001 * i, 0, 1)))
            i += 1

    t = threading.Thread(target=writer)
    t.start()
    seen = [(sorted(snap.world), snap.world["a"].pose[0, 3]) for _ in range(200)]
    stop.set()
    t.join()
    assert all(s == (["a"], 1.0) for s in seen)
    assert len(scene.object_ids()) > 1
    versions = scene.snapshot().version
    assert versions > snap.version


def test_octomap_insert_collide_and_clear(ur10, scene):
    tcp = tcp_world(ur10)[:3, 3]
    rng = np.random.default_rng(0)
    points = tcp + rng.uniform(-0.05, 0.05, size=(2000, 3))
    scene.insert_point_cloud(points, origin=tcp + np.array([0, 0, 1.0]))
    assert scene.snapshot().octomap.occupied_count > 0
    check = checker(ur10, scene)
    assert not check.is_valid(HOME)
    assert any(c.b == "<octomap>" for c in check.contacts(HOME))
    scene.clear_octomap()
    assert checker(ur10, scene).is_valid(HOME)


def test_a_cloud_into_an_empty_octomap_marks_what_ray_casting_marks(rng):
    import octomap

    from manipulation_framework.scene.octomap_layer import OctomapLayer

    points = np.column_stack([rng.uniform(0.2, 0.9, 5000), rng.normal(0, 0.01, 5000), rng.uniform(0.8, 1.4, 5000)])
    origin = np.array([1.3, 1.5, 1.9])
    reference = octomap.OcTree(0.02)
    reference.insertPointCloud(points, origin, maxrange=2.5)
    expected = {
        tuple(np.round(leaf.getCoordinate(), 6)) for leaf in reference.begin_leafs() if reference.isNodeOccupied(leaf)
    }
    layer = OctomapLayer(0.02).inserted(points, origin, max_range=2.5)
    centers, halves = layer.occupied_voxels
    assert {tuple(np.round(c, 6)) for c in centers} == expected and np.all(halves == 0.01)
    # and the layer's tree holds them (a copy of it, walked leaf by leaf: no new points)
    walked, _ = layer.inserted(np.zeros((0, 3)), origin).occupied_voxels
    assert {tuple(np.round(c, 6)) for c in walked} == expected
    # into a layer that holds something, beams clear what they cross: seen through often enough
    # (a hit weighs more than a miss in OctoMap), a voxel in the way goes
    layer = OctomapLayer(0.02).inserted(np.array([[1.01, 0.85, 1.51]]), origin)
    beam_end = origin + 2.0 * (np.array([1.01, 0.85, 1.51]) - origin)
    for _ in range(3):
        layer = layer.inserted(beam_end[None], origin)
    centers, _ = layer.occupied_voxels
    assert len(centers) == 1 and np.linalg.norm(centers[0] - beam_end) < 0.02


def test_the_octomap_occupancy_grid_is_on_the_voxels_and_cropped_to_the_workspace(rng):
    from manipulation_framework.scene.octomap_layer import CROP, OctomapLayer

    points = rng.uniform(-3.0, 3.0, (4000, 3))
    layer = OctomapLayer(0.02).inserted(points, np.zeros(3))
    centers, _ = layer.occupied_voxels
    whole = layer.occupancy_grid()
    assert int(whole.occupied.sum()) == len(centers)  # one cell per voxel: on its lattice
    assert np.allclose(np.round(whole.origin / 0.02), whole.origin / 0.02)
    assert whole.margin == np.inf  # every voxel is in it
    # each level's cell is occupied exactly when one of the cells below it is
    for below, above in zip(whole.levels, whole.levels[1:]):
        cells = np.argwhere(below) // 2
        expected = np.zeros(above.shape, dtype=bool)
        expected[tuple(cells.T)] = True
        assert np.array_equal(above.astype(bool), expected)
    assert whole.levels[-1].shape == (1, 1, 1) or len(whole.levels) == 12
    centre, radius = np.array([0.5, 0.0, 0.2]), 1.0
    cropped = layer.occupancy_grid(within=(centre, radius))
    near = np.all(np.abs(centers - centre) <= radius + CROP + 0.01, axis=1)
    assert cropped.occupied.sum() == near.sum() < len(centers)
    assert np.prod(cropped.shape) < np.prod(whole.shape)
    assert cropped.margin == CROP  # no answer for wider spheres: voxels left out lie beyond it


def test_a_pruned_octomap_voxel_fills_exactly_its_cells(rng):
    from manipulation_framework.scene.octomap_layer import OctomapLayer

    res = 0.02
    # a 4 x 4 x 4 cm block on the lattice, ray-cast into a map that holds a voxel already (a leaf, at an
    # odd cell): OctoMap prunes the block's 8 voxels into one node
    block = (np.array(np.meshgrid(*[np.arange(4) * 0.01 + 0.005] * 3)).reshape(3, -1).T) + 0.4
    lone = np.array([[1.01, 0.21, 0.61]])
    origin = np.array([0.4, 0.4, 3.0])
    layer = OctomapLayer(res).inserted(lone, origin).inserted(block, origin)
    centers, halves = layer.occupied_voxels
    assert halves.max() > 0.75 * res  # a pruned node is there
    grid = layer.occupancy_grid()
    assert np.allclose(np.round(grid.origin / res), grid.origin / res)  # on the lattice
    assert int(grid.occupied.sum()) == int(np.sum((2 * halves / res) ** 3).round())  # cells are the voxels


def test_the_kernel_agrees_with_fcl_state_by_state_in_a_perceived_scene(ur10, scene, rng):
    cell = ur10[0]
    tcp = tcp_world(ur10)[:3, 3]
    # a wall of points across the arm's reach, and a blob at the tool, seen from above
    u, v = np.meshgrid(np.linspace(-0.8, 0.8, 120), np.linspace(0.0, 1.2, 90))
    wall = np.column_stack([np.full(u.size, 0.45), u.ravel(), v.ravel() + 0.8]) + rng.normal(0, 0.003, (u.size, 3))
    blob = tcp + rng.uniform(-0.06, 0.06, (800, 3)) + np.array([0.0, 0.0, 0.12])
    scene.insert_point_cloud(np.vstack([wall, blob]), origin=np.array([0.0, 0.0, 3.0]))
    check = checker(ur10, scene)
    assert check.uses_kernel
    group = cell.group("manipulator")
    states = np.vstack([group.chain.random_configurations(250, rng), HOME + rng.normal(0, 0.15, (150, 6))])
    kernel = check.valid_states(states)
    reference = ReferenceChecker(ur10[1], scene.snapshot(), group.chain)  # plain FCL, none of the checker's code
    exact = np.array([reference.valid(q) for q in states])
    assert np.array_equal(kernel, exact)
    assert 0.1 < kernel.mean() < 0.9  # both answers occur


def test_the_checker_agrees_with_plain_fcl_with_an_attached_object_an_octomap_and_padding(ur10, rng):
    cell = ur10[0]
    fingers = ("gripper_left_finger", "gripper_right_finger")
    body = RobotBody(cell.model, padding={name: 0.01 for name in fingers})  # their own: no pair tables
    scene = PlanningScene(body, ur10[2])
    tcp = tcp_world(ur10)
    scene.add_object(box("carried", (tcp @ np.array([0, 0, 0.05, 1]))[:3], (0.05, 0.05, 0.12)))
    scene.attach("carried", "gripper_base_link", touch_links=fingers)
    scene.add_object(box("post", (0.55, 0.35, 1.2), (0.08, 0.08, 0.8)))
    u, v = np.meshgrid(np.linspace(-0.7, 0.7, 90), np.linspace(0.0, 1.0, 60))
    wall = np.column_stack([np.full(u.size, -0.5), u.ravel(), v.ravel() + 0.85])
    scene.insert_point_cloud(wall + rng.normal(0, 0.003, wall.shape), origin=np.array([1.5, 0.0, 2.5]))
    chain = cell.group("manipulator").chain
    check = CollisionChecker(body, scene.snapshot(), chain)
    reference = ReferenceChecker(body, scene.snapshot(), chain)
    states = np.vstack([chain.random_configurations(300, rng), HOME + rng.normal(0, 0.4, (200, 6))])
    exact = np.array([reference.valid(q) for q in states])
    assert np.array_equal(check.valid_states(states), exact)
    assert 0.1 < exact.mean() < 0.9
    # each kind of contact occurs: the carried box, the OctoMap, the padded fingers, a link
    kinds = {pair for q in states[~exact][:120] for pair in reference.contacts(q)}
    named = {name for pair in kinds for name in pair}
    assert {"carried", "<octomap>", "post"} <= named, sorted(kinds)


def test_padding_makes_near_misses_collide(ur10):
    cell, _, _ = ur10
    tcp = tcp_world(ur10)
    near = box("near", (tcp @ np.array([0, 0, 0.09, 1]))[:3], (0.1, 0.1, 0.1))  # 3 cm beyond the fingertips
    # the fingers' padding: a near miss for them alone (padding every link rebuilds every pair
    # table of the arm, a minute of this suite, for the same behaviour)
    fingers = ("gripper_left_finger", "gripper_right_finger")
    for padding, free in ((0.0, True), (0.05, False)):
        body = RobotBody(cell.model, padding={name: padding for name in fingers})
        scene = PlanningScene(body, AllowedCollisions().with_pairs(adjacent_pairs(body)))
        scene.allow([("table", "base_link"), ("gripper_left_finger", "gripper_base_link")])
        scene.add_object(near)
        check = CollisionChecker(body, scene.snapshot(), cell.group("manipulator").chain)
        assert ("near" in {c.b for c in check.contacts(HOME)}) is not free
        assert check.is_valid(HOME) is free


# ---- exactness of the accelerated checker on MotionBenchMaker scenes ------------------------


@pytest.fixture(scope="module")
def ur5_mbm():
    """example-robot-data's UR5 mounted as in MotionBenchMaker's UR5 problems."""
    config = parse_cell(
        {
            "robot": {
                "urdf": "package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf",
                "parent": "world",
                "xyz": [0, 0, 0.9144],
                "rpy": [0, 0, 1.57],
            }
        }
    )
    urdf = compose_cell(config)
    model = parse_urdf(urdf)
    body = RobotBody(model)
    return model, body, default_allowed(body, urdf, samples=300), KinematicChain(model, "base_link", "tool0")


def mbm_checker(ur5_mbm, scene_file: str) -> CollisionChecker:
    """The checker of the UR5 in one MotionBenchMaker scene file."""
    model, body, allowed, chain = ur5_mbm
    scene = PlanningScene(body, allowed)
    for obj in load_planning_scene(MBM / scene_file).objects:
        scene.add_object(obj)
    return CollisionChecker(body, scene.snapshot(), chain)


@pytest.mark.parametrize("name", ["table_pick", "box", "bookshelf_small"])
def test_fast_checker_never_calls_a_colliding_state_free(ur5_mbm, name):
    chain = ur5_mbm[3]
    check = mbm_checker(ur5_mbm, f"{name}_scene0001.yaml")
    states = chain.random_configurations(3334, np.random.default_rng(7))
    fast = check.valid_states(states)
    # the reference: plain python-fcl over the URDF's meshes, pair by pair (none of the checker's code)
    reference = ReferenceChecker(ur5_mbm[1], check.state, chain)
    exact = np.array([reference.valid(q) for q in states])
    assert np.sum(fast & ~exact) == 0, "fast path called a colliding state free"
    assert np.array_equal(fast, exact)  # and, being confirmed by FCL, it never rejects a free one
    assert 0.05 < exact.mean() < 0.95  # the scene is neither empty nor blocking everything


def test_mesh_triangles_against_a_cylinder_decide_as_fcl_does(ur5_mbm):
    model, body, allowed, chain = ur5_mbm
    q0 = np.array([0.3, -1.2, 1.4, -1.0, -1.5, 0.2])
    probe = CollisionChecker(body, PlanningScene(body, allowed).snapshot(), chain)
    wrist = probe.joint_frames(q0[None])[0][5][:3, 3]  # wrist 3's joint, in the planning frame
    scene = PlanningScene(body, allowed)
    # a can standing 6 cm beside wrist 3: small moves of the arm graze it, touch it or clear it
    can = make_object("can", [(Cylinder(0.03, 0.25), np.eye(4))], transform(None, wrist + [0.0, 0.06, 0.0]))
    scene.add_object(can)
    check = CollisionChecker(body, scene.snapshot(), chain)
    states = q0 + np.random.default_rng(12).uniform(-0.08, 0.08, (1500, chain.dof))
    exact = np.array([not check.contacts(q) for q in states])
    assert 0.1 < exact.mean() < 0.9  # both occur
    assert np.array_equal(check.valid_states(states), exact)
    # the kernel settles most of the near states itself: few pairs with the can reach FCL
    pre = check.precheck(states)
    to_fcl = {s for s, _, other in pre.suspects if other == "can"}
    assert pre.near.sum() > 300 and len(to_fcl) < 0.2 * pre.near.sum()


def test_pair_tables_only_certify_pairs_that_are_apart(ur5_mbm):
    model, body, allowed, chain = ur5_mbm
    check = CollisionChecker(body, PlanningScene(body, allowed).snapshot(), chain)
    tabled = [p for p in check.checked_pairs() if p.table is not None]
    assert ("upper_arm_link", "base_link") in {(p.a, p.b) for p in tabled}, "~1.6 cm apart: it gets a table"
    assert any(not p.b_moves for p in tabled) and any(p.b_moves for p in tabled)
    rng = np.random.default_rng(11)
    # (a sweep table that leaves outlying leaves to the kernel bounds the rest only: tested below)
    for info in [p for p in tabled if p.table_is_whole]:
        table = info.table

        def distances(states, info=info):
            return check.pair_distances(info.a, info.b, states)

        states = chain.random_configurations(4000, rng)
        bound = table.certified(states)
        assert 0.3 < np.mean(bound > 0) <= 1.0  # it certifies most states of a near pair ...
        picked = states[bound > 0][:150]
        # ... and never one where the pair is closer than its bound
        assert np.all(distances(picked) >= table.certified(picked) - 1e-9)
        # in contact nothing is certified
        touching = states[:300][distances(states[:300]) <= 0]
        if len(touching):
            assert np.all(table.certified(touching) <= 0)
        # a stored contact witness is a contact: its node state is in contact by FCL
        nodes = np.argwhere(table.witness[0] >= 0)[:40]
        node_states = np.zeros((len(nodes), chain.dof))
        node_states[:, list(table.joints)] = table.lower + table.step * nodes
        assert np.all(distances(node_states) <= 0)  # FCL: 0 for touching meshes, -1 else


def test_a_link_pair_near_in_a_fifth_of_states_gets_a_table_that_keeps_it_from_fcl():
    """The Panda's hand is farther than 3 cm from its link5 in most states, near in a fifth of them
    (decision 126): it gets a table, whose bound holds and which leaves the pair's free states to
    no other test."""
    config = parse_cell({"robot": {"urdf": PANDA_URDF}})
    urdf = compose_cell(config)
    model = parse_urdf(urdf)
    body = RobotBody(model)
    chain = KinematicChain(model, "panda_link0", "panda_link8")
    check = CollisionChecker(body, PlanningScene(body, default_allowed(body, urdf, samples=300)).snapshot(), chain)
    states = chain.random_configurations(600, np.random.default_rng(5))
    distance = check.pair_distances("panda_link5", "panda_hand", states)
    assert np.median(distance) > pair_tables.NEAR  # the median rule would leave it without a table
    assert np.mean((distance > 0) & (distance < 0.05)) > 0.3  # ... but within 5 cm in many
    table = check.pair("panda_link5", "panda_hand").table
    assert table is not None
    bound = table.certified(states)
    assert np.all(distance >= bound - 1e-9)
    certified = states[bound > 0]
    assert len(certified) > 0.5 * len(states)
    pre = check.precheck(certified)
    assert not any((a, b) == ("panda_link5", "panda_hand") for _, a, b in pre.suspects)


def test_refined_table_levels_certify_states_next_to_contact(ur5_mbm):
    model, body, allowed, chain = ur5_mbm
    check = CollisionChecker(body, PlanningScene(body, allowed).snapshot(), chain)
    table = check.pair("forearm_link", "wrist_2_link").table
    assert len(table.distance) == 3  # the grid, its refined cells, their refined free sub-cells
    states = np.zeros((20000, chain.dof))
    states[:, 3:5] = np.random.default_rng(9).uniform(-np.pi, np.pi, (20000, 2))
    bound = table.certified(states)
    coarser = dataclasses.replace(table, **{k: getattr(table, k)[:2] for k in ("distance", "child", "witness")})
    # the deepest level clears states within a few millimetres of contact that the others cannot
    deeper = states[(bound > 0) & (coarser.certified(states) <= 0)]
    assert len(deeper) > 50
    distance = check.pair_distances("forearm_link", "wrist_2_link", deeper)
    assert np.median(distance) < 0.003
    assert np.all(distance >= table.certified(deeper) - 1e-9)  # and the bound still holds there
    # the kernel reads the levels as this does: it leaves the pair to nothing else there
    pre = check.precheck(deeper)
    assert pre.colliding.mean() < 0.5  # (other pairs may touch)
    assert not any((a, b) == ("forearm_link", "wrist_2_link") for _, a, b in pre.suspects)


def test_a_swept_link_table_bounds_the_pair_at_every_angle_of_the_third_joint(ur5_mbm):
    model, body, allowed, chain = ur5_mbm
    check = CollisionChecker(body, PlanningScene(body, allowed).snapshot(), chain)
    info = check.pair("forearm_link", "wrist_3_link")
    assert info.table is not None, "forearm / wrist 3 depends on three joints: it gets its sweep's table"
    assert not info.table_is_whole  # the connector's leaves are left to the kernel (below)
    table = info.table
    wrist_3 = next(b for b in check.bodies if b.name == "wrist_3_link")
    assert table.joints == (3, 4)
    # the sweep holds the link at any angle of its joint, but for the connector's few leaves,
    # which would grow it by 5 mm all around; those leaves are within their reach of it
    tree, axis = wrist_3.tree, np.asarray(chain.joints[5].axis, float)
    solid = swept_solid(tree, axis)
    assert 0 < len(solid.outliers) <= 12 and 0 < solid.outlier_reach < 0.02
    inside = ~np.isin(leaf_of_triangle(tree), solid.outliers)
    corners = tree.triangles[inside].reshape(-1, 3)
    for turn in rotations(axis, np.random.default_rng(4).uniform(-np.pi, np.pi, 8)):
        assert solid.holds(corners @ turn.T).all()
    rng = np.random.default_rng(5)
    leaf = rng.choice(solid.outliers, 2000)
    direction = rng.normal(size=(2000, 3))
    points = tree.centers[leaf] + tree.radii[leaf, None] * direction / np.linalg.norm(direction, axis=1)[:, None]
    along = points @ axis
    radial = points - np.outer(along, axis)
    rho = np.linalg.norm(radial, axis=1)
    inward = np.outer(along, axis) + radial * (np.maximum(rho - solid.outlier_reach, 0.0) / rho)[:, None]
    assert solid.holds(inward).all()
    # near the forearm (folded wrists), at random angles of wrist 3: never closer than the bound
    # but through the connector, which the kernel still tests where the table clears the pair
    states = np.zeros((200000, chain.dof))
    states[:, 3:5] = rng.uniform(-np.pi, np.pi, (200000, 2))
    bound = table.certified(states)
    near = states[(bound > 0) & (bound < 0.004)][:2000]
    assert len(near) > 1000
    near[:, 5] = rng.uniform(-np.pi, np.pi, len(near))
    core = fcl.BVHModel()
    core.beginModel(3 * int(inside.sum()), int(inside.sum()))
    core.addSubModel(corners, np.arange(len(corners)).reshape(-1, 3))
    core.endModel()
    core_object = fcl.CollisionObject(core, fcl.Transform())
    for q in near[:300]:
        frames = check.joint_frames(q[None])[0]
        core_object.setTransform(fcl_transform(frames[wrist_3.joint]))
        mine = check.fcl_objects("forearm_link", q)
        apart = min(fcl.distance(a, core_object, fcl.DistanceRequest(), fcl.DistanceResult()) for a in mine)
        assert apart >= table.certified(q[None])[0] - 1e-9
    touching = check.pair_distances("forearm_link", "wrist_3_link", near) <= 0
    assert touching.sum() >= 10, "the connector reaches the forearm where the core's sweep is clear"
    assert not check.valid_states(near[touching]).any()  # none of those is called free


def test_kernel_triangle_witness_agrees_with_fcl_contact(ur5_mbm):
    model, body, allowed, chain = ur5_mbm
    check = CollisionChecker(body, PlanningScene(body, allowed).snapshot(), chain)
    states = np.zeros((1000, chain.dof))
    states[:, 3:5] = np.random.default_rng(5).uniform(-np.pi, np.pi, (1000, 2))
    witness = check.witnesses("forearm_link", "wrist_2_link", states)
    contact = check.pair_distances("forearm_link", "wrist_2_link", states) <= 0
    assert 20 < contact.sum() < 980  # both cases occur
    # two triangles that the kernel finds intersecting are a contact, and every FCL contact has them
    assert np.array_equal(witness, contact)


def test_the_edge_check_agrees_with_the_reference_at_its_samples(ur5_mbm):
    # an edge passed is free at every sample by plain FCL; an edge refused holds a colliding state
    # at its samples or their refinements (every 1/16 of a step); compiled planners call the same
    # check through its C entry point, including edges long enough to need bigger buffers
    chain = ur5_mbm[3]
    check = mbm_checker(ur5_mbm, "bookshelf_small_scene0001.yaml")
    reference = ReferenceChecker(ur5_mbm[1], check.state, chain)
    q = chain.random_configurations(300, np.random.default_rng(4))
    edges = [(x, x + f * (y - x)) for (x, y), f in zip(zip(q[::2], q[1::2]), np.tile([0.1, 0.3, 1.0], 50))]
    edge_check = check.edge_check(0.01, refine=4)
    free = [edge_check(x, y) for x, y in edges]
    assert 0.1 < np.mean(free) < 0.9  # both outcomes occur

    def collides(x, y, intervals):  # the first colliding state by plain FCL, in order
        return any(not reference.valid(x + t * (y - x)) for t in np.arange(intervals + 1) / intervals)

    for (x, y), passed in zip(edges[:60], free[:60]):
        steps = edge_check.steps(x, y)
        if passed:
            assert not collides(x, y, steps)
        else:
            assert collides(x, y, steps) or collides(x, y, 16 * steps)
    compiled = edge_check.compiled
    motion_free = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)(compiled.function)
    in_c = [motion_free(compiled.pointer, x.ctypes.data, y.ctypes.data) for x, y in edges]
    assert in_c == [int(f) for f in free]
    stats = edge_check.stats()
    assert stats["edges"] == 2 * len(edges) and stats["contact_calls"] > 0  # FCL decided some suspects
    edge_check.close()
    edge_check.close()  # idempotent


def test_the_lazy_screen_finds_a_contact_exactly_where_its_samples_collide(ur5_mbm):
    # the screen (the end and every eighth sample) checks at zero margin, since it certifies
    # nothing: it must still call an edge blocked exactly when one of those samples collides by
    # the state check, on edges among the shelf's boards
    chain = ur5_mbm[3]
    check = mbm_checker(ur5_mbm, "bookshelf_small_scene0001.yaml")
    q = chain.random_configurations(120, np.random.default_rng(11))
    q = q[check.valid_states(q)]  # edges from free states, 0.3 or 0.6 rad long in their longest joint
    edges = [(x, x + f * (y - x) / np.abs(y - x).max()) for (x, y), f in zip(zip(q[::2], q[1::2]), [0.3, 0.6] * 60)]
    edge_check = check.edge_check(0.01)
    outcomes = []
    for a, b in edges:
        steps = edge_check.steps(a, b)
        assert steps >= SPLIT_EDGES_FROM  # split: the screen looks at the eighth samples only
        t = 1.0 - 8.0 * np.arange(steps // 8 + 1) / steps
        collides = not check.valid_states(a + t[:, None] * (b - a)).all()
        screened = edge_check.compiled.screened(a, b)
        assert screened == (0 if collides else 1)
        outcomes.append(collides)
    assert 0 < np.mean(outcomes) < 1  # both outcomes occur
    edge_check.close()


def boundary_points(check, chain, rng, n: int, objects: set[str]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Points just inside the boundary of a contact with one of `objects` (by bisection between a
    free and a colliding random state), with the line's direction into it."""
    q = chain.random_configurations(16 * n, rng)
    ok = check.valid_states(q)
    hits = [y for y in q[~ok] if {c.b for c in check.contacts(y)} & objects]
    points = []
    for x, y in zip(q[ok], hits):
        lo, hi = 0.0, 1.0
        for _ in range(24):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if check.is_valid(x + mid * (y - x)) else (lo, mid)
        p = x + hi * (y - x)
        if {c.b for c in check.contacts(p)} & objects:  # the line may meet a link first
            points.append((p, (y - x) / np.abs(y - x).max()))
    return points[:n]


def grazing_edges(check, points, rng, spacing: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Free-ended edges of 2k + 1 intervals of `spacing`, roughly along the contact boundary, whose
    middle passes a boundary point shifted just outside or just inside."""
    edges = []
    for p, inward in points:
        for shift in np.tile([-1e-3, -1e-4, 3e-4, 1e-3], 4):  # rad along the line into the contact
            d = rng.normal(size=len(p))
            d -= (d @ inward) / (inward @ inward) * inward  # along the boundary, roughly
            d *= spacing / np.abs(d).max()
            c, half = p + shift * inward, rng.integers(1, 6) + 0.5
            if check.is_valid(c - half * d) and check.is_valid(c + half * d):
                edges.append((c - half * d, c + half * d))
    return edges


def sliver_edges(check, points, rng, spacing: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Free-ended edges of 2k + 1 intervals of `spacing` whose middle interval crosses a sliver of
    contact narrower than the interval, with the samples just outside it: the contacts that
    sampling alone misses. A point a little inside the contact is crossed in random directions;
    directions whose contact is wider than an interval are left out."""

    def free_along(p, d, s1):  # where p + s d turns free in (0, s1], by bisection (s1 free)
        s0 = 0.0
        for _ in range(20):
            mid = 0.5 * (s0 + s1)
            s0, s1 = (s0, mid) if check.is_valid(p + mid * d) else (mid, s1)
        return s1

    edges = []
    for boundary, inward in points:
        for depth in np.tile([2e-4, 1e-3], 12):  # rad into the contact along the line
            p = boundary + depth * inward
            d = rng.normal(size=len(p))
            d /= np.abs(d).max()  # a unit of s moves the largest joint by 1 rad
            if check.is_valid(p) or not (check.is_valid(p + spacing * d) and check.is_valid(p - spacing * d)):
                continue  # p is not inside, or the contact is wider than an interval
            s0, s1 = -free_along(p, -d, spacing), free_along(p, d, spacing)
            gap = spacing - (s1 - s0)
            u, k = rng.uniform(0.1, 0.9), rng.integers(0, 4)
            a, b = p + (s0 - u * gap - k * spacing) * d, p + (s1 + (1 - u) * gap + k * spacing) * d
            if check.is_valid(a) and check.is_valid(b):
                edges.append((a, b))
    return edges


@pytest.mark.parametrize("name", ["table_pick", "box", "bookshelf_small"])
def test_an_accepted_edge_is_free_between_its_samples(ur5_mbm, name):
    # edges near contact (grazing it, and crossing slivers of it between samples) and random ones:
    # every edge accepted is free at every 0.0005 rad by the exact check
    chain = ur5_mbm[3]
    check = mbm_checker(ur5_mbm, f"{name}_scene0001.yaml")
    rng = np.random.default_rng(21)
    objects = {o.id for o in load_planning_scene(MBM / f"{name}_scene0001.yaml").objects}
    points = boundary_points(check, chain, rng, 60, objects)
    edges = grazing_edges(check, points, rng, 0.01) + sliver_edges(check, points, rng, 0.01)
    q = chain.random_configurations(100, rng)
    edges += [(x, x + 0.2 * (y - x)) for x, y in zip(q[::2], q[1::2])]
    edge_check = check.edge_check(0.01)

    def free_at(a, b, resolution):
        steps = max(1, int(np.ceil(np.abs(b - a).max() / resolution)))
        return bool(check.valid_states(a + (np.arange(steps + 1) / steps)[:, None] * (b - a)).all())

    certified = np.array([edge_check(a, b) for a, b in edges])
    dense = np.array([free_at(a, b, 0.0005) for a, b in edges])
    sampled = np.array([free_at(a, b, edge_check.resolution) for a, b in edges])
    assert certified.sum() >= 20 and (~dense).sum() >= 20  # both outcomes occur
    assert not (certified & ~dense).any(), "an accepted edge holds a colliding state at 0.0005 rad"
    assert not (certified & ~sampled).any()  # never weaker than its own samples
    edge_check.close()


def test_the_certificate_finds_a_thin_plate_that_sampling_misses(ur10, scene):
    # a 2 mm plate across the tool's way, halfway between two samples 0.1 rad apart: every sample
    # is free, so sampling alone accepts the edge; the certificate refines towards the plate
    resolution = 0.1
    a = HOME.copy()
    b = HOME.copy()
    b[0] += 10 * resolution
    mid = HOME.copy()
    mid[0] += 4.5 * resolution  # halfway between samples 4 and 5
    tcp = tcp_world(ur10, mid)[:3, 3]
    radial = np.array([tcp[0], tcp[1], 0.0]) / np.hypot(tcp[0], tcp[1])
    across = np.cross([0.0, 0.0, 1.0], radial)  # the way the tool moves
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([across, radial, [0.0, 0.0, 1.0]])
    for offset, blocked in ((0.0, True), (0.3, False)):  # then 30 cm farther out: free all along
        pose[:3, 3] = tcp + offset * radial
        scene.add_object(make_object("plate", [(Box((0.002, 0.03, 0.03)), np.eye(4))], pose.copy()))
        check = checker(ur10, scene)
        states = a + (np.arange(11) / 10)[:, None] * (b - a)
        assert check.valid_states(states).all()  # free at every sample
        assert check.is_valid(mid) is not blocked
        assert check.edge_check(resolution)(a, b) is not blocked
        scene.remove_object("plate")


def test_the_lazy_screen_passes_what_its_samples_miss_and_the_whole_check_does_not(ur10, scene):
    # the lazy planners' screen looks at an edge's end and every eighth sample: a plate between
    # two of those (16 cm of the tool's way apart at 0.02 rad) passes it, the whole check refuses
    resolution = 0.02
    a, b, mid = HOME.copy(), HOME.copy(), HOME.copy()
    b[0] += 24 * resolution  # 24 steps: split, its eighth samples 8 steps apart
    mid[0] += 4 * resolution  # halfway between the first two
    tcp = tcp_world(ur10, mid)[:3, 3]
    radial = np.array([tcp[0], tcp[1], 0.0]) / np.hypot(tcp[0], tcp[1])
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross([0.0, 0.0, 1.0], radial), radial, [0.0, 0.0, 1.0]])
    short = HOME.copy()
    short[0] -= 10 * resolution  # away from the plate, too short to split: its screen is the whole check
    for offset, blocked in ((0.0, True), (0.3, False)):
        pose[:3, 3] = tcp + offset * radial
        scene.add_object(make_object("plate", [(Box((0.002, 0.03, 0.03)), np.eye(4))], pose.copy()))
        edges = checker(ur10, scene).edge_check(resolution)
        assert edges.compiled.screened(a, b) == 1  # free at its screened samples, either way
        assert edges(a, b) is not blocked
        assert edges.compiled.screened(HOME, short) == 2
        scene.remove_object("plate")
    at_end = transform(None, tcp_world(ur10, b)[:3, 3])
    scene.add_object(make_object("plate", [(Box((0.002, 0.03, 0.03)), np.eye(4))], at_end))
    assert checker(ur10, scene).edge_check(resolution).compiled.screened(a, b) == 0  # at its end: seen


def test_the_triage_checks_whole_an_edge_whose_screened_samples_are_near_contact(ur10, scene):
    # the shortcutter's triage screens as the lazy screen does (the end and every eighth sample),
    # and where a screened sample is near contact (not certified at its margin) it goes on to the
    # whole check: a plate two steps past the eighth sample passes the screen, not the triage; a
    # plate halfway between two screened samples passes both (the shortcutter's whole check of
    # the edges it keeps refuses it)
    resolution = 0.02
    a, b = HOME.copy(), HOME.copy()
    b[0] += 24 * resolution
    for steps, triaged in ((10.0, 0), (4.0, 1)):
        at = HOME.copy()
        at[0] += steps * resolution
        tcp = tcp_world(ur10, at)[:3, 3]
        radial = np.array([tcp[0], tcp[1], 0.0]) / np.hypot(tcp[0], tcp[1])
        pose = np.eye(4)
        pose[:3, :3] = np.column_stack([np.cross([0.0, 0.0, 1.0], radial), radial, [0.0, 0.0, 1.0]])
        pose[:3, 3] = tcp
        scene.add_object(make_object("plate", [(Box((0.002, 0.03, 0.03)), np.eye(4))], pose))
        edges = checker(ur10, scene).edge_check(resolution)
        assert edges.compiled.screened(a, b) == 1 and not edges(a, b)
        assert edges.triage(a, b) == triaged, steps
        scene.remove_object("plate")
    assert checker(ur10, scene).edge_check(resolution).triage(a, b) == 1  # nothing near: screened only


def test_an_edge_check_gives_up_an_edge_once_its_race_is_over(ur10, scene):
    # a racing search that lost ends within a state of the edge it is checking: its check answers
    # blocked once the race's flag is up, and is itself again once the flag is taken away
    a, b = HOME.copy(), HOME.copy()
    b[0] += 1.0
    edges = checker(ur10, scene).edge_check(0.01, parallel=False).compiled
    stop = np.zeros(1, dtype=np.int32)
    edges.give_up_on(stop)
    assert edges(a, b)
    stop[0] = 1
    assert not edges(a, b) and edges.screened(a, b) == 0
    edges.give_up_on(None)
    assert edges(a, b)
    edges.close()


def test_a_timed_trajectory_is_certified_between_its_waypoints(ur10, scene):
    # the thin plate above, between two waypoints of a trajectory re-checked at 0.1 rad: its
    # samples are all free, the certified re-check is not fooled
    params = PlanningParams(longest_valid_segment=0.1, trajectory_check_resolution=0.1)
    a, b = HOME.copy(), HOME.copy()
    b[0] += 1.0
    mid = HOME.copy()
    mid[0] += 0.45
    waypoints = a + np.linspace(0.0, 1.0, 3)[:, None] * (b - a)
    tcp = tcp_world(ur10, mid)[:3, 3]
    radial = np.array([tcp[0], tcp[1], 0.0]) / np.hypot(tcp[0], tcp[1])
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross([0.0, 0.0, 1.0], radial), radial, [0.0, 0.0, 1.0]])
    for offset, blocked in ((0.0, True), (0.3, False)):
        pose[:3, 3] = tcp + offset * radial
        scene.add_object(make_object("plate", [(Box((0.002, 0.03, 0.03)), np.eye(4))], pose.copy()))
        check = checker(ur10, scene)
        assert check.valid_states(densify(waypoints, 0.1)).all()
        assert trajectory_free(check, waypoints, params) is not blocked
        scene.remove_object("plate")


def test_a_path_checked_in_one_call_answers_as_its_edges_do(ur10, scene):
    # EdgeCheck.path runs the edges of a whole path in one call into C: the same answer as edge by
    # edge, on free paths and on paths with one edge through a box
    scene.add_object(make_object("block", [(Box((0.3, 0.3, 0.3)), np.eye(4))], tcp_world(ur10, HOME)))
    check = checker(ur10, scene)
    edges = check.edge_check(0.02)
    rng = np.random.default_rng(5)
    answers = set()
    for _ in range(12):
        path = HOME + np.cumsum(rng.uniform(-0.4, 0.4, (int(rng.integers(2, 7)), 6)), axis=0)
        path[0] = HOME + np.array([1.2, 0.0, 0.0, 0.0, 0.0, 0.0])  # away from the block
        one_by_one = all(check.edge_check(0.02)(a, b) for a, b in zip(path[:-1], path[1:]))
        assert edges.path(path) is one_by_one
        answers.add(one_by_one)
    assert answers == {True, False}  # both kinds were asked
    edges.close()
    with pytest.raises(ValueError, match="closed"):
        edges.path(np.stack([HOME, HOME]))


def test_motion_check_finds_a_thin_obstacle_between_free_states(ur10, scene):
    a = HOME.copy()
    b = HOME.copy()
    b[0] = 1.2
    mid = HOME.copy()
    mid[0] = 0.6
    scene.add_object(box("wall", tcp_world(ur10, mid)[:3, 3], (0.05, 0.05, 0.3)))
    check = checker(ur10, scene)
    assert check.is_valid(a) and check.is_valid(b) and not check.is_valid(mid)
    assert not check.motion_valid(a, b, resolution=0.01)
    assert check.motion_valid(a, a + 0.001, resolution=0.01)


def test_planning_scene_yaml(tmp_path):
    doc = load_planning_scene(MBM / "box_scene0001.yaml")
    can = next(o for o in doc.objects if o.id == "Can1")
    shape = can.shapes[0][0]
    assert isinstance(shape, Cylinder) and shape.length == pytest.approx(0.14) and shape.radius == pytest.approx(0.03)
    assert ("base_link", "shoulder_link") in doc.allowed_pairs or ("shoulder_link", "base_link") in doc.allowed_pairs
    req = load_joint_goal_request(MBM / "box_request0001.yaml")
    assert req.group == "manipulator" and len(req.goal) == 6
    rot = rpy_to_matrix(0, 0, 0)
    assert rot.shape == (3, 3)


def test_a_joint_group_sphere_holds_every_capsule_of_its_bodies(ur10):
    cell, body, allowed = ur10
    check = CollisionChecker(body, PlanningScene(body, allowed).snapshot(), cell.group("manipulator").chain)
    k = check.kernel
    joints, spheres, _, group = joint_groups(k.body_joint, k.body_capsule)
    on_joint = np.bincount(k.body_joint)
    assert np.array_equal(group >= 0, on_joint[k.body_joint] >= GROUP_FROM)  # crowded joints only
    assert (group >= 0).any()  # the wrist carries the gripper's links
    for b in np.nonzero(group >= 0)[0]:
        centre, radius = spheres[group[b], :3], spheres[group[b], 3]
        ends, r = k.body_capsule[b, :6].reshape(2, 3), k.body_capsule[b, 6]
        assert joints[group[b]] == k.body_joint[b]
        assert np.all(np.linalg.norm(ends - centre, axis=1) + r <= radius)


def test_a_long_joint_group_gets_a_capsule_holding_every_capsule_of_its_bodies():
    rng = np.random.default_rng(3)
    # a long group (a gripper's links along its axis) and a round one (a compact hand)
    along = [np.r_[0.0, 0.0, 0.05 * i, 0.01, 0.0, 0.05 * i + 0.04, 0.02 + 0.005 * i] for i in range(6)]
    round_ = [np.r_[rng.uniform(-0.03, 0.03, 6), 0.03] for _ in range(4)]
    capsules = np.array(along + round_)
    body_joint = np.array([5] * 6 + [3] * 4)
    joints, spheres, hulls, group = joint_groups(body_joint, capsules)
    assert list(joints) == [3, 5]
    long_group, round_group = group[0], group[-1]
    assert 0 <= hulls[long_group, 6] <= HULL_SHARE * spheres[long_group, 3]
    assert hulls[round_group, 6] == -1.0  # hardly tighter than its sphere: none
    hull, hull_r = hulls[long_group, :6].reshape(2, 3), hulls[long_group, 6]
    chord = hull[1] - hull[0]
    for c in along:  # every point of each member capsule lies in the group's
        points = c[:3] + rng.uniform(0, 1, (400, 1)) * (c[3:6] - c[:3])
        away = rng.normal(size=(400, 3))
        points += c[6] * away / np.linalg.norm(away, axis=1, keepdims=True)
        t = np.clip((points - hull[0]) @ chord / (chord @ chord), 0, 1)
        assert np.all(np.linalg.norm(points - (hull[0] + t[:, None] * chord), axis=1) <= hull_r)
