#!/usr/bin/env python3
"""rostest: RViz as planning_server.launch starts it (rviz:=true), headless under Xvfb, screenshot checked."""

import os
import select
import shlex
import signal
import subprocess
import tempfile
import time
import unittest
from pathlib import Path

import rosgraph
import rospy
import rostest
from PIL import Image, ImageGrab
from sensor_msgs.msg import JointState

from manipulation_framework.robot.config import load_robot

ROOT = Path(__file__).resolve().parents[2]
CELL = ROOT / "config" / "cells" / "ur10" / "cell.yaml"
OUT = ROOT / ".cache" / "rviz"
GROUP = "manipulator"
HOME = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
FINGER = ("gripper_finger_joint", 0.03)
MARKERS = "/planning_server/markers"
#: the config's Window Geometry (config/planning_server.rviz)
WINDOW = (1200, 800)


def start_xvfb(log) -> tuple[subprocess.Popen, str, int]:
    """Xvfb on a display number it picks itself (free, no race with other X servers).

    Returns the process, ':N' and the pipe it reported N on (closed only after Xvfb stops:
    Xvfb treats a closed pipe as fatal).
    """
    read, write = os.pipe()
    xvfb = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    os.close(write)
    text, deadline = b"", time.monotonic() + 20.0
    while not text.endswith(b"\n") and time.monotonic() < deadline:
        ready, _, _ = select.select([read], [], [], max(0.0, deadline - time.monotonic()))
        chunk = os.read(read, 32) if ready else b""
        if not chunk:
            break
        text += chunk
    if not text.strip().isdigit():
        _stop(xvfb, signal.SIGTERM)
        os.close(read)
        raise RuntimeError(f"Xvfb did not report a display within 20 s (got {text!r})")
    return xvfb, f":{text.decode().strip()}", read


def rviz_command() -> list[str]:
    """The command line roslaunch runs for the launch file's rviz node with rviz:=true."""
    out = subprocess.check_output(
        ["roslaunch", "--args", "rviz", "manipulation_framework", "planning_server.launch", "rviz:=true"], text=True
    )
    return shlex.split(out.strip().splitlines()[-1])


def subscribers(topic: str) -> list[str]:
    """Nodes subscribed to `topic` on the master."""
    _, subs, _ = rosgraph.Master("/rviz_headless_test").getSystemState()
    return next((nodes for name, nodes in subs if name == topic), [])


def distinct_colours(image: Image.Image) -> int:
    """How many different RGB values `image` has."""
    return len(image.convert("RGB").getcolors(1 << 24) or [])


class RvizHeadlessTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("rviz_headless_test")
        rospy.wait_for_service("/planning_server/plan", timeout=120.0)
        robot = load_robot(CELL)
        names = [*robot.group(GROUP).joint_names, FINGER[0]]
        cls.states = rospy.Publisher("/joint_states", JointState, queue_size=1)

        def publish(_event):
            msg = JointState(name=names, position=[*HOME, FINGER[1]])
            msg.header.stamp = rospy.Time.now()
            cls.states.publish(msg)

        cls.timer = rospy.Timer(rospy.Duration(0.1), publish)
        OUT.mkdir(parents=True, exist_ok=True)

    @classmethod
    def tearDownClass(cls):
        cls.timer.shutdown()

    def test_rviz_renders_the_cell_and_exits_cleanly(self):
        command = rviz_command()
        self.assertTrue(os.access(command[0], os.X_OK), command)
        self.assertIn(str(Path("config") / "planning_server.rviz"), " ".join(command))
        with open(OUT / "xvfb.log", "w") as xlog, open(OUT / "rviz.log", "w") as rlog:
            xvfb, display, pipe = start_xvfb(xlog)
            self.addCleanup(os.close, pipe)
            self.addCleanup(_stop, xvfb, signal.SIGTERM)
            runtime = tempfile.mkdtemp(prefix="rviz-runtime-")
            env = dict(os.environ, DISPLAY=display, LIBGL_ALWAYS_SOFTWARE="1", XDG_RUNTIME_DIR=runtime)
            rviz = subprocess.Popen(command, env=env, stdout=rlog, stderr=subprocess.STDOUT)
            self.addCleanup(_stop, rviz, signal.SIGKILL)

            # up: subscribed to the server's markers (the config's MarkerArray display) and drawn
            deadline = time.monotonic() + 60.0
            shot = None
            while time.monotonic() < deadline and rviz.poll() is None:
                if "/rviz" in subscribers(MARKERS):
                    shot = ImageGrab.grab(xdisplay=display)
                    if distinct_colours(shot) > 256:
                        break
                time.sleep(0.5)
            self.assertIsNone(rviz.poll(), f"RViz exited early, see {OUT / 'rviz.log'}")
            self.assertIsNotNone(shot, "RViz never subscribed to " + MARKERS)
            self.assertIn("/rviz", subscribers("/tf"))
            time.sleep(3.0)  # meshes loaded, a few frames rendered
            shot = ImageGrab.grab(xdisplay=display)
            shot.save(OUT / "planning_server.png")

            # the window is there with the config's geometry (the root window around it is black)
            left, top, right, bottom = shot.getbbox()
            self.assertGreaterEqual(right - left, WINDOW[0] - 50)
            self.assertGreaterEqual(bottom - top, WINDOW[1] - 50)
            self.assertGreater(distinct_colours(shot), 500)
            # the 3D view (right of the Displays panel) is not blank
            view = shot.crop((left + (right - left) // 3, top + 80, right - 20, bottom - 60))
            self.assertGreater(distinct_colours(view), 100)

            # shut down as roslaunch does (SIGINT): RViz must exit by itself, with status 0
            rviz.send_signal(signal.SIGINT)
            try:
                code = rviz.wait(timeout=20.0)
            except subprocess.TimeoutExpired:
                self.fail("RViz did not exit within 20 s of SIGINT")
            self.assertEqual(code, 0)
        log = (OUT / "rviz.log").read_text()
        self.assertNotIn("Could not load resource", log)  # every mesh of robot_description loaded


def _stop(process: subprocess.Popen, sig: int) -> None:
    """Stops `process` (the one this test started) if it still runs."""
    if process.poll() is None:
        process.send_signal(sig)
        try:
            process.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


if __name__ == "__main__":
    rostest.rosrun("manipulation_framework", "rviz_headless", RvizHeadlessTest)
