"""The second paper's heuristics: point cloud in, through filters and the OctoMap, to a planned and
executed motion. Each is registered by name; its `Params` are what the pipeline YAML may set."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..model.codes import Code
from ..model.errors import (
    CodedError,
    EmptyPointCloudError,
    PointCloudTimeoutError,
    TransformError,
    UnknownCloudFrameError,
    UnknownNameError,
)
from ..model.geometry import transform
from ..model.point_cloud import finite_points
from ..planning.context import PlanningContext
from ..planning.motion_planner import check_planner
from ..planning.result import PlanResult
from ..scene.self_filter import on_robot
from .cloud import cluster_inliers, statistical_inliers, voxel_downsample
from .heuristic import HEURISTICS, Heuristic, PipelineEnv, RunState


def _positive(value: float, what: str) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{what} must be > 0, got {value}")


def _cloud(state: RunState, heuristic: str):
    if state.cloud is None:
        raise CodedError(Code.INVALID_PIPELINE, f"{heuristic} needs a point cloud: put PointCloudRetrieval before it")
    return state.cloud


def _left(points: np.ndarray, heuristic: str, before: int) -> np.ndarray:
    if not len(points):
        raise EmptyPointCloudError(f"{heuristic}: no point left of {before}")
    return points


@HEURISTICS.register
class PointCloudRetrieval(Heuristic):
    """Waits for one cloud on a topic and brings it into the planning frame through TF."""

    name = "PointCloudRetrieval"
    needs_cloud = True

    @dataclass(frozen=True)
    class Params:
        topic: str = "/camera/depth/points"  # a sensor_msgs/PointCloud2 topic
        timeout: float = 2.0  # s to wait for a cloud
        target_frame: str = ""  # a frame to transform it through, as TF has it ('' : straight to the planning frame)

        def __post_init__(self) -> None:
            _positive(self.timeout, "timeout")

    def run(self, state: RunState, env: PipelineEnv) -> None:
        p = self.params
        if env.clouds is None:
            raise PointCloudTimeoutError(f"no point-cloud source in this server: cannot read {p.topic!r}")
        cloud = env.clouds.wait(p.topic, p.timeout)
        planning = env.scene.frame
        via = p.target_frame.lstrip("/") or planning
        try:  # through the target frame (as TF has it at the cloud's time), then into the scene's frame
            matrix = env.frames.transform(via, cloud.frame)
            if via != planning:
                matrix = env.frames.transform(planning, via) @ matrix
        except TransformError as exc:
            raise UnknownCloudFrameError(f"point cloud on {p.topic!r} is in frame {cloud.frame!r}: {exc}") from None
        points = _left(finite_points(cloud.points), self.name, len(cloud))
        state.cloud = cloud.with_points(points).transformed(matrix, planning)
        state.notes["points_received"] = len(points)


@HEURISTICS.register
class PointCloudDownsamplingFilter(Heuristic):
    """A voxel grid: the points of each leaf replaced by their centroid."""

    name = "PointCloudDownsamplingFilter"
    needs_cloud = True

    @dataclass(frozen=True)
    class Params:
        leaf_size: float = 0.01  # m, edge of a voxel

        def __post_init__(self) -> None:
            _positive(self.leaf_size, "leaf_size")

    def run(self, state: RunState, env: PipelineEnv) -> None:
        cloud = _cloud(state, self.name)
        state.cloud = cloud.with_points(voxel_downsample(cloud.points, self.params.leaf_size))
        state.notes["points_downsampled"] = len(state.cloud)


@HEURISTICS.register
class PointCloudOutliersFilter(Heuristic):
    """Statistical outlier removal: points far from their neighbours, compared with the cloud, go."""

    name = "PointCloudOutliersFilter"
    needs_cloud = True

    @dataclass(frozen=True)
    class Params:
        neighbours: int = 8  # points whose mean distance is measured
        std_multiplier: float = 2.0  # kept within mean + this many standard deviations

        def __post_init__(self) -> None:
            if self.neighbours < 1:
                raise ValueError(f"neighbours must be >= 1, got {self.neighbours}")
            _positive(self.std_multiplier, "std_multiplier")

    def run(self, state: RunState, env: PipelineEnv) -> None:
        cloud = _cloud(state, self.name)
        keep = statistical_inliers(cloud.points, self.params.neighbours, self.params.std_multiplier)
        state.cloud = cloud.with_points(_left(cloud.points[keep], self.name, len(cloud)))
        state.notes["points_inliers"] = len(state.cloud)


@HEURISTICS.register
class PointCloudClusterFilter(Heuristic):
    """Euclidean clustering: points joined through neighbours within `tolerance`; clusters of fewer than
    `min_points` points go (isolated strays that no surface explains; a surface is one large cluster)."""

    name = "PointCloudClusterFilter"
    needs_cloud = True

    @dataclass(frozen=True)
    class Params:
        tolerance: float = 0.03  # m: points this close are always in one cluster
        min_points: int = 10  # smallest cluster kept

        def __post_init__(self) -> None:
            _positive(self.tolerance, "tolerance")
            if self.min_points < 1:
                raise ValueError(f"min_points must be >= 1, got {self.min_points}")

    def run(self, state: RunState, env: PipelineEnv) -> None:
        cloud = _cloud(state, self.name)
        keep = cluster_inliers(cloud.points, self.params.tolerance, self.params.min_points)
        state.cloud = cloud.with_points(_left(cloud.points[keep], self.name, len(cloud)))
        state.notes["points_clustered"] = len(state.cloud)


def _backed_off(pose: np.ndarray, distance: float) -> np.ndarray:
    """The pose moved `distance` back along its own z axis (the tool's approach axis)."""
    return pose @ transform(None, (0.0, 0.0, -distance))


@HEURISTICS.register
class PointCloudCentroid(Heuristic):
    """The cloud's centroid, and poses behind the goal along the tool axis for a straight final approach."""

    name = "PointCloudCentroid"
    needs_cloud = True

    @dataclass(frozen=True)
    class Params:
        goal_at_centroid: bool = False  # move the goal's position to the centroid (orientation kept)
        points: int = 3  # shifted poses before the goal (0: none)
        spacing: float = 0.02  # m between them, along the tool's z axis

        def __post_init__(self) -> None:
            if self.points < 0:
                raise ValueError(f"points must be >= 0, got {self.points}")
            _positive(self.spacing, "spacing")

    def run(self, state: RunState, env: PipelineEnv) -> None:
        cloud = _cloud(state, self.name)
        centroid = cloud.points.mean(axis=0)
        state.centroid = centroid
        if self.params.goal_at_centroid:
            planning2base = env.frames.transform(env.planning.group.config.base_link, env.scene.frame)
            state.target.pose = state.target.pose.copy()
            state.target.pose[:3, 3] = planning2base[:3, :3] @ centroid + planning2base[:3, 3]
        p = self.params
        state.approach = [_backed_off(state.target.pose, k * p.spacing) for k in range(p.points, 0, -1)]


@HEURISTICS.register
class PointCloudPregoal(Heuristic):
    """A pose before the goal, backed off along the tool axis: the motion ends with a straight line."""

    name = "PointCloudPregoal"
    needs_cloud = True

    @dataclass(frozen=True)
    class Params:
        offset: float = 0.1  # m back along the tool's z axis

        def __post_init__(self) -> None:
            _positive(self.offset, "offset")

    def run(self, state: RunState, env: PipelineEnv) -> None:
        state.pregoal = _backed_off(state.target.pose, self.params.offset)


@HEURISTICS.register
class PointCloudOctomap(Heuristic):
    """The cloud, less the points on the robot, ray-cast into the shared scene's OctoMap."""

    name = "PointCloudOctomap"
    needs_cloud = True

    @dataclass(frozen=True)
    class Params:
        max_range: float = 3.0  # m from the sensor; farther points are dropped
        self_padding: float = 0.03  # m around the robot's links within which points are the robot
        clear: bool = True  # replace the OctoMap (a new view) instead of adding to it

        def __post_init__(self) -> None:
            _positive(self.max_range, "max_range")
            if not (np.isfinite(self.self_padding) and self.self_padding >= 0):
                raise ValueError(f"self_padding must be >= 0, got {self.self_padding}")

    def run(self, state: RunState, env: PipelineEnv) -> None:
        cloud = _cloud(state, self.name)
        p = self.params
        near = np.linalg.norm(cloud.points - cloud.origin, axis=1) <= p.max_range
        points = cloud.points[near]
        robot = on_robot(env.scene.body, env.scene.snapshot().robot_state, points, p.self_padding)
        points = _left(points[~robot], self.name, len(cloud))
        env.scene.insert_point_cloud(points, cloud.origin, clear=p.clear)
        state.notes["points_on_robot"] = int(robot.sum())
        state.notes["octomap_voxels"] = env.scene.snapshot().octomap.occupied_count


@HEURISTICS.register
class Planning(Heuristic):
    """A collision-free joint-space plan to the goal (through the pre-goal or the approach poses,
    then a straight line), by the planning layer on a snapshot of the shared scene."""

    name = "Planning"

    @dataclass(frozen=True)
    class Params:
        planner_id: str = ""  # '' : the server's planner
        planning_time: float = 1.0  # s per attempt
        num_planning_attempts: int = 1

        def __post_init__(self) -> None:
            if self.planner_id:
                try:
                    check_planner(self.planner_id)
                except UnknownNameError as exc:
                    raise ValueError(str(exc)) from None
            _positive(self.planning_time, "planning_time")
            if self.num_planning_attempts < 1:
                raise ValueError(f"num_planning_attempts must be >= 1, got {self.num_planning_attempts}")

    def run(self, state: RunState, env: PipelineEnv) -> None:
        p = self.params
        base = env.planning
        params = replace(
            base.params,
            planner_id=state.planner_id or p.planner_id or base.params.planner_id,
            planning_time=p.planning_time,
            num_planning_attempts=p.num_planning_attempts,
        )
        planning = PlanningContext(base.scene, base.group, params)
        ways = state.approach or ([state.pregoal] if state.pregoal is not None else [])
        first = ways[0] if ways else state.target.pose
        result = planning.plan_to_pose(first, timed=not ways)  # with a straight approach: timed once, whole
        if result and ways:
            lines = [*ways[1:], state.target.pose]
            straight = self._straight(planning, result, lines)
            # blocked from the IK solution the plan reached: plan to those it is free from
            if not straight:
                straight = self._through(planning, first, lines, straight.message, result.path[-1])
            result = straight
        if not result:
            raise CodedError(result.code, f"planning failed: {result.message}")
        state.plan, state.trajectory = result, result.trajectory
        state.notes["planner"] = result.planner

    @staticmethod
    def _lines(planning: PlanningContext, q: np.ndarray, poses: list[np.ndarray]) -> tuple[np.ndarray | None, str]:
        """The straight lines from configuration q through `poses` (their states, q first), or None and why not."""
        checker, path = planning.checker(), q[None]
        for pose in poses:
            line = planning.cartesian_path(pose, start=path[-1], checker=checker)
            if line.fraction < 1.0:
                return None, f"the straight final approach is blocked: {line.message}"
            path = np.vstack([path, line.path[1:]])
        return path, ""

    @classmethod
    def _straight(cls, planning: PlanningContext, result: PlanResult, poses: list[np.ndarray]) -> PlanResult:
        """The joint plan, then straight lines through `poses`, timed as one trajectory."""
        lines, why = cls._lines(planning, result.path[-1], poses)
        if lines is None:
            return PlanResult(Code.PLANNING_FAILED, why)
        path = np.vstack([result.path, lines[1:]])
        return replace(result, path=path, trajectory=planning.parameterize(path, planning.checker()))

    @classmethod
    def _through(
        cls, planning: PlanningContext, first: np.ndarray, poses: list[np.ndarray], why: str, blocked: np.ndarray
    ) -> PlanResult:
        """A joint plan to one of the IK solutions of `first` from which the straight lines through `poses`
        are free, then those lines, timed as one trajectory (`why`: the refusal from `blocked`, the
        solution the first plan reached, whose lines are not tried again)."""
        solutions = planning.group.ik(first, max_solutions=16).solutions
        free = planning.checker().valid_states(solutions) if len(solutions) else np.zeros(0, dtype=bool)
        free &= np.any(np.abs(solutions - blocked) > 1e-9, axis=1) if len(solutions) else free
        lines = {k: cls._lines(planning, solutions[k], poses)[0] for k in np.nonzero(free)[0].tolist()}
        usable = [k for k, path in lines.items() if path is not None]
        if not usable:
            return PlanResult(Code.PLANNING_FAILED, f"{why}, and from every other IK solution of its first pose")
        result = planning.plan_to_joints(solutions[usable], timed=False)
        if not result:
            return result
        path = np.vstack([result.path, lines[usable[result.goal_index]][1:]])
        return replace(result, path=path, trajectory=planning.parameterize(path, planning.checker()))


@HEURISTICS.register
class SimplePathConverter(Heuristic):
    """The planned trajectory as a trajectory_msgs/JointTrajectory, kept on the parameter server."""

    name = "SimplePathConverter"

    @dataclass(frozen=True)
    class Params:
        parameter: str = "~last_trajectory"  # where it is kept ('' : not kept)

    def run(self, state: RunState, env: PipelineEnv) -> None:
        traj = state.trajectory
        if traj is None:
            raise CodedError(Code.INVALID_PIPELINE, "SimplePathConverter needs a plan: put Planning before it")
        state.trajectory_msg = {
            "joint_names": list(traj.joint_names),
            "points": [
                {
                    "positions": traj.positions[k].tolist(),
                    "velocities": traj.velocities[k].tolist(),
                    "accelerations": traj.accelerations[k].tolist(),
                    "time_from_start": float(traj.times[k]),
                }
                for k in range(len(traj.times))
            ],
        }
        if self.params.parameter and env.store is not None:
            env.store(self.params.parameter, state.trajectory_msg)


@HEURISTICS.register
class MoveRobot(Heuristic):
    """Runs the trajectory when the request asks for execution (through the Skills Manager when the
    server has one, else on the FollowJointTrajectory controller directly)."""

    name = "MoveRobot"

    def run(self, state: RunState, env: PipelineEnv) -> None:
        if not state.execute:
            return
        if state.trajectory is None:
            raise CodedError(Code.INVALID_PIPELINE, "MoveRobot needs a plan: put Planning before it")
        if env.move is None:
            raise CodedError(Code.CONTROL_FAILED, "this server has no arm controller to execute on")
        code, message = env.move(state.trajectory, state.cancel)
        if code != Code.SUCCESS:
            raise CodedError(code, f"execution failed: {message}")
        state.executed = True
