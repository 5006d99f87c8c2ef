"""A row-wise map over numpy arrays in forked worker processes, for long pure-CPU builds.

Python-level loops over FCL calls (pair tables) hold the GIL, so threads do not help them;
forked children inherit the caller's objects without pickling. A child must not enter OpenMP
(GNU libgomp does not survive a fork of a process whose pool has run): callers give it FCL and
numpy work only.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
from collections.abc import Callable

import numpy as np

log = logging.getLogger(__name__)

#: rows below which the work stays in this process (a fork and its pipes cost ~10-50 ms)
MIN_ROWS = 2000
#: chunks per worker: a few, so that an uneven chunk does not leave a core idle
CHUNKS_PER_WORKER = 4

_TASK: Callable[[np.ndarray], np.ndarray] | None = None  # the function the forked children run


def free_cores() -> int:
    """How many cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _leave_signals_to_the_parent() -> None:
    """A worker's signal handling: the default SIGTERM (the pool ends its workers with it) and no
    SIGINT (Ctrl-C reaches the whole group; the parent ends the pool). The handlers inherited from
    the parent are not the worker's: a ROS node's run in a worker would shut the node down from
    there, unregistering the parent's topics and services at the master."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run(rows: np.ndarray) -> np.ndarray:
    assert _TASK is not None
    return _TASK(rows)


def map_rows(function: Callable[[np.ndarray], np.ndarray], rows: np.ndarray) -> np.ndarray:
    """function(rows), computed chunk by chunk in forked processes, one per free core, when there
    are enough rows and cores (else here); the chunks' results concatenated in order."""
    global _TASK
    workers = min(free_cores(), max(1, len(rows) // (MIN_ROWS // 2)))
    if workers < 2 or len(rows) < MIN_ROWS or multiprocessing.current_process().daemon:
        return function(rows)
    chunks = np.array_split(rows, workers * CHUNKS_PER_WORKER)
    _TASK = function
    try:
        with multiprocessing.get_context("fork").Pool(workers, initializer=_leave_signals_to_the_parent) as pool:
            results = pool.map(_run, chunks, chunksize=1)
    except OSError as exc:  # no fork here (limits, seccomp): the same work in this process
        log.warning("cannot fork workers (%s): computing here", exc)
        return function(rows)
    finally:
        _TASK = None
    return np.concatenate(results)
