"""The forked row map: the same answer as in process, computed elsewhere when it pays."""

import os
import signal
import time

import numpy as np

from manipulation_framework.runtime.forked import MIN_ROWS, free_cores, map_rows


def _with_pid(rows: np.ndarray) -> np.ndarray:
    time.sleep(0.05)  # long enough that one worker cannot take every chunk before the other starts
    return np.column_stack([rows.sum(axis=1), np.full(len(rows), os.getpid())])


def test_large_inputs_are_split_over_workers_and_come_back_in_order():
    rows = np.random.default_rng(3).uniform(size=(3 * MIN_ROWS, 4))
    out = map_rows(_with_pid, rows)
    assert np.array_equal(out[:, 0], rows.sum(axis=1))  # in order, nothing lost
    pids = set(out[:, 1].astype(int))
    if free_cores() > 1:
        assert os.getpid() not in pids and len(pids) >= 2
    else:
        assert pids == {os.getpid()}


def test_small_inputs_stay_in_this_process():
    rows = np.ones((MIN_ROWS - 1, 2))
    out = map_rows(_with_pid, rows)
    assert set(out[:, 1].astype(int)) == {os.getpid()} and np.all(out[:, 0] == 2)


def _signals_left_to_the_parent(rows: np.ndarray) -> np.ndarray:
    """_with_pid, with 1 in the first column where the worker runs its own signal handling."""
    own = signal.getsignal(signal.SIGTERM) is signal.SIG_DFL and signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    out = _with_pid(rows)
    out[:, 0] = float(own)
    return out


def test_workers_do_not_run_the_parents_signal_handlers():
    """A ROS node's SIGTERM handler shuts the node down: run in a worker that the pool ends with
    SIGTERM (a busy machine's workers are still alive then), it unregistered the parent node's
    topics and services at the master (`make demo` on cold caches lost its action servers)."""

    def node_handler(signum, frame):  # stands for rospy's
        raise AssertionError("the parent's handler ran")

    previous = signal.signal(signal.SIGTERM, node_handler)
    try:
        out = map_rows(_signals_left_to_the_parent, np.ones((3 * MIN_ROWS, 2)))
    finally:
        signal.signal(signal.SIGTERM, previous)
    if free_cores() > 1:
        assert os.getpid() not in set(out[:, 1].astype(int))  # the work did run in workers
        assert np.all(out[:, 0] == 1.0), "a worker kept the parent's signal handlers"
