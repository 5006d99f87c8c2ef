"""The pipeline's parts: heuristics registered by name, what they share (the run's state) and what
they use (clouds, frames, the scene, planning, motion)."""

from __future__ import annotations

import abc
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar, Protocol

import numpy as np

from ..locations.transforms import TransformProvider
from ..model.codes import Code
from ..model.point_cloud import PointCloud
from ..model.registry import Registry
from ..planning.context import PlanningContext
from ..planning.result import PlanResult, Trajectory
from ..scene.planning_scene import PlanningScene


class Mode(Enum):
    """NPC: no point cloud (the cloud heuristics are skipped); WPC: with the point cloud."""

    NPC = "NPC"
    WPC = "WPC"


class CloudSource(Protocol):
    """Where point clouds come from (a sensor_msgs/PointCloud2 topic at the ROS edge)."""

    def wait(self, topic: str, timeout: float) -> PointCloud:
        """The next cloud on `topic`; raises PointCloudTimeoutError after `timeout` seconds."""


#: runs a timed trajectory on the arm under monitoring: (code, message)
MoveFunction = Callable[[Trajectory, threading.Event], tuple[Code, str]]
#: keeps a converted trajectory where others can read it (the parameter server at the ROS edge)
StoreFunction = Callable[[str, dict], None]


@dataclass
class PipelineEnv:
    """What the heuristics use; the server builds it once."""

    scene: PlanningScene
    planning: PlanningContext
    frames: TransformProvider  # robot links and fixed frames, tf2 at the ROS edge
    clouds: CloudSource | None = None
    move: MoveFunction | None = None
    store: StoreFunction | None = None


@dataclass
class Target:
    """The goal: the group's tip link pose (4x4) in the group's base frame."""

    pose: np.ndarray
    name: str = ""  # the named move, when it is one


@dataclass
class RunState:
    """What one request's heuristics hand on to each other."""

    mode: Mode
    target: Target
    execute: bool
    planner_id: str = ""
    cloud: PointCloud | None = None  # in the planning frame once retrieved
    centroid: np.ndarray | None = None
    approach: list[np.ndarray] = field(default_factory=list)  # tip poses of the straight final approach
    pregoal: np.ndarray | None = None  # a tip pose before the goal
    plan: PlanResult | None = None
    trajectory: Trajectory | None = None
    trajectory_msg: dict | None = None  # the JointTrajectory as a mapping (SimplePathConverter)
    executed: bool = False
    notes: dict[str, Any] = field(default_factory=dict)
    cancel: threading.Event = field(default_factory=threading.Event)


class Heuristic(abc.ABC):
    """One step of the pipeline: parameters (a dataclass `Params`), `run` on the request's state."""

    name: ClassVar[str] = ""
    #: skipped in NPC mode
    needs_cloud: ClassVar[bool] = False

    @dataclass(frozen=True)
    class Params:
        """No parameters (a heuristic with some declares its own)."""

    def __init__(self, params: Any) -> None:
        self.params = params

    @abc.abstractmethod
    def run(self, state: RunState, env: PipelineEnv) -> None:
        """Does this step; raises a ManipulationError (with its code) when it cannot."""


HEURISTICS: Registry[type[Heuristic]] = Registry("heuristic")
