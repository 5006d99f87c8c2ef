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


#: the layers, bottom first (docs/architecture.md); a layer imports only layers of a lower rank
RANKS = {
    "model": 0,
    "runtime": 0.5,
    "robot": 1,
    "collision": 2,
    "scene": 3,
    "planning": 4,
    "locations": 5,
    "execution": 6,
    "skills": 7,
    "pipeline": 8,
    "actions": 8,
    "sim": 9,
    "ros": 10,
}


def _package_imports(path):
    """(imported layer, the module path below it or '') of every import of another layer."""
    import ast

    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom) or not node.module:
            continue
        if node.level == 2:
            parts = node.module.split(".")
        elif node.level == 0 and node.module.startswith("manipulation_framework."):
            parts = node.module.split(".")[1:]
        else:
            continue
        out.append((parts[0], ".".join(parts[1:])))
    return out


def test_each_layer_imports_only_the_layers_below_it():
    package = ROOT / "src" / "manipulation_framework"
    wrong = []
    for layer, rank in RANKS.items():
        for path in (package / layer).rglob("*.py"):
            for other, below in _package_imports(path):
                if other in RANKS and other != layer and RANKS[other] >= rank:
                    wrong.append(f"{path.relative_to(package)} imports {other}")
                if layer == "scene" and other == "collision" and below:
                    wrong.append(f"{path.relative_to(package)} imports collision.{below}, not collision's front")
    assert not wrong, wrong
    assert any(other == "collision" for p in (package / "scene").rglob("*.py") for other, _ in _package_imports(p))
