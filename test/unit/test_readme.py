"""The README's Python tour runs as written."""

import os
import re
import subprocess
import sys

from conftest import ROOT


def _env() -> dict:
    """A clean environment with the tests' own cache."""
    return {
        "PYTHONPATH": str(ROOT / "src"),
        "PATH": "/usr/bin:/bin",
        "HOME": str(ROOT / ".cache"),
        "MANIPULATION_FRAMEWORK_CACHE": os.environ["MANIPULATION_FRAMEWORK_CACHE"],
    }


def _run_block(index: int) -> list[str]:
    """Run the README's python block `index` in a clean interpreter; its output lines."""
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert len(blocks) > index, "README lacks the python example"
    out = subprocess.run(
        [sys.executable, "-c", blocks[index]], cwd=ROOT, capture_output=True, text=True, timeout=300, env=_env()
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines()


def test_readme_python_example_runs():
    lines = _run_block(0)
    assert "ur_analytic" in lines[0]
    assert lines[2] == "True"
    assert int(lines[3]) > 2400


def test_readme_planning_example_runs():
    assert _run_block(1)[0].startswith("SUCCESS")


def test_readme_locations_example_runs():
    block = "\n".join(re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)[1:3])
    proc = subprocess.run(
        [sys.executable, "-c", block], cwd=ROOT, capture_output=True, text=True, timeout=300, env=_env()
    )
    assert proc.returncode == 0, proc.stderr
    last = proc.stdout.strip().splitlines()[-1].split()
    assert last[0] in ("bin_a", "bin_b") and float(last[1]) > 0 and "straight line" in proc.stdout


def test_readme_skills_example_runs_on_the_simulated_cell():
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    proc = subprocess.run(
        [sys.executable, "-c", "\n".join(blocks[1:4])],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(),
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()[-4:]
    assert [line.split()[:2] for line in lines] == [
        ["SUCCESS", "move_to"],
        ["SUCCESS", "gripper"],
        ["SUCCESS", "move_joints"],
        ["SUCCESS", "tool"],
    ], proc.stdout
    assert float(lines[2].split()[3]) > 2.0  # the compliant configuration moves slowly


def test_readme_actions_example_runs_in_process():
    lines = _run_block(4)
    assert lines[0].startswith("SUCCESS bolt_") and "/grasp" in lines[0]
    assert lines[1] == "SUCCESS conveyor 1"
    assert lines[2].startswith("screw:") and lines[3] == "NOTHING_HELD"


def test_readme_pipeline_example_sees_the_barrier():
    lines = _run_block(5)
    assert lines[0].startswith("SUCCESS planned") and int(lines[0].split()[-2]) > 100
    assert any("PointCloudOctomap" in line and "skipped" not in line for line in lines[1:])
