"""Reading YAML files strictly, with errors that say where: the file, the line and the column.

Every configuration file of the framework is read here. A duplicated key and a tab in the
indentation are errors (PyYAML would keep the last value, or name a position only in a long
message), and a parsed file remembers where each key and list item starts, so that an error a
parser raises about a key path (`actions.custom.screw.steps[1].params: ...`) can be reported as
`FILE:LINE:COLUMN: actions.custom.screw.steps[1].params: ...` (`Document.located`).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple, TypeVar

import yaml

from .errors import ConfigError

T = TypeVar("T")
Key = str | int


class Mark(NamedTuple):
    """Where a node starts in a file: line and column, both from 1."""

    line: int
    column: int


@dataclass(frozen=True)
class Document:
    """A parsed YAML file: its data (plain dicts, lists and scalars) and where each node starts."""

    path: Path
    data: Any
    marks: dict[tuple[Key, ...], Mark] = field(default_factory=dict, repr=False)

    def mark(self, keys: Sequence[Key]) -> tuple[tuple[Key, ...], Mark] | None:
        """The deepest prefix of the key path that is in the file, and where it starts."""
        keys = tuple(keys)
        for n in range(len(keys), 0, -1):
            if keys[:n] in self.marks:
                return keys[:n], self.marks[keys[:n]]
        return None

    def where(self, keys: Sequence[Key]) -> str:
        """`FILE:LINE:COLUMN` of the key path (of its deepest prefix in the file), else `FILE`."""
        found = self.mark(keys)
        return f"{self.path}:{found[1].line}:{found[1].column}" if found else str(self.path)

    def located(self, error: ConfigError, prefix: str = "") -> ConfigError:
        """`error` (whose message starts with `prefix` and a key path) naming the file, line and column."""
        message = str(error)
        rest = message[len(prefix) :] if prefix and message.startswith(prefix) else message
        rest = rest.lstrip(".")
        path_text, sep, reason = rest.partition(": ")
        if not sep or not key_path(path_text):
            path_text, reason = "", rest.removeprefix(": ")
        keys = key_path(path_text)
        unknown = re.search(r"(?:unknown (?:key|parameter)|has no parameter)\(s\) \['([^']+)'", reason)
        if unknown and (*keys, unknown.group(1)) in self.marks:
            keys = [*keys, unknown.group(1)]
        if not keys or self.mark(keys) is None:  # no key path the file knows: the message after the file's name
            return ConfigError(f"{self.path}: {rest.removeprefix(': ')}", code=error.code)
        shown = f"{path_text}: " if path_text else ""
        return ConfigError(f"{self.where(keys)}: {shown}{reason}", code=error.code)

    def parse(self, parse: Callable[[], T], prefix: str = "") -> T:
        """`parse()`, its ConfigErrors located in this file."""
        try:
            return parse()
        except ConfigError as exc:
            raise self.located(exc, prefix) from None


_TOKEN = re.compile(r"\[(\d+)\]|([^.\[\]]+)")


def key_path(text: str) -> list[Key]:
    """The keys of a path such as `actions.custom.screw.steps[1].params` (parenthesised notes dropped)."""
    text = re.sub(r"\s*\([^)]*\)", "", text).strip()
    if not text or " " in text:
        return []
    return [int(m.group(1)) if m.group(1) is not None else m.group(2) for m in _TOKEN.finditer(text)]


def _where(path: Path | str, mark: yaml.Mark | None) -> str:
    return f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)


def _walk(node: yaml.Node, keys: tuple[Key, ...], marks: dict, path: Path | str) -> None:
    """Records where every key and item starts; a key given twice in one mapping is an error."""
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, yaml.Mark] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else str(key_node.value)
            if key in seen:
                first = seen[key]
                raise ConfigError(
                    f"{_where(path, key_node.start_mark)}: key {key!r} is given twice in this mapping "
                    f"(first at line {first.line + 1}, column {first.column + 1}): a second value would "
                    "silently replace the first"
                )
            seen[key] = key_node.start_mark
            here = (*keys, key)
            marks[here] = Mark(key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            _walk(value_node, here, marks, path)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            here = (*keys, i)
            marks[here] = Mark(item.start_mark.line + 1, item.start_mark.column + 1)
            _walk(item, here, marks, path)


def _tabs(text: str, path: Path | str) -> None:
    for number, line in enumerate(text.splitlines(), 1):
        indent = line[: len(line) - len(line.lstrip(" \t"))]
        if "\t" in indent:
            raise ConfigError(
                f"{path}:{number}:{indent.index(chr(9)) + 1}: a tab in the indentation (YAML indents with spaces)"
            )


def parse_yaml(text: str, path: Path | str = "<string>") -> Document:
    """A Document of YAML text; ConfigError with `path:line:column` on a tab, a duplicated key or bad YAML."""
    _tabs(text, path)
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        marks: dict[tuple[Key, ...], Mark] = {}
        if node is None:
            return Document(Path(path), None, marks)
        _walk(node, (), marks, path)
        data = loader.construct_document(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        what = " ".join(p for p in (exc.context, exc.problem) if p)
        raise ConfigError(f"{_where(path, mark)}: not valid YAML: {what}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from None
    finally:
        loader.dispose()
    return Document(Path(path), data, marks)


def load_yaml(path: str | Path, what: str = "file") -> Document:
    """The Document of a YAML file; ConfigError names the file (and line and column) when it cannot be
    read or parsed."""
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) else f"not text ({exc.reason})"
        raise ConfigError(f"cannot read {what} {path}: {reason}") from None
    return parse_yaml(text, path)


def read_yaml(path: str | Path, what: str = "file") -> Any:
    """The parsed data of a YAML file (see load_yaml)."""
    return load_yaml(path, what).data
