"""One parameter parser for skills, actions and the pipeline's heuristics (model/params.py, issue 37):
names, defaults, required ones, types where declared, the dataclass's own checks, one wording."""

import re
from dataclasses import dataclass, field

import pytest

from manipulation_framework.actions.manager import load_actions
from manipulation_framework.model.codes import Code, code_for
from manipulation_framework.model.errors import ConfigError, InvalidRequestError, PipelineConfigError
from manipulation_framework.model.params import REQUIRED, Declaration, build, declared
from manipulation_framework.pipeline.config import pipeline_from_dict
from manipulation_framework.skills.library import Wait


@dataclass(frozen=True)
class Probe:
    location: str
    speed: float = 1.0
    count: int = 2
    slow: bool = False
    tags: list = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.speed <= 0:
            raise ValueError(f"speed must be > 0, got {self.speed}")


def test_given_values_and_defaults_make_the_dataclass():
    made = build(Probe, {"location": "a", "speed": 2}, "skill 'probe'")
    assert made == Probe("a", 2, 2, False, [])
    again = build(Probe, {"location": "b"}, "skill 'probe'")
    again.tags.append("x")
    assert build(Probe, {"location": "c"}, "skill 'probe'").tags == []  # a default factory per build


@pytest.mark.parametrize(
    "data, message",
    [
        (
            {"location": "a", "sped": 2},
            "skill 'probe': unknown parameter(s) ['sped'] (known: count, location, slow, speed, tags)",
        ),
        ({}, "skill 'probe': missing parameter(s) ['location']"),
        ({"location": None}, "skill 'probe': missing parameter(s) ['location']"),  # null is no value
        ({"location": "a", "speed": -1}, "skill 'probe': speed must be > 0, got -1"),
        ([("location", "a")], "skill 'probe': parameters are a mapping, got [('location', 'a')]"),
    ],
)
def test_a_request_is_refused_naming_what_is_wrong(data, message):
    with pytest.raises(InvalidRequestError) as info:
        build(Probe, data, "skill 'probe'")
    assert str(info.value) == message
    assert code_for(info.value) is Code.INVALID_REQUEST


def test_the_callers_error_type_is_raised():
    with pytest.raises(PipelineConfigError, match=r"^p\.yaml: pipeline\[0\] \(Probe\): missing parameter"):
        build(Probe, {}, "p.yaml: pipeline[0] (Probe)", PipelineConfigError)


def test_untyped_parameters_take_any_value_and_typed_ones_are_checked():
    assert build(Probe, {"location": 3, "count": "many"}, "x").count == "many"  # a request's, checked later
    typed = build(Probe, {"location": "a", "speed": 2, "count": 3, "slow": True}, "f.yaml (Probe)", typed=True)
    assert isinstance(typed.speed, float) and typed.speed == 2.0  # an int where a float goes
    for key, value, kind in [
        ("speed", "fast", "float"),
        ("count", True, "int"),
        ("slow", 1, "bool"),
        ("location", 3, "str"),
    ]:
        data = {"location": "a", key: value}
        with pytest.raises(
            ConfigError, match=rf"^f\.yaml \(Probe\)\.{key}: expected {kind}, got {re.escape(repr(value))}$"
        ):
            build(Probe, data, "f.yaml (Probe)", ConfigError, typed=True)
    assert declared(Probe, typed=True).params[-1].type is None  # a list is not type-checked


def test_a_declaration_of_defaults_marks_required_ones_by_null_or_required():
    declaration = Declaration.from_defaults({"location": "required", "property": "M4", "depth": None})
    assert [p.name for p in declaration.params if p.default is REQUIRED] == ["location", "depth"]
    values = declaration.parse({"location": "spot", "depth": 0.02}, "action 'screw'")
    assert values == {"location": "spot", "depth": 0.02, "property": "M4"}
    with pytest.raises(InvalidRequestError, match=r"^action 'screw': missing parameter\(s\) \['location', 'depth'\]$"):
        declaration.parse({}, "action 'screw'")
    with pytest.raises(
        InvalidRequestError, match=r"unknown parameter\(s\) \['torque'\] \(known: depth, location, property\)"
    ):
        declaration.parse({"torque": 3}, "action 'screw'")


def test_a_partial_parse_checks_names_only():
    declaration = declared(Wait.Params)
    assert declaration.parse({"duration": "$time"}, "w", partial=True) == {"duration": "$time"}
    assert declaration.parse(None, "w", partial=True) == {}
    with pytest.raises(ConfigError, match=r"^w: unknown parameter\(s\) \['time'\] \(known: duration\)$"):
        declaration.parse({"time": 1}, "w", ConfigError, partial=True)


def test_a_skill_step_and_a_heuristic_are_refused_in_the_same_words():
    basics = {"group": "manipulator", "links": {"link": "gripper_tcp"}}
    with pytest.raises(ConfigError) as step:
        load_actions({**basics, "custom": {"bad": {"steps": [{"skill": "wait", "params": {"time": 1}}]}}})
    assert str(step.value) == (
        "actions.custom.bad.steps[0].params: skill 'wait': unknown parameter(s) ['time'] (known: duration)"
    )
    with pytest.raises(PipelineConfigError) as heuristic:
        pipeline_from_dict({"pipeline": [{"PointCloudPregoal": {"ofset": 0.1}}]}, "p.yaml")
    assert (
        str(heuristic.value)
        == "p.yaml: pipeline[0] (PointCloudPregoal): unknown parameter(s) ['ofset'] (known: offset)"
    )
    with pytest.raises(
        PipelineConfigError, match=r"^p\.yaml: pipeline\[0\] \(MoveRobot\): unknown .* \(known: none\)$"
    ):
        pipeline_from_dict({"pipeline": [{"MoveRobot": {"x": 1}}]}, "p.yaml")
