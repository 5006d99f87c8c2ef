"""TOPP-RA's reachability passes for joint velocity and acceleration limits, compiled from
reachability.c (its docstring says what it solves); where the library cannot be built,
`path_velocities` raises NativeBuildError and the caller times with toppra's own passes instead."""

from __future__ import annotations

import contextlib
import ctypes
import logging
from pathlib import Path

import numpy as np

from ..runtime import native
from ..runtime.native import NativeStatus

log = logging.getLogger(__name__)
SOURCE = Path(__file__).with_name("reachability.c")
FLAGS = ["-O3", "-fPIC", "-shared", "-fno-math-errno"]
#: the interface version of reachability.c these bindings are written for (its mf_abi_version())
ABI_VERSION = 1
_P = ctypes.c_void_p
_LIB: ctypes.CDLL | None = None


def _library() -> ctypes.CDLL:
    global _LIB
    if _LIB is None:
        lib = native.load(SOURCE, FLAGS, ABI_VERSION)
        lib.mf_path_velocities.restype = ctypes.c_int
        lib.mf_path_velocities.argtypes = [ctypes.c_int, ctypes.c_int, _P, _P, _P, _P, _P, _P]
        _LIB = lib
    return _LIB


def status() -> NativeStatus:
    """Whether the compiled passes are available here, in one line; never raises."""
    with contextlib.suppress(native.NativeBuildError):  # reported by the status below
        _library()
    return native.status(SOURCE, FLAGS, ABI_VERSION, ())


def path_velocities(
    grid: np.ndarray, first: np.ndarray, second: np.ndarray, vmax: np.ndarray, amax: np.ndarray
) -> np.ndarray | None:
    """The time-optimal path velocities s' (G,) at `grid` (G,) from rest to rest, given the path's
    first and second derivatives there (G, dof) and the joint limits (dof,); None when no motion
    within the limits follows the path (a controllable set is empty). NativeBuildError without the
    compiled library."""
    lib = _library()
    qd = np.ascontiguousarray(first, dtype=np.float64)
    qdd = np.ascontiguousarray(second, dtype=np.float64)
    d = np.ascontiguousarray(np.diff(grid), dtype=np.float64)
    v = np.ascontiguousarray(vmax, dtype=np.float64)
    a = np.ascontiguousarray(amax, dtype=np.float64)
    sd = np.zeros(len(grid))
    code = lib.mf_path_velocities(
        len(grid) - 1,
        qd.shape[1],
        qd.ctypes.data,
        qdd.ctypes.data,
        d.ctypes.data,
        v.ctypes.data,
        a.ctypes.data,
        sd.ctypes.data,
    )
    if code < 0:
        raise MemoryError("reachability passes: no memory, or more than 60 joints")
    return None if code > 0 else sd
