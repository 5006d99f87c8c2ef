"""The bindings of the compiled sphere-tree pre-check (sphere_kernel.c): its shared constants, the
ctypes twins of its structs, and the library, built once per machine and cached.

The C source ships with the package; it is compiled with the system C compiler into the user's
cache and loaded with ctypes, checked by its checksum and ABI version (`runtime/native.py`).
Without a compiler (or when the build fails) `library()` raises NativeBuildError and `status()`
says why; the collision checker then answers with FCL alone. What the kernel reads and asks is in
`kernel_model.py`.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
from enum import IntEnum
from pathlib import Path

from ..runtime import native
from .occupancy_grid import LEVELS as GRID_LEVELS
from .pair_tables import LEVELS as TABLE_LEVELS
from .pair_tables import SUB as TABLE_SUB

log = logging.getLogger(__name__)
SOURCE = Path(__file__).with_name("sphere_kernel.c")
#: the interface version of sphere_kernel.c these bindings are written for (its mf_abi_version())
ABI_VERSION = 9


class PartKind(IntEnum):
    """What an obstacle part is to the kernel (MF_PART_<NAME> in sphere_kernel.c)."""

    BOX = 0
    CYLINDER = 1
    SPHERE = 2
    TREE = 3  # a static sphere tree (a mesh)
    GRID = 4  # the OctoMap's occupancy grid


# the constants shared with the C side, defined here only: the pair tables' layout
# (pair_tables.py) and the part kinds
FLAGS = [*native.HOST_TUNED, "-O3", "-fPIC", "-shared", "-fno-math-errno", "-fopenmp"] + native.define_flags(
    {
        "TABLE_SUB": TABLE_SUB,
        "TABLE_LEVELS": TABLE_LEVELS,
        "MF_GRID_LEVELS": GRID_LEVELS,
        **{f"MF_PART_{k.name}": k.value for k in PartKind},
    }
)
_P = ctypes.c_void_p
#: triangle pairs the kernel tests per pair of touching mesh trees before leaving it to FCL
TRI_BUDGET = 0


class ModelStruct(ctypes.Structure):
    """sphere_kernel.c's Model."""

    _fields_ = [
        ("dof", ctypes.c_int32),
        ("root", _P),
        ("pre", _P),
        ("axis", _P),
        ("prismatic", _P),
        ("parent", _P),
        ("node_c", _P),
        ("node_r", _P),
        ("node_l", _P),
        ("node_rt", _P),
        ("body_probe_start", _P),
        ("body_probe_count", _P),
        ("probe", _P),
        ("node_tri_start", _P),
        ("node_tri_count", _P),
        ("tri", _P),
        ("n_bodies", ctypes.c_int32),
        ("body_joint", _P),
        ("body_root", _P),
        ("body_capsule", _P),
        ("n_groups", ctypes.c_int32),
        ("body_group", _P),
        ("group_joint", _P),
        ("group_sphere", _P),
        ("group_capsule", _P),
        ("n_obstacles", ctypes.c_int32),
        ("check", _P),
        ("n_parts", ctypes.c_int32),
        ("part_kind", _P),
        ("part_owner", _P),
        ("part_pose", _P),
        ("part_size", _P),
        ("part_root", _P),
        ("part_bound", _P),
        ("n_pairs", ctypes.c_int32),
        ("pair_a", _P),
        ("pair_b", _P),
        ("grid_origin", _P),
        ("grid_shape", _P),
        ("grid_cell", _P),
        ("grid_margin", _P),
        ("grid_levels", _P),
        ("grid_level_shape", _P),
        ("grid_occ", _P),
        ("table_count", _P),
        ("table_joints", _P),
        ("table_lower", _P),
        ("table_levers", _P),
        ("table_step", _P),
        ("table_size", _P),
        ("table_distance", _P),
        ("table_child", _P),
        ("table_witness", _P),
        ("table_tri_a", _P),
        ("table_tri_b", _P),
        ("pair_table", _P),
        ("bo_table", _P),
        ("tri_budget", ctypes.c_int32),
        ("body_levers", _P),
        ("pair_levers", _P),
        ("pair_residual_start", _P),
        ("pair_residual_count", _P),
        ("pair_residual_in_b", _P),
        ("pair_residual_reach", _P),
        ("residual_node", _P),
    ]


#: the contact callback of compiled edge checks: (frames, states, rows, row count) -> 1 / 0 / -1 error
CONTACT_FN = ctypes.CFUNCTYPE(ctypes.c_int, _P, ctypes.c_int, _P, ctypes.c_int)


class MarginsStruct(ctypes.Structure):
    """sphere_kernel.c's Margins."""

    _fields_ = [("body", _P), ("pair", _P), ("step", _P)]


#: the ctypes mirrors of sphere_kernel.c's structs, in the order of its mf_struct_sizes()
STRUCTS = (ModelStruct, MarginsStruct)
_LIB: ctypes.CDLL | None = None


def library() -> ctypes.CDLL:
    """The loaded kernel (built on the first call of the process if the cache has none);
    NativeBuildError when this machine cannot have it."""
    global _LIB
    if _LIB is None:
        lib = native.load(SOURCE, FLAGS, ABI_VERSION, STRUCTS)
        lib.mf_check.restype = None
        lib.mf_check.argtypes = [ctypes.POINTER(ModelStruct), ctypes.c_int, _P, ctypes.POINTER(MarginsStruct)]
        lib.mf_check.argtypes += [_P, _P, _P, _P, ctypes.c_int]
        lib.mf_edge_check_new.restype = _P
        lib.mf_edge_check_new.argtypes = [ctypes.POINTER(ModelStruct), ctypes.c_double, ctypes.c_int, ctypes.c_int]
        lib.mf_edge_check_new.argtypes += [CONTACT_FN, ctypes.c_int]
        lib.mf_motion_free.restype = ctypes.c_int
        lib.mf_motion_free.argtypes = [_P, _P, _P]
        lib.mf_motion_screen.restype = ctypes.c_int
        lib.mf_motion_screen.argtypes = [_P, _P, _P]
        lib.mf_motion_triage.restype = ctypes.c_int
        lib.mf_motion_triage.argtypes = [_P, _P, _P]
        lib.mf_state_margins.restype = None
        lib.mf_state_margins.argtypes = [ctypes.POINTER(ModelStruct), _P, _P, _P, _P]
        lib.mf_path_free.restype = ctypes.c_int
        lib.mf_path_free.argtypes = [_P, _P, ctypes.c_int]
        lib.mf_edge_check_free.restype = None
        lib.mf_edge_check_free.argtypes = [_P]
        lib.mf_edge_check_stop.restype = None
        lib.mf_edge_check_stop.argtypes = [_P, _P]
        lib.mf_witness.restype = ctypes.c_int64
        lib.mf_witness.argtypes = [ctypes.POINTER(ModelStruct), _P, ctypes.c_int, ctypes.c_int, ctypes.c_int]
        _LIB = lib
    return _LIB


def status() -> native.NativeStatus:
    """Whether the kernel is available (built or loaded now if not tried yet), and which file or why not."""
    with contextlib.suppress(native.NativeBuildError):  # reported by the status below
        library()
    return native.status(SOURCE, FLAGS, ABI_VERSION, STRUCTS)
