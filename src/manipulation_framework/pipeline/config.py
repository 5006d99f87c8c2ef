"""The pipeline file: heuristics in order with their parameters, and named moves.

    pipeline:
      - PointCloudRetrieval: {topic: /sim_camera/points, timeout: 2.0}
      - PointCloudDownsamplingFilter: {leaf_size: 0.01}
      - Planning: {planning_time: 1.0}
      - SimplePathConverter: {}
      - MoveRobot: {}
    moves:
      Move_01: {BaseFrameIdTF: base_link, ToolFrameIdTF: tool0, Goal: [0.6, 0.2, 0.4, 1, 0, 0, 0]}

Every error names the file, the key and the reason (PipelineConfigError)."""

from __future__ import annotations

import typing
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, fields
from pathlib import Path

from ..model.errors import PipelineConfigError, UnknownHeuristicError, UnknownNameError
from ..model.yaml_file import read_yaml
from . import library  # noqa: F401  (registers the shipped heuristics)
from .heuristic import HEURISTICS, Heuristic
from .moves import MoveSpec, move_from_dict


@dataclass(frozen=True)
class PipelineConfig:
    """The heuristics in order, configured, and the named moves, from `source`."""

    steps: tuple[Heuristic, ...]
    moves: dict[str, MoveSpec]
    source: str


def load_pipeline(path: str | Path) -> PipelineConfig:
    """The pipeline of a YAML file; raises PipelineConfigError."""
    try:
        doc = read_yaml(path)
    except Exception as exc:  # unreadable or not YAML: the reader says where
        raise PipelineConfigError(f"{path}: {exc}") from None
    return pipeline_from_dict(doc, str(path))


def pipeline_from_dict(doc: object, source: str) -> PipelineConfig:
    """The pipeline of a parsed document (`source` names it in errors)."""
    if not isinstance(doc, Mapping):
        raise PipelineConfigError(f"{source}: the file must be a mapping with 'pipeline' (and 'moves'), got {doc!r}")
    unknown = sorted(set(doc) - {"pipeline", "moves"})
    if unknown:
        raise PipelineConfigError(f"{source}: unknown key(s) {unknown} (known: pipeline, moves)")
    listed = doc.get("pipeline")
    if not isinstance(listed, list) or not listed:
        raise PipelineConfigError(f"{source}: pipeline: a non-empty list of heuristics, got {listed!r}")
    steps = tuple(_step(entry, f"{source}: pipeline[{i}]") for i, entry in enumerate(listed))
    moves_doc = doc.get("moves") or {}
    if not isinstance(moves_doc, Mapping):
        raise PipelineConfigError(f"{source}: moves: a mapping of named moves, got {moves_doc!r}")
    moves = {}
    for name, data in moves_doc.items():
        try:
            moves[str(name)] = move_from_dict(data, f"{source}: moves.{name}")
        except ValueError as exc:
            raise PipelineConfigError(str(exc)) from None
    return PipelineConfig(steps, moves, source)


def _step(entry: object, where: str) -> Heuristic:
    if isinstance(entry, str):
        entry = {entry: None}
    if not isinstance(entry, Mapping) or len(entry) != 1:
        raise PipelineConfigError(f"{where}: one heuristic as {{Name: {{parameters}}}}, got {entry!r}")
    ((name, params),) = entry.items()
    try:
        cls = HEURISTICS.get(str(name))
    except UnknownNameError as exc:
        raise UnknownHeuristicError(f"{where}: {exc}") from None
    return cls(_params(cls, params, f"{where} ({name})"))


def _params(cls: type[Heuristic], data: object, where: str):
    data = {} if data is None else data
    if not isinstance(data, Mapping):
        raise PipelineConfigError(f"{where}: parameters are a mapping, got {data!r}")
    known = {f.name: f for f in fields(cls.Params)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise PipelineConfigError(f"{where}: unknown parameter(s) {unknown} (known: {', '.join(known) or 'none'})")
    hints = typing.get_type_hints(cls.Params)
    values = {}
    for key, value in data.items():
        values[key] = _typed(value, hints[key], f"{where}.{key}")
    missing = [n for n, f in known.items() if n not in values and f.default is MISSING]
    if missing:
        raise PipelineConfigError(f"{where}: missing parameter(s) {missing}")
    try:
        return cls.Params(**values)
    except (TypeError, ValueError) as exc:
        raise PipelineConfigError(f"{where}: {exc}") from None


def _typed(value: object, hint: type, where: str) -> object:
    """`value` as the parameter's type (an int where a float goes is a float); else an error."""
    if hint is bool and isinstance(value, bool):
        return value
    if hint is int and isinstance(value, int) and not isinstance(value, bool):
        return value
    if hint is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if hint is str and isinstance(value, str):
        return value
    raise PipelineConfigError(f"{where}: expected {hint.__name__}, got {value!r}")
