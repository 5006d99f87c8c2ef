"""Shared fixtures: the default cells and bare UR10 / Panda chains from example-robot-data."""

import atexit
import os
import random
import shutil
import sys
import tempfile
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT / "src") not in sys.path:
    sys.path.insert(0, str(ROOT / "src"))

# The tests' own cache, new for every run unless one is given (tools/run_tests.sh makes one per
# suite run): results must not depend on what a machine has cached, nor touch the user's cache.
if not os.environ.get("MANIPULATION_FRAMEWORK_CACHE"):
    _cache = tempfile.mkdtemp(prefix="mf-test-cache-")
    os.environ["MANIPULATION_FRAMEWORK_CACHE"] = _cache
    atexit.register(shutil.rmtree, _cache, ignore_errors=True)

from manipulation_framework.robot.chain import KinematicChain  # noqa: E402
from manipulation_framework.robot.config import load_robot  # noqa: E402
from manipulation_framework.robot.urdf_model import load_urdf  # noqa: E402
from manipulation_framework.testing import SimStack  # noqa: E402

UR10_URDF = "package://example-robot-data/robots/ur_description/urdf/ur10_robot.urdf"
PANDA_URDF = "package://example-robot-data/robots/panda_description/urdf/panda.urdf"


def urdf_link(name: str, shape: str, xyz: str) -> str:
    """A URDF link whose collision is one primitive (`shape`: its geometry element) at `xyz`."""
    return f'<link name="{name}"><collision><origin xyz="{xyz}"/><geometry>{shape}</geometry></collision></link>'


def urdf_joint(
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz: str,
    axis: str = "0 0 1",
    lower: float = -3.1,
    upper: float = 3.1,
) -> str:
    """A URDF joint (limits for every kind but a fixed one)."""
    limit = f'<limit lower="{lower}" upper="{upper}" effort="100" velocity="1"/>' if kind != "fixed" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="{xyz}"/>'
        f'<axis xyz="{axis}"/>{limit}</joint>'
    )


def arm_speed(stack) -> float:
    """The fastest joint of a SimStack's arm now (rad/s)."""
    names = stack.robot.group("manipulator").joint_names
    return float(np.max(np.abs(stack.skills.context.joint_states.velocities(names))))


def demo_stack(robot, tmp_path, actions=None, world=None):
    """The UR10 demo cell in process (SimStack) over the mission's world (or `world`, its `world:` section),
    with its actions configuration (or `actions`, its `actions:` section), the world model kept in
    tmp_path (a second stack over the same tmp_path resumes it)."""
    config = ROOT / "config"
    mission, actions_file = config / "cells" / "ur10" / "mission.yaml", config / "cells" / "ur10" / "actions.yaml"
    if world is not None:
        mission = tmp_path / "mission.yaml"
        mission.write_text(yaml.safe_dump({"world": world}))
    if actions is not None:
        actions_file = tmp_path / "actions.yaml"
        actions_file.write_text(yaml.safe_dump({"actions": actions}))
    return SimStack.from_files(
        config / "cells" / "ur10" / "cell.yaml",
        config / "cells" / "ur10" / "sim.yaml",
        config / "cells" / "ur10" / "skills.yaml",
        actions_file,
        world=config / "cells" / "ur10" / "world.yaml",
        mission=mission,
        world_model_file=tmp_path / "world_model.yaml",
        robot=robot,
    )


@pytest.fixture(scope="session")
def ur10_model():
    return load_urdf(UR10_URDF)


@pytest.fixture(scope="session")
def panda_model():
    return load_urdf(PANDA_URDF)


@pytest.fixture(scope="session")
def ur10_chain(ur10_model):
    return KinematicChain(ur10_model, "base_link", "tool0")


@pytest.fixture(scope="session")
def panda_chain(panda_model):
    return KinematicChain(panda_model, "panda_link0", "panda_link8")


@pytest.fixture(scope="session")
def ur10_cell():
    return load_robot(ROOT / "config" / "cells" / "ur10" / "cell.yaml")


@pytest.fixture(scope="session")
def panda_cell():
    return load_robot(ROOT / "config" / "cells" / "panda" / "cell.yaml")


@pytest.fixture
def rng():
    return np.random.default_rng(42)


@pytest.fixture(autouse=True)
def seeded(request):
    """Each test's own seeds, from its name: a test's outcome does not depend on the tests before it."""
    seed = zlib.crc32(request.node.nodeid.encode())
    random.seed(seed)
    np.random.seed(seed)
    return seed
