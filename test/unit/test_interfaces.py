"""The interface packages of interfaces/: upstream MD5 sums, system copies first, no code."""

import importlib
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import genmsg
import pytest
import rospkg
from conftest import ROOT
from genmsg.msg_loader import load_depends, load_msg_by_type, load_srv_by_type

INTERFACES = ROOT / "interfaces"
SELECT = ROOT / "tools" / "interface_packages.sh"
PACKAGES = (
    "configuration_msgs",
    "control_msgs",
    "controller_manager_msgs",
    "moveit_msgs",
    "object_recognition_msgs",
    "octomap_msgs",
)
DEFAULT_PREFIXES = ("/usr", "/opt/ros/noetic")
GENACTION = Path("/usr/lib/actionlib_msgs/genaction.py")

# The sums the brief requires (those of the upstream packages real drivers use).
REQUIRED_MD5 = {
    "control_msgs/FollowJointTrajectoryActionGoal": "cff5c1d533bf2f82dd0138d57f4304bb",
    "control_msgs/FollowJointTrajectoryActionResult": "c4fb3b000dc9da4fd99699380efcc5d9",
    "control_msgs/GripperCommandActionGoal": "aa581f648a35ed681db2ec0bf7a82bea",
    "controller_manager_msgs/SwitchController": "b29a7abc673b2c54c14b54e50f8d06a5",
    "configuration_msgs/StartConfiguration": "6bd7c90acf879d2b8d10607df1da00f5",
    "configuration_msgs/StopConfiguration": "41f8066f503a2db2f1a5f775355b619b",
    # moveit_msgs 0.11.4, octomap_msgs 0.3.5 (issue 36: MoveIt's clients)
    "moveit_msgs/MoveGroupActionGoal": "b7138704cefd43a8dd9758d697350b85",
    "moveit_msgs/MoveGroupActionResult": "7f1341e9f8cc6a2ed67dc4bd2603cf59",
    "moveit_msgs/MoveGroupActionFeedback": "12232ef97486c7962f264c105aae2958",
    "moveit_msgs/ExecuteTrajectoryActionGoal": "36f350977c67bc94e8cd408452bad0f0",
    "moveit_msgs/ExecuteTrajectoryActionResult": "2a052ef9772722c8338e057a61e60639",
    "moveit_msgs/PickupActionGoal": "83bb430d120a16fadf2ea3aad239f1d1",
    "moveit_msgs/PlaceActionGoal": "3f3419319ea8d2af4e18a600962d0cf5",
    "moveit_msgs/CollisionObject": "dbba710596087da521c07564160dfccb",
    "moveit_msgs/AttachedCollisionObject": "30199ef516f64c8bc1edb1084ce4584e",
    "moveit_msgs/PlanningScene": "acfc50bcfd6c7b978066bfa7c786002c",
    "moveit_msgs/RobotState": "968156f4aa4cb4018f1f2293eebcea8f",
    "moveit_msgs/RobotTrajectory": "dfa9556423d709a3729bcef664bddf67",
    "moveit_msgs/DisplayTrajectory": "41936b74e168ba754279ae683ce3f121",
    "moveit_msgs/MoveItErrorCodes": "d6cfe51b76ea17850d7116c666a7d0f1",
    "moveit_msgs/GetMotionPlan": "110dffa73f82b9b8644f525e7fbd9fc4",
    "moveit_msgs/ApplyPlanningScene": "d4d1599e0b6f71a6a8a10cb34780619c",
    "moveit_msgs/GetPlanningScene": "65cf69d3e7a0342e16374024d4eeef65",
    "moveit_msgs/GetPositionIK": "efb729a4de517c3ff2c8a1e540017b30",
    "moveit_msgs/GetPositionFK": "640cee2210976d68ab32b7aac3c1858e",
    "moveit_msgs/GetCartesianPath": "c54b9430d97ea6816e0f7c7ffd3779b8",
    "moveit_msgs/GetStateValidity": "06ea62db671e4dbf878eaca241db51ad",
    "moveit_msgs/QueryPlannerInterfaces": "5876081117e7cad85cc165e937798753",
    "octomap_msgs/Octomap": "9a45536b45c5e409cd49f04bb2d9999f",
    "octomap_msgs/OctomapWithPose": "20b380aca6a508a657e95526cddaf618",
}
# Further upstream sums (control_msgs 1.5, ros_control 0.20).
KNOWN_MD5 = {
    "control_msgs/FollowJointTrajectoryAction": "bc4f9b743838566551c0390c65f1a248",
    "control_msgs/FollowJointTrajectoryGoal": "69636787b6ecbde4d61d711979bc7ecb",
    "control_msgs/FollowJointTrajectoryResult": "493383b18409bfb604b4e26c676401d2",
    "control_msgs/FollowJointTrajectoryFeedback": "10817c60c2486ef6b33e97dcd87f4474",
    "control_msgs/JointTrajectoryControllerState": "10817c60c2486ef6b33e97dcd87f4474",
    "control_msgs/JointTolerance": "f544fe9c16cf04547e135dd6063ff5be",
    "control_msgs/GripperCommand": "680acaff79486f017132a7f198d40f08",
    "control_msgs/GripperCommandGoal": "86fd82f4ddc48a4cb6856cfa69217e43",
    "control_msgs/GripperCommandResult": "e4cbff56d3562bcf113da5a5adeef91f",
    "control_msgs/JointControllerState": "987ad85e4756f3aef7f1e5e7fe0595d1",
    "control_msgs/PidState": "b138ec00e886c10e73f27e8712252ea6",
    "controller_manager_msgs/ListControllers": "1341feb2e63fa791f855565d0da950d8",
}
ALL_MD5 = {**REQUIRED_MD5, **KNOWN_MD5}


def _is_service(pkg: str, name: str) -> bool:
    """True when pkg/name is one of our services rather than a message."""
    return (INTERFACES / pkg / "srv" / f"{name}.srv").is_file()


def _imported_class(type_name: str) -> type:
    """The class `import <pkg>.msg` / `<pkg>.srv` gives for a type name."""
    pkg, name = type_name.split("/")
    module = importlib.import_module(f"{pkg}.{'srv' if _is_service(pkg, name) else 'msg'}")
    return getattr(module, name)


def _select(prefixes: str | None) -> list[str]:
    """The packages the selection script prints, with MF_SYSTEM_PREFIXES set (or unset for None)."""
    env = {k: v for k, v in os.environ.items() if k != "MF_SYSTEM_PREFIXES"}
    if prefixes is not None:
        env["MF_SYSTEM_PREFIXES"] = prefixes
    out = subprocess.run(["bash", str(SELECT)], env=env, capture_output=True, text=True, timeout=30, check=True)
    return out.stdout.split()


@pytest.fixture(scope="module")
def search_path(tmp_path_factory: pytest.TempPathFactory) -> dict[str, list[str]]:
    """genmsg search path over interfaces/ (actions expanded by actionlib's genaction) and system deps."""
    generated = tmp_path_factory.mktemp("actions")
    path: dict[str, list[str]] = {}
    for pkg in PACKAGES:
        path[pkg] = [str(INTERFACES / pkg / "msg"), str(INTERFACES / pkg / "srv")]
        for action in sorted((INTERFACES / pkg / "action").glob("*.action")):
            out = generated / pkg
            cmd = [sys.executable, str(GENACTION), str(action), "-o", str(out)]
            subprocess.run(cmd, check=True, capture_output=True, timeout=30)
            path[pkg].append(str(out))
    packs = rospkg.RosPack()
    for dep in ("std_msgs", "geometry_msgs", "trajectory_msgs", "actionlib_msgs", "sensor_msgs", "shape_msgs"):
        path[dep] = [str(Path(packs.get_path(dep)) / "msg")]
    return path


@pytest.mark.parametrize("type_name", sorted(ALL_MD5))
def test_importable_class_has_upstream_md5(type_name: str) -> None:
    """The class a driver would import (system copy or ours) carries the upstream MD5 sum."""
    assert _imported_class(type_name)._md5sum == ALL_MD5[type_name]


@pytest.mark.parametrize("type_name", sorted(ALL_MD5))
def test_our_definition_has_upstream_md5(type_name: str, search_path: dict[str, list[str]]) -> None:
    """Our files in interfaces/ give the upstream sum, even where the system's copy is the one imported."""
    pkg, name = type_name.split("/")
    context = genmsg.MsgContext.create_default()
    load = load_srv_by_type if _is_service(pkg, name) else load_msg_by_type
    spec = load(context, type_name, search_path)
    load_depends(context, spec, search_path)
    assert genmsg.compute_md5(context, spec) == ALL_MD5[type_name]


def test_result_codes_and_strictness_constants_are_upstream() -> None:
    """Error codes and strictness levels have the upstream values."""
    import configuration_msgs.msg
    import configuration_msgs.srv
    import control_msgs.msg
    import controller_manager_msgs.srv

    result = control_msgs.msg.FollowJointTrajectoryResult
    codes = {
        "SUCCESSFUL": 0,
        "INVALID_GOAL": -1,
        "INVALID_JOINTS": -2,
        "OLD_HEADER_TIMESTAMP": -3,
        "PATH_TOLERANCE_VIOLATED": -4,
        "GOAL_TOLERANCE_VIOLATED": -5,
    }
    assert {name: getattr(result, name) for name in codes} == codes
    switch = controller_manager_msgs.srv.SwitchControllerRequest
    assert (switch.BEST_EFFORT, switch.STRICT) == (1, 2)
    assert switch().__slots__ == ["start_controllers", "stop_controllers", "strictness", "start_asap", "timeout"]
    for request in (configuration_msgs.srv.StartConfigurationRequest, configuration_msgs.srv.StopConfigurationRequest):
        assert (request.FORCE_RESTART, request.BEST_EFFORT, request.STRICT) == (0, 1, 2)
    component = configuration_msgs.msg.ConfigurationComponent()
    assert component.__slots__ == ["name", "state", "type", "hardware_interfaces", "controllers", "hidden"]


def test_system_copy_is_not_selected(tmp_path: Path) -> None:
    """A package whose package.xml a system prefix holds is left to the system; the others are built."""
    (tmp_path / "share" / "control_msgs").mkdir(parents=True)
    (tmp_path / "share" / "control_msgs" / "package.xml").write_text("<package/>")
    (tmp_path / "share" / "configuration_msgs").mkdir(parents=True)  # a folder without package.xml
    rest = [p for p in PACKAGES if p not in ("control_msgs", "configuration_msgs")] + ["configuration_msgs"]
    assert _select(str(tmp_path)) == sorted(rest)
    assert _select(f"/nonexistent:{tmp_path}") == sorted(rest)


def test_empty_prefixes_select_everything(tmp_path: Path) -> None:
    """An empty prefix, or no prefix at all, selects every interface package."""
    assert _select(str(tmp_path)) == list(PACKAGES)
    assert _select("") == list(PACKAGES)


def test_imported_module_is_the_system_copy_when_there_is_one() -> None:
    """`import <pkg>` finds the system's dist-packages when the system has it, else the workspace's devel."""
    selected = _select(None)
    devel = (ROOT / ".ws" / "devel").resolve()
    system = [Path(prefix, "lib", "python3", "dist-packages").resolve() for prefix in DEFAULT_PREFIXES]
    for pkg in PACKAGES:
        where = Path(importlib.import_module(pkg).__file__).resolve()
        link = ROOT / ".ws" / "src" / pkg
        if pkg in selected:
            assert where.is_relative_to(devel), (pkg, where)
            assert link.is_symlink() and link.resolve() == (INTERFACES / pkg).resolve()
        else:
            assert any(where.is_relative_to(d) for d in system), (pkg, where)
            assert not link.exists(), f"{link} links a package the system has"


def _cmake_listed(cmake: str, kind: str) -> set[str]:
    """File names CMakeLists.txt lists for generation from the folder kind (msg, srv or action)."""
    macro = {"msg": "message", "srv": "service", "action": "action"}[kind]
    match = re.search(rf"add_{macro}_files\((.*?)\)", cmake, re.S)
    return set(match.group(1).split()) - {"DIRECTORY", kind, "FILES"} if match else set()


@pytest.mark.parametrize("pkg", PACKAGES)
def test_interface_package_is_named_as_its_folder_and_has_no_code(pkg: str) -> None:
    """package.xml and project() name the folder; only msg/srv/action files, each listed for generation."""
    folder = INTERFACES / pkg
    assert ET.parse(folder / "package.xml").getroot().findtext("name") == pkg
    cmake = (folder / "CMakeLists.txt").read_text()
    assert re.search(rf"^project\({pkg}\)", cmake, re.M)
    for forbidden in ("catkin_python_setup", "add_library", "add_executable", "catkin_install_python"):
        assert forbidden not in cmake
    allowed = {"msg": ".msg", "srv": ".srv", "action": ".action"}
    files = [p.relative_to(folder) for p in folder.rglob("*") if p.is_file()]
    extra = [
        str(p)
        for p in files
        if str(p) not in ("package.xml", "CMakeLists.txt")
        and not (len(p.parts) == 2 and allowed.get(p.parts[0]) == p.suffix)
    ]
    assert extra == [], f"{pkg} holds more than interface definitions"
    for kind, suffix in allowed.items():
        on_disk = {p.name for p in files if p.parts[0] == kind}
        assert on_disk == _cmake_listed(cmake, kind), (pkg, kind)
        assert all(name.endswith(suffix) for name in on_disk)


def test_interfaces_folder_holds_exactly_the_interface_packages() -> None:
    """interfaces/ holds the interface packages, and our package declares each as a run dependency."""
    assert sorted(p.name for p in INTERFACES.iterdir() if p.is_dir()) == list(PACKAGES)
    root = ET.parse(ROOT / "package.xml").getroot()
    assert set(PACKAGES) <= {e.text for e in root.findall("exec_depend")}
