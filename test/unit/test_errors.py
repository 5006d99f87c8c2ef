"""One exception type carries a result code and a message (issue 37): CodedError, with ConfigError's
optional code the same mechanism; every other error gets its code from its class."""

import pickle

import pytest

from manipulation_framework.model.codes import Code, code_for
from manipulation_framework.model.errors import (
    CodedError,
    ConfigError,
    ManipulationError,
    PipelineConfigError,
    UnknownActionError,
    UnknownHeuristicError,
    UnknownNameError,
    UnknownSkillError,
)
from manipulation_framework.skills.library import PlanFailure


def test_a_coded_error_reports_its_own_code_and_message():
    error = CodedError(Code.FULL, "slot 'tray_0' is full (1)")
    assert isinstance(error, ManipulationError)
    assert code_for(error) is Code.FULL
    assert str(error) == error.message == "slot 'tray_0' is full (1)"


def test_a_plain_int_code_is_read_as_the_code_it_numbers():
    assert code_for(CodedError(int(Code.NO_IK_SOLUTION), "no IK")) is Code.NO_IK_SOLUTION


@pytest.mark.parametrize(
    "error, code",
    [
        (ConfigError("actions.group: required"), Code.INVALID_REQUEST),
        (ConfigError("objects.a: sizes must be positive", code=Code.INVALID_OBJECT), Code.INVALID_OBJECT),
        (PipelineConfigError("p.yaml: pipeline: a non-empty list"), Code.INVALID_PIPELINE),
        (UnknownHeuristicError("p.yaml: unknown heuristic 'X'"), Code.UNKNOWN_HEURISTIC),
        (CodedError(None, "no code of its own"), Code.FAILURE),
        (PlanFailure(Code.GOAL_IN_COLLISION, "planning failed: the goal collides"), Code.GOAL_IN_COLLISION),
    ],
)
def test_a_configuration_error_is_a_coded_error_whose_code_defaults_to_its_class(error, code):
    assert isinstance(error, CodedError)
    assert code_for(error) is code


def test_errors_without_a_code_of_their_own_are_reported_by_class():
    assert code_for(UnknownActionError("unknown action 'fly'")) is Code.UNKNOWN_ACTION
    assert code_for(UnknownSkillError("unknown skill 'fly'")) is Code.UNKNOWN_SKILL
    assert code_for(ManipulationError("something")) is Code.FAILURE
    assert code_for(ValueError("not ours")) is Code.FAILURE


def test_an_unknown_action_is_an_unknown_name_not_a_coded_refusal():
    error = UnknownActionError("unknown action 'fly' (known: pick, place)")
    assert isinstance(error, UnknownNameError) and isinstance(error, KeyError)
    assert not isinstance(error, CodedError)
    assert str(error) == "unknown action 'fly' (known: pick, place)"  # not quoted as a KeyError would be


@pytest.mark.parametrize(
    "error",
    [
        CodedError(Code.BUSY, "an action is running"),
        ConfigError("w.yaml:3:5: objects.a: bad", code=Code.INVALID_OBJECT),
        ConfigError("actions: unknown key(s) ['x']"),
        PipelineConfigError("p.yaml: bad"),
        PlanFailure(Code.PLANNING_FAILED, "planning failed: no path"),
    ],
)
def test_a_coded_error_keeps_its_type_code_and_message_through_pickle(error):
    again = pickle.loads(pickle.dumps(error))
    assert type(again) is type(error)
    assert (again.code, str(again), again.message) == (error.code, str(error), error.message)
    assert code_for(again) is code_for(error)
