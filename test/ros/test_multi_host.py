#!/usr/bin/env python3
"""rostest: no shared filesystem (issue 36). A ROS master, the move_group node (move_group.launch with
the UR3 MoveIt config package and the simulated cell) and the MoveIt client each run as on a host of
their own: bound to their own loopback address (ROS_IP 127.0.0.2, 127.0.0.3, 127.0.0.4), each with its
own HOME and working directory. The client's directory holds none of the package's files and its Python
path none of our modules (only the message packages); the robot comes from the parameter server, the
client's mesh arrives inline. The client runs in full: every MoveIt interface, across the hosts.

The rostest's own master is not used: this test starts its own, on a free port of 127.0.0.2."""

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

import rospkg
import rostest

HERE = Path(__file__).resolve().parent
MASTER, NODE, CLIENT = "127.0.0.2", "127.0.0.3", "127.0.0.4"
MESSAGES = ("moveit_msgs", "octomap_msgs", "object_recognition_msgs")


def free_port(address: str) -> int:
    with socket.socket() as s:
        s.bind((address, 0))
        return s.getsockname()[1]


def message_path(into: Path) -> Path:
    """A folder holding only the message packages' Python modules (linked from where they were built)."""
    into.mkdir(parents=True)
    for name in MESSAGES:
        module = __import__(name)
        source = Path(next(iter(module.__path__)))
        (into / name).symlink_to(source, target_is_directory=True)
    return into


class MultiHost(unittest.TestCase):
    def setUp(self):
        self.root = Path(tempfile.mkdtemp(prefix="mf_multi_host_"))
        self.processes = []
        self.port = free_port(MASTER)
        self.master_uri = f"http://{MASTER}:{self.port}"

    def tearDown(self):
        for process in reversed(self.processes):
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGINT)
        for process in reversed(self.processes):
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
        shutil.rmtree(self.root, ignore_errors=True)

    def host(self, name: str, address: str, keep_path: bool = True) -> tuple[dict, Path]:
        """The environment and working directory of one host: its own address, HOME and folder."""
        home = self.root / name
        home.mkdir()
        env = {k: v for k, v in os.environ.items() if not k.startswith("ROS_") or k in ("ROS_DISTRO", "ROS_VERSION")}
        if keep_path:
            env["ROS_PACKAGE_PATH"] = os.environ.get("ROS_PACKAGE_PATH", "")
        env.update(HOME=str(home), ROS_IP=address, ROS_MASTER_URI=self.master_uri, ROS_HOME=str(home / ".ros"))
        return env, home

    def start(self, args, env, cwd, log: str) -> subprocess.Popen:
        out = open(self.root / f"{log}.log", "w")
        process = subprocess.Popen(args, env=env, cwd=cwd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
        self.processes.append(process)
        return process

    def log(self, name: str) -> str:
        path = self.root / f"{name}.log"
        return path.read_text()[-6000:] if path.exists() else ""

    def test_the_client_on_another_host_uses_every_interface(self):
        env, home = self.host("master_host", MASTER)
        self.start(["roscore", "-p", str(self.port)], env, home, "master")
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            with socket.socket() as s:
                if s.connect_ex((MASTER, self.port)) == 0:
                    break
            time.sleep(0.2)
        env, home = self.host("node_host", NODE)
        # the node's host keeps its caches where this machine keeps them (built once, not per test)
        env["MANIPULATION_FRAMEWORK_CACHE"] = os.environ.get(
            "MANIPULATION_FRAMEWORK_CACHE", str(Path.home() / ".cache" / "manipulation_framework")
        )
        args = [
            "roslaunch",
            "manipulation_framework",
            "move_group.launch",
            "moveit_config:=ur3_moveit_config",
            "acm_samples:=300",
        ]
        node = self.start(args, env, home, "node")
        env, home = self.host("client_host", CLIENT, keep_path=False)
        python = message_path(home / "python")
        env["PYTHONPATH"] = str(python)
        probe = subprocess.run(
            [sys.executable, "-c", "import manipulation_framework"], env=env, cwd=home, capture_output=True, text=True
        )
        self.assertNotEqual(probe.returncode, 0, "the client's Python path holds our package")
        package = Path(rospkg.RosPack().get_path("manipulation_framework"))
        self.assertFalse(any(home.rglob("*.yaml")) or any(home.rglob("*.urdf")), "the client's folder has our files")
        client = [
            sys.executable,
            str(HERE / "test_moveit_client.py"),
            "--text",
            "__name:=moveit_client",
            "_full:=true",
            "_tcp:=tool0",
        ]
        self.assertFalse(str(HERE).startswith(str(home)))
        started = time.monotonic()
        result = subprocess.run(client, env=env, cwd=home, capture_output=True, text=True, timeout=900)
        output = result.stdout + result.stderr
        self.assertIsNone(node.poll(), f"the node ended:\n{self.log('node')}")
        self.assertEqual(result.returncode, 0, f"the client failed:\n{output[-8000:]}\nnode:\n{self.log('node')}")
        self.assertIn("OK", output)
        print(f"multi-host client: {time.monotonic() - started:.1f} s; package at {package}", file=sys.stderr)


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "multi_host", MultiHost)
