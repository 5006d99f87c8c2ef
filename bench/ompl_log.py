"""Writing OMPL benchmark logs (the `.log` format ompl_benchmark_statistics and Planner Arena read)."""

from __future__ import annotations

import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

import ompl

#: per-run properties, in order, with their SQL types
RUN_PROPERTIES = [
    ("time", "REAL"),
    ("solved", "BOOLEAN"),
    ("simplification time", "REAL"),
    ("solution length", "REAL"),
    ("correct solution", "BOOLEAN"),
    ("status", "ENUM"),
]
STATUS = ["EXACT_SOLUTION", "TIMEOUT", "INVALID_START", "INVALID_GOAL", "CRASH"]


@dataclass
class PlannerRuns:
    """The runs of one planner configuration."""

    name: str
    runs: list[dict] = field(default_factory=list)


def _value(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    return repr(float(v)) if isinstance(v, float) else str(v)


def write_log(
    path: Path, experiment: str, setup: str, time_limit: float, planners: list[PlannerRuns], total: float
) -> None:
    """Write one experiment with several planners (runs are dicts keyed by RUN_PROPERTIES names)."""
    runs = max((len(p.runs) for p in planners), default=0)
    lines = [
        f"OMPL version {getattr(ompl, '__version__', '2.0.1')}",
        f"Experiment {experiment}",
        "0 experiment properties",
        f"Running on {platform.node() or 'localhost'}",
        f"Starting at {time.strftime('%Y-%m-%d %H:%M:%S')}",
        "<<<|",
        setup.rstrip(),
        "|>>>",
        "<<<|",
        platform.processor() or platform.machine(),
        "|>>>",
        "0 is the random seed",
        f"{time_limit} seconds per run",
        "8192 MB per run",
        f"{runs} runs per planner",
        f"{total} seconds spent to collect the data",
        "1 enum types",
        "status|" + "|".join(STATUS),
        f"{len(planners)} planners",
    ]
    for planner in planners:
        lines += [planner.name, "0 common properties", f"{len(RUN_PROPERTIES)} properties for each run"]
        lines += [f"{name} {kind}" for name, kind in RUN_PROPERTIES]
        lines.append(f"{len(planner.runs)} runs")
        for run in planner.runs:
            lines.append("".join(f"{_value(run[name])}; " for name, _ in RUN_PROPERTIES))
        lines.append(".")
    path.write_text("\n".join(lines) + "\n")
