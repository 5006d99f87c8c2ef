"""Two arms over one scene and one world model (issue 35): each arm with its own skills, Action Manager,
gripper and controller configurations; the two-arm cell's mission in process, steps naming their arm."""

from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from manipulation_framework.actions.mission import parse_mission, run_mission
from manipulation_framework.model.errors import ConfigError
from manipulation_framework.model.yaml_file import read_yaml
from manipulation_framework.testing import SimStack

FOLDER = ROOT / "config" / "cells" / "two_arm"


def two_arm_stack(mission: Path = FOLDER / "mission.yaml") -> SimStack:
    return SimStack.from_files(
        FOLDER / "cell.yaml",
        FOLDER / "sim.yaml",
        FOLDER / "skills.yaml",
        FOLDER / "actions.yaml",
        world=FOLDER / "world.yaml",
        mission=mission,
    )


def test_each_arm_runs_its_own_steps_over_one_world_model_and_the_simulation_agrees():
    stack = two_arm_stack()
    try:
        arms = stack.stack.arms
        assert list(arms) == ["left_arm", "right_arm"]
        runs = {g: a.actions.run for g, a in arms.items()}
        picked = runs["left_arm"]("pick", {"box_names": ["box_left"]})
        assert picked, picked.message
        # the left gripper holds it, in the world model and in the simulation; the right one holds nothing
        world = stack.world.snapshot()
        assert world.held("left_tfg_base_link_tcp").object.name == picked.object
        assert world.held("right_tfg_base_link_tcp") is None
        assert stack.cell.world.held("left_gripper_controller").name == picked.object
        refused = runs["right_arm"]("place", {"slots_group_names": ["tray_right"]})
        assert not refused and refused.code.name == "NOTHING_HELD", refused.message
        assert runs["left_arm"]("place", {"slots_group_names": ["tray_left"]})
        report = run_mission(stack.stack.mission, runs["left_arm"], arms=runs)
        assert report.ok, report.table() + "\n" + report.message
        slots = {r.slot for r in report.records if r.action == "place"}
        assert {s for s in slots if s.startswith("right_")} == {"right_tray_0", "right_tray_1", "right_tray_2"}
        by_arm = {r.object.split("_")[0] for r in report.records if r.action == "pick"}
        assert by_arm == {"left", "right"}
        for obj in stack.cell.world.objects():  # the simulated cubes lie where the world model has them
            model = stack.world.snapshot().objects[obj.name]
            assert np.linalg.norm(obj.pose[:3, 3] - model.pose[:3, 3]) < 0.01, obj.name
    finally:
        stack.close()


def test_a_step_naming_an_arm_without_actions_is_refused_at_load(tmp_path):
    doc = read_yaml(FOLDER / "mission.yaml")
    doc["mission"][0]["arm"] = "middle_arm"
    bad = tmp_path / "mission.yaml"
    bad.write_text(__import__("yaml").safe_dump(doc))
    with pytest.raises(ConfigError, match=r"mission\[0\]\.arm: 'middle_arm' is not an arm with actions"):
        two_arm_stack(bad)
    steps = parse_mission(doc["mission"])
    assert steps[0].arm == "middle_arm" and steps[2].arm == "left_arm"
