"""The forked row map: the same answer as in process, computed elsewhere when it pays."""

import os
import time

import numpy as np

from manipulation_framework.model.forked import MIN_ROWS, free_cores, map_rows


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
