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

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..model.errors import PipelineConfigError, UnknownHeuristicError, UnknownNameError
from ..model.params import build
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
    return cls(build(cls.Params, params, f"{where} ({name})", PipelineConfigError, typed=True))
