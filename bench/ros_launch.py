"""For benches that run against ROS nodes: a master and a launch file of their own, and figures.

Imported before the package (it does not put src/ first on the path, unlike mbm_common.py): the
catkin devel space must be found first, as it carries the messages.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def summary(values: list[float]) -> dict[str, float]:
    """Median, mean and p95 of a sample."""
    arr = np.asarray(values, dtype=float)
    return {"median": float(np.median(arr)), "mean": float(arr.mean()), "p95": float(np.percentile(arr, 95))}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def launched(launch_file: str, log_name: str, args: Sequence[str] = ()) -> Iterator[None]:
    """`roslaunch manipulation_framework <launch_file> [args]` on a new master (its output in .cache/<log_name>)."""
    os.environ["ROS_MASTER_URI"] = f"http://127.0.0.1:{_free_port()}"
    (ROOT / ".cache").mkdir(exist_ok=True)
    with open(ROOT / ".cache" / log_name, "w") as log:
        launch = subprocess.Popen(
            ["roslaunch", "manipulation_framework", launch_file, *args],
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        try:
            yield
        finally:
            os.killpg(launch.pid, signal.SIGINT)
            try:
                launch.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(launch.pid, signal.SIGKILL)
