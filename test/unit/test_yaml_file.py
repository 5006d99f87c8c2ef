"""Configuration files read strictly: a duplicated key, a tab in the indentation and bad YAML are refused
with the file, line and column; a parser's error about a key path is reported at that key's line."""

import pytest

from manipulation_framework.model.errors import ConfigError
from manipulation_framework.model.yaml_file import key_path, load_yaml, parse_yaml


@pytest.mark.parametrize(
    "text, where, words",
    [
        ("a: 1\nb:\n  c: 2\n  c: 3\n", "f.yaml:4:3:", ["'c' is given twice", "first at line 3, column 3"]),
        ("a: {b: 1, b: 2}\n", "f.yaml:1:11:", ["'b' is given twice"]),
        ("a:\n  - x: 1\n    x: 2\n", "f.yaml:3:5:", ["'x' is given twice"]),
        ("a:\n\tb: 1\n", "f.yaml:2:1:", ["a tab in the indentation"]),
        ("a:\n  b: 1\n  \t c: 2\n", "f.yaml:3:3:", ["a tab in the indentation"]),
        ("a: [1, 2\n", "f.yaml:2:1:", ["not valid YAML", "flow sequence"]),
        ("a: b: c\n", "f.yaml:1:5:", ["not valid YAML", "mapping values are not allowed"]),
    ],
)
def test_duplicated_keys_tabs_and_bad_yaml_are_refused_at_their_line_and_column(text, where, words):
    with pytest.raises(ConfigError) as info:
        parse_yaml(text, "f.yaml")
    message = str(info.value)
    assert message.startswith(where), message
    for word in words:
        assert word in message, message


def test_the_same_key_in_two_mappings_and_merge_keys_are_fine():
    doc = parse_yaml("a: {x: 1}\nb: {x: 2}\nbase: &base {k: 1}\nc:\n  <<: *base\n  j: 2\n")
    assert doc.data == {"a": {"x": 1}, "b": {"x": 2}, "base": {"k": 1}, "c": {"k": 1, "j": 2}}


def test_a_key_path_error_names_the_line_and_column_of_the_key():
    text = "actions:\n  custom:\n    screw:\n      steps:\n        - {skill: tool, params: {torqe: 1}}\n"
    doc = parse_yaml(text, "a.yaml")
    error = doc.located(ConfigError("actions.custom.screw.steps[0].params: skill 'tool' has no parameter(s) ['torqe']"))
    assert str(error) == "a.yaml:5:34: actions.custom.screw.steps[0].params: skill 'tool' has no parameter(s) ['torqe']"
    # an unknown key is shown where it is written
    error = doc.located(ConfigError("actions.custom.screw: unknown key(s) ['steps'] (known: ...)"))
    assert str(error).startswith("a.yaml:4:7: actions.custom.screw: unknown key(s)")
    # a path the file does not have (an override from elsewhere): the deepest part it has
    assert str(doc.located(ConfigError("actions.custom.tap.steps[0]: bad"))).startswith("a.yaml:2:3: ")
    # no key path: the file's name and the message
    assert str(doc.located(ConfigError("something is wrong"))) == "a.yaml: something is wrong"
    # the code a request would get is kept
    assert doc.located(ConfigError("actions: x", code=-104)).code == -104


def test_key_paths_parse_lists_and_drop_notes():
    assert key_path("mission[2].params") == ["mission", 2, "params"]
    assert key_path("pipeline[0] (Planning).planning_time") == ["pipeline", 0, "planning_time"]
    assert key_path("not a path") == []


def test_files_that_cannot_be_read_are_named(tmp_path):
    with pytest.raises(ConfigError, match=r"cannot read skills file .*missing.yaml"):
        load_yaml(tmp_path / "missing.yaml", "skills file")
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ConfigError, match="not text"):
        load_yaml(binary)
