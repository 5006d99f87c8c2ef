"""Damaged caches and a missing compiler: each damaged entry is found, logged and rebuilt once, and
planning works without a C compiler (FCL alone; OMPL's RRTConnect for the compiled planner).

Every test that damages a cache does it in its own copy (MANIPULATION_FRAMEWORK_CACHE), never in
the user's cache. Native libraries and pair tables are damaged for subprocesses: a truncated
library mapped by pytest would kill it, and pair tables are remembered per process.
"""

import ctypes
import json
import logging
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from manipulation_framework.collision import sphere_kernel
from manipulation_framework.planning import compiled_planners
from manipulation_framework.robot.body import RobotBody
from manipulation_framework.runtime import cache, native
from manipulation_framework.scene.acm import default_allowed

KINDS = ("acm", "pair_tables", "native")
CELL = ROOT / "config" / "cells" / "ur10" / "cell.yaml"
LIBRARIES = {"sphere_kernel": sphere_kernel, "rrt_connect": compiled_planners}  # modules with SOURCE, FLAGS, ABI

# the UR10 cell with a wall between HOME and GOAL (as in test_planning.py), after prepare_native()
SETUP = """
import json, logging, sys
sys.path.insert(0, {src!r})
logging.basicConfig(level=logging.INFO, stream=sys.stderr, format="%(levelname)s %(name)s: %(message)s")
import numpy as np
from manipulation_framework.runtime import cache
from manipulation_framework.model.geometry import transform
from manipulation_framework.model.shapes import Box
from manipulation_framework.planning.compiled_planners import prepare_native
from manipulation_framework.planning.context import PlanningContext
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.planning.paths import densify
from manipulation_framework.robot.config import load_robot
from manipulation_framework.scene.acm import default_allowed
from manipulation_framework.scene.objects import make_object
from manipulation_framework.scene.planning_scene import PlanningScene
from manipulation_framework.robot.body import RobotBody

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
GOAL = np.array([1.5, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
MID = np.array([0.75, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
read = []  # cache entries read, in order
real_read = cache.read_entry
def spy(path):
    read.append(str(path))
    return real_read(path)
cache.read_entry = spy
status = prepare_native()  # as the node does at start
cell = load_robot({cell!r})
body = RobotBody(cell.model)
scene = PlanningScene(body, default_allowed(body, cell.urdf, samples=300))
group = cell.group("manipulator")
tcp = cell.model.rigid_transform("world", "base_link") @ group.fk(MID)
scene.add_object(make_object("wall", [(Box((0.1, 0.1, 0.6)), np.eye(4))], transform(None, tcp[:3, 3])))
"""

CHECK = """
context = PlanningContext(scene, group, PlanningParams())
checker = context.checker()
out = dict(ready=status.available, message=status.message, kernel=checker.uses_kernel)
out.update(home_free=checker.is_valid(HOME), tables=[p for p in read if "/pair_tables/" in p])
print(json.dumps(out))
"""

PLAN = """
params = PlanningParams(planner_id={planner!r}, planning_time=10.0, random_seed=3, planner_settings={{"range": 0.4}})
context = PlanningContext(scene, group, params)
checker = context.checker()
result = context.plan_to_joints(GOAL[None], start=HOME)
out = dict(ready=status.available, kernel=checker.uses_kernel, code=int(result.code), message=result.message)
out.update(planner=result.planner, blocked=not checker.motion_valid(HOME, GOAL, 0.02))
if result:
    dense = densify(result.path, 0.01)
    out["fcl_free"] = all(not checker.contacts(q) for q in dense)  # plain FCL on every checked pair
    out["ends"] = [result.path[0].tolist(), result.path[-1].tolist()]
q = group.chain.random_configurations(150, np.random.default_rng(5))
q = np.concatenate([q, densify(np.stack([HOME, GOAL]), 0.05)])  # random, and through the wall
out["agree"] = checker.valid_states(q).tolist() == [not checker.contacts(x) for x in q]
print(json.dumps(out))
"""


def run(cache_root: Path, body: str, **env) -> tuple[dict, str]:
    """Runs SETUP + body in a subprocess on the cache `cache_root`: its JSON output and its log."""
    script = SETUP.format(src=str(ROOT / "src"), cell=str(CELL)) + textwrap.dedent(body)
    environment = {**os.environ, "MANIPULATION_FRAMEWORK_CACHE": str(cache_root), **env}
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=environment, timeout=600, check=False
    )
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stderr[-4000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr


def damage(path: Path, how: str) -> None:
    """Truncates, empties or garbles a cache entry; "garbage" also rewrites its checksum to match."""
    data = path.read_bytes()
    if how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif how == "empty":
        path.write_bytes(b"")
    else:
        path.write_bytes(np.random.default_rng(0).integers(0, 256, len(data), dtype=np.uint8).tobytes())
        cache.checksum_path(path).write_text(cache.file_checksum(path) + "\n")


def damaged_lines(log: str, path: Path) -> list[str]:
    return [line for line in log.splitlines() if line.startswith("WARNING") and f"damaged cache entry {path} " in line]


def session_cache() -> Path:
    """The tests' cache (conftest.py makes one per run), else the user's: never damaged here."""
    default = Path.home() / ".cache" / "manipulation_framework"
    return Path(os.environ.get("MANIPULATION_FRAMEWORK_CACHE", default))


@pytest.fixture(scope="module")
def warm(tmp_path_factory) -> tuple[Path, list[str]]:
    """A copy of the tests' cache, completed for the UR10 cell first (a cold build happens there, at
    most once, and serves the other tests of the run too), and the pair-table entries the cell reads,
    relative to the copy."""
    out, _ = run(session_cache(), CHECK)
    assert out["ready"] and out["kernel"] and out["home_free"]
    root = tmp_path_factory.mktemp("warm")
    for kind in KINDS:  # temp files and build folders (".*") are left out
        shutil.copytree(session_cache() / kind, root / kind, ignore=shutil.ignore_patterns(".*"))
    return root, [str(Path(p).relative_to(session_cache())) for p in out["tables"]]


def copy_of(warm_root: Path, tmp_path: Path) -> Path:
    root = tmp_path / "cache"
    shutil.copytree(warm_root, root)
    return root


def current_libraries(root: Path, stem: str) -> list[Path]:
    """The cached libraries of `stem` for this source, flags and compiler."""
    module = LIBRARIES[stem]
    key = native.library_key(module.SOURCE, module.FLAGS, module.ABI_VERSION, native.compiler())
    return sorted((root / "native").glob(f"{stem}_{key}_*.so"))


# ---- native libraries ------------------------------------------------------------------------
@pytest.mark.parametrize(
    "damages",
    [
        # truncated and mapped, this was a SIGBUS; both libraries damaged at once, each found
        [("sphere_kernel", "truncated", "checksum mismatch"), ("rrt_connect", "empty", "checksum mismatch (0 bytes)")],
        [("sphere_kernel", "garbage", "dlopen failed")],  # the checksum matches: the load fails
    ],
    ids=["truncated+empty", "garbage"],
)
def test_a_damaged_library_is_rebuilt_under_a_new_name(warm, tmp_path, damages):
    root = copy_of(warm[0], tmp_path)
    damaged = {}
    for stem, how, _ in damages:
        damaged[stem] = current_libraries(root, stem)
        assert damaged[stem], f"the warm cache has {stem}"
        for path in damaged[stem]:
            damage(path, how)
    out, log = run(root, CHECK)
    assert out["ready"] and out["kernel"] and out["home_free"], out["message"]
    fresh = {}
    for stem, _, reason in damages:
        for path in damaged[stem]:
            (line,) = damaged_lines(log, path)
            assert reason in line and "rebuilding" in line
            assert not path.exists()
        (fresh[stem],) = current_libraries(root, stem)
        assert fresh[stem] not in damaged[stem] and f"built {fresh[stem]}" in log
        cache.verify(fresh[stem])
    # later processes load the good ones: nothing damaged, nothing built
    _, again = run(root, CHECK)
    assert "damaged cache entry" not in again and "native: built" not in again
    assert {stem: current_libraries(root, stem) for stem in fresh} == {stem: [path] for stem, path in fresh.items()}


def test_without_a_compiler_planning_runs_on_fcl_alone(tmp_path):
    empty_bin = tmp_path / "bin"
    empty_bin.mkdir()
    out, log = run(
        tmp_path / "cache", PLAN.format(planner="CompiledRRTConnect"), CC="/nonexistent/cc", PATH=str(empty_bin)
    )
    fixes = [line for line in log.splitlines() if "build-essential" in line]
    assert len(fixes) == 1 and fixes[0].startswith("WARNING") and "no C compiler" in fixes[0], log
    assert not out["ready"] and not out["kernel"]
    assert "CompiledRRTConnect needs the compiled engine" in log and "OMPL's RRTConnect" in log
    assert out["blocked"], "the straight move is blocked by the wall"
    assert out["code"] == 1, out["message"]
    assert out["planner"] == "RRTConnect"  # what planned
    assert out["fcl_free"] and out["agree"]
    assert np.allclose(
        out["ends"], [[0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0], [1.5, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]]
    )
    assert not (tmp_path / "cache" / "pair_tables").exists(), "no pair tables without the kernel"
    assert "Traceback" not in log


def test_cache_keys_come_from_the_inputs_and_the_code_that_makes_the_entry(tmp_path):
    from manipulation_framework.collision import pair_tables

    maker, edited = tmp_path / "maker.py", tmp_path / "maker_edited.py"
    maker.write_text("SIZE = 128\n")
    edited.write_text("SIZE = 64\n")
    key = cache.content_key("tables", "geometry", sources=[maker])
    assert key == cache.content_key("tables", "geometry", sources=[maker])
    assert key != cache.content_key("tables", "other geometry", sources=[maker])
    assert key != cache.content_key("acm", "geometry", sources=[maker])
    assert key != cache.content_key("tables", "geometry", sources=[edited])  # no version to bump by hand
    assert all(path.is_file() for path in pair_tables.SOURCES)


def test_a_library_tuned_to_its_processor_is_cached_per_processor(tmp_path, monkeypatch):
    # a cache shared between machines (a home on NFS) must not map code built for another processor
    source = tmp_path / "kernel.c"
    source.write_text("int mf_abi_version(void) { return 1; }\n")
    cc = native.Compiler(("cc",), "cc (Debian 12.2.0-14) 12.2.0")
    portable, tuned = ["-O3"], [*native.HOST_TUNED, "-O3"]
    keys = {}
    for cpu in ("AMD EPYC flags: avx2 avx512f", "Intel Xeon flags: avx2"):
        monkeypatch.setattr(native, "processor_identity", lambda cpu=cpu: cpu)
        keys[cpu] = native.library_key(source, portable, 1, cc), native.library_key(source, tuned, 1, cc)
    (amd_portable, amd_tuned), (intel_portable, intel_tuned) = keys.values()
    assert amd_portable == intel_portable  # portable code: one build serves every machine
    assert amd_tuned != intel_tuned and amd_tuned != amd_portable
    assert sphere_kernel.FLAGS[: len(native.HOST_TUNED)] == native.HOST_TUNED
    assert compiled_planners.FLAGS[: len(native.HOST_TUNED)] == native.HOST_TUNED


PAIR_SOURCE = r"""
#include <stdint.h>
typedef struct { int32_t a; double b; } Pair;
int mf_abi_version(void) { return 7; }
int mf_struct_sizes(int64_t *out, int n) { if (n > 0) out[0] = (int64_t)sizeof(Pair); return 1; }
"""


class _Pair(ctypes.Structure):
    _fields_ = [("a", ctypes.c_int32), ("b", ctypes.c_double)]


class _Short(ctypes.Structure):  # a mirror that forgot a field
    _fields_ = [("a", ctypes.c_int32)]


def test_a_library_whose_abi_differs_from_its_bindings_is_refused_with_why(tmp_path, monkeypatch):
    monkeypatch.setenv("MANIPULATION_FRAMEWORK_CACHE", str(tmp_path / "cache"))
    source = tmp_path / "pair.c"
    source.write_text(PAIR_SOURCE)
    flags = ["-O1", "-fPIC", "-shared"]
    assert native.load(source, flags, 7, (_Pair,)).mf_abi_version() == 7  # the mirror matches: loaded
    # (other flags each time: what a process found for a library is kept for the process)
    with pytest.raises(native.NativeBuildError, match=r"struct Short is 16 bytes in C and 4 in its Python mirror"):
        native.load(source, [*flags, "-DSHORT"], 7, (_Short,))
    with pytest.raises(native.NativeBuildError, match=r"knows 1 structs, the bindings 2"):
        native.load(source, [*flags, "-DTWO"], 7, (_Pair, _Pair))
    with pytest.raises(native.NativeBuildError, match=r"mf_abi_version\(\) is 7, expected 8"):
        native.load(source, [*flags, "-DNEWER"], 8, (_Pair,))
    assert native.define_flags({"B": 2, "A": 1}) == ["-DA=1", "-DB=2"]  # shared constants: a stable key


FILTERS = """
from manipulation_framework.pipeline.cloud import neighbour_distances, voxel_downsample
pts = np.random.default_rng(0).uniform(0, 1, (3000, 3))
out = dict(leaves=len(voxel_downsample(pts, 0.05)), general=len(voxel_downsample(pts, 0.05, compiled=False)))
out["same"] = bool(np.array_equal(neighbour_distances(pts, 8), neighbour_distances(pts, 8, compiled=False)))
print(json.dumps(out))
"""


def test_without_a_compiler_the_point_cloud_filters_run_on_numpy_and_scipy(tmp_path):
    out, log = run(tmp_path / "cache", FILTERS, CC="/nonexistent/cc")
    assert out["same"] and out["leaves"] == out["general"] > 0
    fixes = [line for line in log.splitlines() if "build-essential" in line]
    assert len(fixes) == 1 and "no C compiler" in fixes[0], log
    assert "Traceback" not in log


# ---- pair tables -------------------------------------------------------------------------------
def test_damaged_pair_tables_are_rebuilt_once_and_plans_succeed(warm, tmp_path):
    root = copy_of(warm[0], tmp_path)
    tables = sorted({root / p for p in warm[1]}, key=lambda p: p.stat().st_size)
    near = [p for p in tables if p.stat().st_size > 1000]  # real tables ("not near" entries are tiny)
    truncated = near[0]  # the smallest: its rebuild is the cheapest
    emptied = next(p for p in tables if p != truncated)
    damage(truncated, "truncated")
    damage(emptied, "empty")
    out, log = run(root, PLAN.format(planner="CompiledRRTConnect"))
    assert out["code"] == 1 and out["planner"] == "CompiledRRTConnect" and out["kernel"], out["message"]
    assert out["fcl_free"] and out["agree"]
    for path in (truncated, emptied):
        (line,) = damaged_lines(log, path)
        assert "rebuilding" in line
        cache.verify(path)  # rebuilt, with its checksum
    _, again = run(root, CHECK)
    assert "damaged cache entry" not in again


# ---- the allowed-collision matrix ------------------------------------------------------------
@pytest.fixture(scope="module")
def ur10_body(ur10_cell):
    return RobotBody(ur10_cell.model)


@pytest.mark.parametrize(
    "content, matching_checksum, reason",
    [
        (b"[1, 2]", False, "checksum mismatch"),
        (b"[1, 2]", True, "not a list of pairs of link names"),  # valid JSON of the wrong shape
        (b"{not json", True, "JSONDecodeError"),
        (b"", False, "checksum mismatch (0 bytes)"),
        (None, False, "no checksum"),  # the checksum file is gone
    ],
)
def test_a_damaged_acm_entry_is_rebuilt(
    ur10_cell, ur10_body, tmp_path, monkeypatch, caplog, content, matching_checksum, reason
):
    monkeypatch.setenv("MANIPULATION_FRAMEWORK_CACHE", str(tmp_path))
    fresh = default_allowed(ur10_body, ur10_cell.urdf, samples=50)
    (entry,) = (tmp_path / "acm").glob("*.json")
    if content is None:
        cache.checksum_path(entry).unlink()
    else:
        entry.write_bytes(content)
        if matching_checksum:
            cache.checksum_path(entry).write_text(cache.file_checksum(entry) + "\n")
    with caplog.at_level(logging.WARNING):
        assert default_allowed(ur10_body, ur10_cell.urdf, samples=50) == fresh
    (record,) = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert f"damaged cache entry {entry} " in record.getMessage() and reason in record.getMessage()
    cache.verify(entry)
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        assert default_allowed(ur10_body, ur10_cell.urdf, samples=50) == fresh
    assert not caplog.records, "rebuilt once"


def test_cached_writes_under_a_checksum_and_rebuilds_once(tmp_path, caplog):
    path = tmp_path / "kind" / "entry.bin"
    builds = []

    def build() -> bytes:
        builds.append(1)
        return b"value"

    def load(data: bytes) -> bytes:
        if data != b"value":
            raise ValueError("not the value")
        return data

    assert cache.cached(path, load, build, bytes) == b"value" and len(builds) == 1
    assert cache.read_entry(path) == b"value" and cache.read_entry(tmp_path / "none") is None
    assert cache.cached(path, load, build, bytes) == b"value" and len(builds) == 1  # read, not built
    path.write_bytes(b"other")
    with pytest.raises(cache.DamagedEntryError, match="checksum mismatch"):
        cache.read_entry(path)
    with caplog.at_level(logging.WARNING):
        assert cache.cached(path, load, build, bytes) == b"value" and len(builds) == 2
    assert str(path) in caplog.text and "checksum mismatch" in caplog.text
    assert not [p for p in path.parent.iterdir() if p.name.startswith(".")], "no temp files left"


# ---- FCL alone gives the kernel's answers --------------------------------------------------------
STATES = """
tcp = cell.model.rigid_transform("world", "base_link") @ group.fk(HOME)
cloud = tcp[:3, 3] + np.random.default_rng(0).uniform(-0.05, 0.05, size=(2000, 3))
scene.insert_point_cloud(cloud, origin=tcp[:3, 3] + np.array([0, 0, 1.0]))  # an OctoMap too
checker = PlanningContext(scene, group, PlanningParams()).checker()
q = group.chain.random_configurations(600, np.random.default_rng(7))
free = checker.valid_states(q)
edges = [(x, x + 0.3 * (y - x)) for x, y in zip(q[free][::2], q[free][1::2])][:40]
out = dict(kernel=checker.uses_kernel, free=free.tolist())
out["edges"] = [checker.motion_valid(a, b, 0.01) for a, b in edges]
if checker.uses_kernel:  # each edge free at every 0.0005 rad (FCL alone would take minutes)
    counts = [1 + int(np.ceil(np.abs(b - a).max() / 0.0005)) for a, b in edges]
    dense = np.concatenate([a + np.linspace(0.0, 1.0, n)[:, None] * (b - a) for (a, b), n in zip(edges, counts)])
    valid, ends = checker.valid_states(dense), np.cumsum([0] + counts)
    out["dense_free"] = [bool(valid[i:j].all()) for i, j in zip(ends[:-1], ends[1:])]
print(json.dumps(out))
"""


def test_fcl_alone_answers_as_the_kernel_does(warm, tmp_path):
    with_kernel, _ = run(session_cache(), STATES)  # as any test uses the tests' cache: nothing is damaged
    alone, _ = run(tmp_path / "cache", STATES, CC="/nonexistent/cc")
    assert with_kernel["kernel"] and not alone["kernel"]
    assert alone["free"] == with_kernel["free"] and 0.2 < np.mean(alone["free"]) < 0.95
    # both certify edges, FCL alone with exact distances, the kernel with its bounds: the kernel's
    # proof may need more room near contact, and neither accepts an edge that is not free
    edges, fcl_edges, dense = (np.array(x) for x in (with_kernel["edges"], alone["edges"], with_kernel["dense_free"]))
    assert 0.1 < np.mean(edges) < 0.9 and np.mean(edges == fcl_edges) >= 0.9
    assert dense[edges | fcl_edges].all()


def test_array_at_views_c_memory_without_making_ctypes_types():
    # ctypes keeps every array and pointer type it makes for the life of the process: one per
    # shape seen made a long-running server grow
    import gc

    buffer = (ctypes.c_double * 24)(*range(24))
    native.array_at(ctypes.addressof(buffer), (2, 3, 4), np.float64)  # warm numpy's paths
    gc.collect()
    before = sum(isinstance(o, type) for o in gc.get_objects())
    views = [native.array_at(ctypes.addressof(buffer), (n, 24 // n), np.float64) for n in (1, 2, 3, 4, 6, 8, 12)]
    gc.collect()
    assert sum(isinstance(o, type) for o in gc.get_objects()) == before
    assert views[2].shape == (3, 8) and views[2][1, 0] == 8.0
    buffer[9] = -1.0  # a view, not a copy
    assert views[2][1, 1] == -1.0


def _wait_policy(**env) -> str:
    """OMP_WAIT_POLICY in a process after the kernel library loaded (environment `env` added)."""
    code = (
        f"import os, sys; sys.path.insert(0, {str(ROOT / 'src')!r})\n"
        "from manipulation_framework.collision import sphere_kernel\n"
        "assert sphere_kernel.status().available\n"
        "print(os.environ.get('OMP_WAIT_POLICY'))\n"
    )
    environment = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    environment.update(MANIPULATION_FRAMEWORK_CACHE=str(session_cache()), **env)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=environment, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout.strip()


def test_openmp_workers_sleep_unless_the_user_says_otherwise():
    # libgomp reads the policy when the first OpenMP library loads: the kernel's is the first
    assert _wait_policy() == "PASSIVE"
    assert _wait_policy(OMP_WAIT_POLICY="ACTIVE") == "ACTIVE"


def test_array_entries_read_back_as_written_and_refuse_what_is_not_one():
    arrays = {
        "scalar": np.asarray(7),
        "strided": np.arange(12.0).reshape(3, 4)[:, ::-2],
        "empty": np.zeros((0, 3, 3)),
        "ints": np.array([1, -2, 3], dtype=np.int32),
    }
    back = cache.byte_arrays(cache.array_bytes(arrays))
    assert list(back) == list(arrays)
    for name, value in arrays.items():
        assert back[name].shape == value.shape and back[name].dtype == value.dtype, name
        np.testing.assert_array_equal(back[name], value)
        assert not back[name].flags.writeable  # views of the bytes read
    data = cache.array_bytes(arrays)
    with pytest.raises(cache.DamagedEntryError, match="runs past"):
        cache.byte_arrays(data[: len(data) - 64])
    with pytest.raises(cache.DamagedEntryError, match="not an array entry"):
        cache.byte_arrays(b"PK\x03\x04" + data[4:])
    with pytest.raises(TypeError, match="Python objects"):
        cache.array_bytes({"objects": np.array([object()])})
