"""Every module outside ros/ imports with rospy and the message packages unavailable."""

import pkgutil
import subprocess
import sys

from conftest import ROOT

import manipulation_framework

CORE = sorted(
    m.name
    for m in pkgutil.walk_packages(manipulation_framework.__path__, "manipulation_framework.")
    if ".ros" not in m.name and not m.name.endswith((".msg", ".srv")) and "._" not in m.name
)


def test_core_modules_import_without_ros():
    assert len(CORE) >= 10
    blocked = ["rospy", "roslib", "genpy", "actionlib", "geometry_msgs", "sensor_msgs", "std_msgs", "tf2_ros"]
    code = (
        "import sys\n"
        f"for name in {blocked!r}: sys.modules[name] = None\n"
        f"sys.path.insert(0, {str(ROOT / 'src')!r})\n"
        "import importlib\n"
        f"for module in {CORE!r}: importlib.import_module(module)\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
