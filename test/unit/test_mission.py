"""The mission runner (actions/mission.py): steps from YAML, repeated pick-and-place until nothing is
left, the first failure ends it, and the report's table and JSON."""

import json

import pytest

from manipulation_framework.actions.base import ActionResult
from manipulation_framework.actions.mission import parse_mission, run_mission
from manipulation_framework.model.codes import Code
from manipulation_framework.model.errors import ConfigError
from manipulation_framework.skills.base import SkillStatus

MISSION = [
    {"action": "go_to", "params": {"location_names": ["home"]}},
    {"pick": {"object_types": ["cube"]}, "place": {"slots_group_names": ["tray"]}, "repeat": True},
    {"action": "screw", "params": {"location": "screw_spot"}},
]


def fake_cell(cubes: int, fail: str = ""):
    """A run() over `cubes` cubes; `fail` names an action that fails."""
    calls, left = [], [f"cube_{i}" for i in range(cubes)]

    def run(name, params):
        calls.append((name, dict(params)))
        if name == fail:
            return ActionResult(name, SkillStatus.FAILED, Code.PLANNING_FAILED, f"{name}: no plan")
        if name == "pick":
            if not left:
                return ActionResult(name, SkillStatus.FAILED, Code.NO_OBJECTS_FOUND, "no object matches cube")
            return ActionResult(
                name, SkillStatus.SUCCEEDED, Code.SUCCESS, "picked", object=left.pop(0), planning_time=0.1
            )
        return ActionResult(name, SkillStatus.SUCCEEDED, Code.SUCCESS, "ok", planning_time=0.05, actual_duration=1.0)

    return run, calls


def test_a_repeated_pick_and_place_runs_until_nothing_is_left_and_the_mission_goes_on():
    run, calls = fake_cell(3)
    report = run_mission(parse_mission(MISSION), run)
    assert report.ok, report.message
    assert [r.action for r in report.records] == ["go_to", *["pick", "place"] * 3, "screw"]
    places = [params for name, params in calls if name == "place"]
    assert [p["object_name"] for p in places] == ["cube_0", "cube_1", "cube_2"]  # the object just picked
    assert all(p["slots_group_names"] == ["tray"] for p in places)
    assert "NO_OBJECTS_FOUND" not in report.table()  # running out ends the step, it is not a failed action


def test_the_first_failure_ends_the_mission_and_is_reported():
    run, calls = fake_cell(3, fail="place")
    report = run_mission(parse_mission(MISSION), run)
    assert not report.ok and "place cube_0" in report.message and "no plan" in report.message
    assert [name for name, _ in calls] == ["go_to", "pick", "place"]
    assert report.records[-1].result == "PLANNING_FAILED"
    # a repeated step that finds nothing at all is a failure too
    run, _ = fake_cell(0)
    report = run_mission(parse_mission(MISSION), run)
    assert not report.ok and "round 1" in report.message


def test_the_report_has_a_table_a_summary_and_json(tmp_path):
    run, _ = fake_cell(2)
    report = run_mission(parse_mission(MISSION), run)
    table = report.table().splitlines()
    assert table[0].split()[:3] == ["#", "action", "object"] and len(table) == 2 + 6
    assert "SUCCEEDED" in report.summary() and "6 actions" in report.summary()
    report.write_json(tmp_path / "r.json", {"mission": "m.yaml"})
    data = json.loads((tmp_path / "r.json").read_text())
    assert data["ok"] and data["mission"] == "m.yaml" and len(data["actions"]) == 6
    assert data["actions"][1]["object"] == "cube_0" and data["actions"][1]["planning_ms"] == pytest.approx(100.0)


@pytest.mark.parametrize(
    "mission, words",
    [
        ([], "non-empty"),
        ([{"action": "go_to", "params": [1]}], "mission[0]"),
        ([{"pick": {}}], "pick, place"),
        ([{"pick": {}, "place": {}, "again": True}], "mission[0]"),
        (["go_to"], "mapping"),
    ],
)
def test_a_malformed_mission_names_the_step(mission, words):
    with pytest.raises(ConfigError) as info:
        parse_mission(mission)
    assert words in str(info.value)


def slotted_cell(capacity: dict[str, int], cubes: int):
    """A run() over `cubes` cubes in box_a and slots groups that take `capacity[group]` objects each."""
    calls, left, held = [], [f"cube_{i}" for i in range(cubes)], []

    def run(name, params):
        calls.append((name, dict(params)))
        if name == "pick":
            if not left:
                return ActionResult(name, SkillStatus.FAILED, Code.NO_OBJECTS_FOUND, "no object matches cube")
            held.append(left.pop(0))
            return ActionResult(name, SkillStatus.SUCCEEDED, Code.SUCCESS, "picked", object=held[-1], box="box_a")
        (group,) = params["slots_group_names"]
        if capacity.get(group, 0) <= 0:
            return ActionResult(
                name, SkillStatus.FAILED, Code.FULL, f"every slot of {group!r} is full", object=held[-1], slot=group
            )
        capacity[group] -= 1
        return ActionResult(name, SkillStatus.SUCCEEDED, Code.SUCCESS, "placed", object=held.pop(), slot=f"{group}_x")

    return run, calls


def test_next_group_places_into_the_next_group_when_one_is_full_and_asks_a_full_group_once():
    steps = parse_mission(
        [
            {
                "pick": {"object_types": ["cube"]},
                "place": {"slots_group_names": ["tray", "single"]},
                "repeat": True,
                "on_failure": "next_group",
            }
        ]
    )
    run, calls = slotted_cell({"tray": 2, "single": 5}, cubes=4)
    report = run_mission(steps, run)
    assert report.ok, report.message
    places = [p["slots_group_names"] for name, p in calls if name == "place"]
    # tray twice, then FULL once; from then on straight to the single slot
    assert places == [["tray"], ["tray"], ["tray"], ["single"], ["single"]]
    full = [r for r in report.records if r.result == "FULL"]
    assert len(full) == 1 and full[0].object == "cube_2" and full[0].slot == "tray"
    picks = [r for r in report.records if r.action == "pick"]
    assert {r.box for r in picks} == {"box_a"}
    table = report.table()
    assert "from" in table.splitlines()[0] and "box_a" in table and "FULL" in table


def test_next_group_stops_when_no_group_takes_the_object():
    steps = parse_mission(
        [{"pick": {}, "place": {"slots_group_names": ["a", "b"]}, "repeat": True, "on_failure": "next_group"}]
    )
    run, _ = slotted_cell({"a": 1, "b": 0}, cubes=3)
    report = run_mission(steps, run)
    assert not report.ok
    assert "no slots group of a, b took it" in report.message and "cube_1" in report.message


def test_on_failure_next_goes_on_and_the_report_says_so(tmp_path):
    mission = [dict(MISSION[0]), dict(MISSION[2], on_failure="next"), dict(MISSION[0])]
    run, calls = fake_cell(0, fail="screw")
    report = run_mission(parse_mission(mission), run)
    assert report.ok and [name for name, _ in calls] == ["go_to", "screw", "go_to"]
    assert len(report.handled) == 1 and "screw: no plan" in report.handled[0]
    assert "1 failure(s) gone on from" in report.summary()
    report.write_json(tmp_path / "r.json")
    assert json.loads((tmp_path / "r.json").read_text())["handled_failures"] == report.handled


def test_a_bad_on_failure_is_refused_naming_the_step():
    with pytest.raises(ConfigError, match=r"mission\[1\]\.on_failure: 'retry' is not one of stop, next, next_group"):
        parse_mission([MISSION[0], dict(MISSION[2], on_failure="retry")])
    with pytest.raises(ConfigError, match=r"mission\[0\]\.on_failure: next_group needs a pick and place"):
        parse_mission([dict(MISSION[1], on_failure="next_group")])
