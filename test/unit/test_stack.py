"""The composition root refuses a bad configuration whole, before anything runs: a bad skills, actions,
world, mission or persisted world model file is refused with the file, the line and column, the key path
and the reason (stack.build_stack through SimStack, as the planning node builds it)."""

import pytest
from conftest import ROOT

from manipulation_framework.actions.world_sync import DamagedWorldModelError
from manipulation_framework.model.errors import ConfigError
from manipulation_framework.testing import SimStack

CONFIG = ROOT / "config"
FILES = {
    "skills": CONFIG / "cells" / "ur10" / "skills.yaml",
    "actions": CONFIG / "cells" / "ur10" / "actions.yaml",
    "world": CONFIG / "cells" / "ur10" / "world.yaml",
    "mission": CONFIG / "cells" / "ur10" / "mission.yaml",
}


def stack(robot, tmp_path, discard_damaged_world_model=False, **files):
    """The UR10 stack of the shipped files, some replaced by `files` (kind -> path)."""
    paths = {**FILES, **files}
    return SimStack.from_files(
        CONFIG / "cells" / "ur10" / "cell.yaml",
        CONFIG / "cells" / "ur10" / "sim.yaml",
        paths["skills"],
        paths["actions"],
        world=paths["world"],
        mission=paths["mission"],
        world_model_file=files.get("world_model_file"),
        robot=robot,
        discard_damaged_world_model=discard_damaged_world_model,
    )


def edited(tmp_path, kind, old, new, count=1):
    """A copy of a shipped file with `old` replaced by `new` (the first `count` times), and the line and
    column (from 1) where `new` starts."""
    text = FILES[kind].read_text()
    assert old in text, old
    changed = text.replace(old, new, count)
    path = tmp_path / FILES[kind].name
    path.write_text(changed)
    at = changed.index(new)
    at += len(new) - len(new.lstrip(" "))  # where its first key starts
    line = changed.count("\n", 0, at) + 1
    return path, line, at - (changed.rfind("\n", 0, at) + 1) + 1


def refused(robot, tmp_path, kind, path, line, column, *words):
    with pytest.raises(ConfigError) as info:
        stack(robot, tmp_path, **{kind: path})
    message = str(info.value)
    assert message.startswith(f"{path}:{line}:{column}: "), message
    for word in words:
        assert word in message, message
    return message


def test_a_typo_in_a_custom_actions_skill_parameter_is_refused_at_its_line(ur10_cell, tmp_path):
    path, line, column = edited(tmp_path, "actions", "property_id: $property", "propety_id: $property")
    refused(ur10_cell, tmp_path, "actions", path, line, column, "actions.custom.screw.steps[2].params", "propety_id")


def test_an_unknown_skill_in_a_custom_action_is_refused_at_its_line(ur10_cell, tmp_path):
    path, line, column = edited(tmp_path, "actions", "skill: tool, params: {tool_id", "skill: tol, params: {tool_id")
    refused(ur10_cell, tmp_path, "actions", path, line, column, "steps[2].skill", "unknown skill 'tol'", "move_to")


def test_a_tab_and_a_duplicated_key_are_refused_at_their_line(ur10_cell, tmp_path):
    path, line, _ = edited(tmp_path, "skills", "  group: manipulator", "\tgroup: manipulator")
    refused(ur10_cell, tmp_path, "skills", path, line, 1, "a tab in the indentation")
    path, line, column = edited(tmp_path, "mission", "    type: cube\n", "    type: cube\n    type: bolt\n")
    refused(ur10_cell, tmp_path, "mission", path, line + 1, column, "'type' is given twice")


def test_a_bad_key_of_the_skills_and_an_object_without_grasps_are_refused_at_their_line(ur10_cell, tmp_path):
    path, line, column = edited(tmp_path, "skills", "  skill_configurations:", "  skill_configuration:")
    refused(ur10_cell, tmp_path, "skills", path, line, column, "skills: unknown key(s) ['skill_configuration']")
    path, line, column = edited(
        tmp_path, "mission", "  - name: cube_1\n    type: cube\n", "  - name: cube_1\n    type: cube\n    grasps: []\n"
    )
    message = refused(
        ur10_cell, tmp_path, "mission", path, line + 2, column + 2, "world.objects[0].grasps", "no grasps"
    )
    assert "cube_1" in message


def test_a_mission_step_the_actions_do_not_have_is_refused_at_its_line(ur10_cell, tmp_path):
    path, line, column = edited(tmp_path, "mission", "- action: go_to\n", "- action: fly\n")
    refused(ur10_cell, tmp_path, "mission", path, line + 1, column + 2, "mission[0].params", "unknown action 'fly'")
    path, line, column = edited(tmp_path, "mission", "    slots_group_names: [tray]", "    slot_group_names: [tray]")
    refused(ur10_cell, tmp_path, "mission", path, line, column, "mission[1].place", "slot_group_names")


def test_a_bad_world_file_location_is_refused_at_its_line(ur10_cell, tmp_path):
    text = FILES["world"].read_text()
    first = text.index("pose: [")
    path = tmp_path / "world.yaml"
    path.write_text(text[:first] + "pose: [0, 0, .nan, 0, 0, 0, 1]" + text[text.index("]", first) + 1 :])
    line = text.count("\n", 0, first) + 1
    with pytest.raises(ConfigError) as info:
        stack(ur10_cell, tmp_path, world=path)
    assert str(info.value).startswith(f"{path}:{line}:"), str(info.value)
    assert "locations[0].pose" in str(info.value)


def test_a_damaged_world_model_file_is_refused_and_kept_unless_told_to_set_it_aside(ur10_cell, tmp_path):
    model = tmp_path / "world_model.yaml"
    good = stack(ur10_cell, tmp_path, world_model_file=model)
    good.close()
    assert "- name: box_a\n" in model.read_text()
    model.write_text(model.read_text().replace("- name: box_a\n", "- name: box_a\n  name: box_b\n", 1))
    damaged = model.read_text()
    with pytest.raises(DamagedWorldModelError, match=r"world_model\.yaml:\d+:\d+: key 'name' is given twice"):
        stack(ur10_cell, tmp_path, world_model_file=model)
    assert model.read_text() == damaged  # left as it is: a restart refuses again until it is repaired
    told = stack(ur10_cell, tmp_path, discard_damaged_world_model=True, world_model_file=model)
    try:
        assert "damaged" in told.stack.world_source and "set aside" in told.stack.world_source
        assert told.world.snapshot().objects["cube_1"].box == "box_a"
        kept = [p for p in tmp_path.iterdir() if ".damaged" in p.name]
        assert len(kept) == 1 and kept[0].read_text() == damaged
    finally:
        told.close()


def test_the_shipped_files_build_a_stack_that_checked_its_mission(ur10_cell, tmp_path):
    s = stack(ur10_cell, tmp_path)
    try:
        assert [step.action or "pick/place" for step in s.stack.mission] == [
            "go_to",
            "pick/place",
            "pick/place",
            "screw",
            "go_to",
        ]
    finally:
        s.close()
