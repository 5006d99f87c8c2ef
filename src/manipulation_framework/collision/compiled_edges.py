"""The compiled whole-edge check (sphere_kernel.c's mf_edge and its drivers) behind Python: one
C context per check, called from Python or handed to compiled planners."""

from __future__ import annotations

import ctypes
from collections.abc import Callable

import numpy as np

from ..runtime import native
from .kernel_model import KernelModel
from .sphere_kernel import CONTACT_FN, library

_P = ctypes.c_void_p


class _EdgeCheckHead(ctypes.Structure):
    """The C EdgeCheck up to its statistics (the layout of sphere_kernel.c)."""

    _fields_ = [
        ("m", _P),
        ("resolution", ctypes.c_double),
        ("refine", ctypes.c_int32),
        ("split_from", ctypes.c_int32),
        ("parallel", ctypes.c_int32),
        ("ints", ctypes.c_int32 * 3),
        ("contact", _P),
        ("buffers", _P * 6),
        ("edges", ctypes.c_int64),
        ("states", ctypes.c_int64),
        ("contact_calls", ctypes.c_int64),
        ("uncertified", ctypes.c_int64),
    ]


class CompiledEdges:
    """The compiled whole-edge check: mf_edge's samples and refinement rounds over a kernel model.

    Called from Python (`check(a, b)`), or from C: compiled planners get `function` and `pointer`
    and call `function(pointer, a, b)`: 1 when the edge is free, 0 when not, -1 on an error.
    Suspects go back to `contact(frames, rows)` in Python under the GIL. Not to be shared between
    threads; `close()` frees it.
    """

    def __init__(
        self,
        kernel: KernelModel,
        resolution: float,
        refine: int,
        split_from: int,
        contact: Callable[[np.ndarray, np.ndarray], bool],
        parallel: bool,
    ) -> None:
        dof = len(kernel.prismatic)
        self.errors: list[BaseException] = []
        lib = library()
        self.pointer, self._free = None, lib.mf_edge_check_free  # kept: close() may run at interpreter exit

        def decide(frames: int, n_states: int, rows: int, n_rows: int) -> int:
            try:
                f = native.array_at(frames, (n_states, dof, 3, 4), np.float64)
                r = native.array_at(rows, (n_rows, 4), np.int32)
                return int(bool(contact(f, r)))
            except Exception as exc:  # an exception cannot cross C: the edge fails and the caller re-raises
                self.errors.append(exc)
                return -1

        self._kernel, self._callback = kernel, CONTACT_FN(decide)  # both must outlive the C context
        model = kernel.struct()
        self.pointer = lib.mf_edge_check_new(
            ctypes.byref(model), resolution, refine, split_from, self._callback, int(parallel)
        )
        if not self.pointer:
            raise MemoryError("no memory for a compiled edge check")
        self.function = ctypes.cast(lib.mf_motion_free, ctypes.c_void_p).value
        self.screen = ctypes.cast(lib.mf_motion_screen, ctypes.c_void_p).value
        self._ends = np.empty((2, dof))  # the edge's ends go here: their addresses are known
        self._call = (lib.mf_motion_free, self.pointer, self._ends[0].ctypes.data, self._ends[1].ctypes.data)

    def __call__(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Is the straight joint-space edge a -> b free?"""
        self._ends[0], self._ends[1] = a, b
        motion_free, *args = self._call
        return self._answer(motion_free(*args))

    def screened(self, a: np.ndarray, b: np.ndarray) -> int:
        """The lazy planners' screen of the edge a -> b (`screen`): 0 blocked, 1 free at its end
        and every eighth sample, 2 certified free (too short to split)."""
        return self._look(library().mf_motion_screen, a, b)

    def triaged(self, a: np.ndarray, b: np.ndarray) -> int:
        """The screen, going on to the whole check when a screened sample is near contact: 0
        blocked, 1 free at the screen's samples with none near, 2 certified free."""
        return self._look(library().mf_motion_triage, a, b)

    def _look(self, function, a: np.ndarray, b: np.ndarray) -> int:
        self._ends[0], self._ends[1] = a, b
        _, *args = self._call
        answer = function(*args)
        self._answer(answer)  # raises on an error
        return int(answer)

    def give_up_on(self, stop: np.ndarray | None) -> None:
        """Gives up an edge in progress (answering blocked) once the int32 flag `stop` is raised
        (None: never); the flag must outlive its use here."""
        if not self.pointer:
            raise ValueError("the edge check is closed")
        self._stop = stop
        library().mf_edge_check_stop(self.pointer, None if stop is None else stop.ctypes.data)

    def path(self, states: np.ndarray) -> bool:
        """Is every straight edge between consecutive states (M, dof) free? One call into C."""
        if not self.pointer:
            raise ValueError("the edge check is closed")
        states = np.ascontiguousarray(states, dtype=np.float64)
        return self._answer(library().mf_path_free(self.pointer, states.ctypes.data, len(states)))

    def _answer(self, free: int) -> bool:
        if free < 0:
            if self.errors:
                raise self.errors.pop()
            raise MemoryError("no memory for the edge check's buffers")
        return bool(free)

    def stats(self) -> dict[str, int]:
        """Edges and states checked so far, how often suspects went to FCL, and how many edges
        failed only for want of a certificate."""
        if not self.pointer:
            raise ValueError("the edge check is closed")
        head = _EdgeCheckHead.from_address(self.pointer)
        names = ("edges", "states", "contact_calls", "uncertified")
        return {name: getattr(head, name) for name in names}

    def close(self) -> None:
        """Frees the C context (idempotent)."""
        if self.pointer:
            self._free(self.pointer)
            self.pointer = None

    def __del__(self) -> None:
        self.close()
