"""The planning node's services: locations, scene objects and plans (see README, planning_server)."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

import numpy as np
import rospy
import tf2_ros
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger, TriggerResponse

from manipulation_framework.msg import JointPositions
from manipulation_framework.msg import LocationIk as LocationIkMsg
from manipulation_framework.srv import (
    AddCollisionObjects,
    AddCollisionObjectsResponse,
    AddLocations,
    AddLocationsResponse,
    AttachObject,
    AttachObjectResponse,
    DetachObject,
    DetachObjectResponse,
    GetLocationIk,
    GetLocationIkResponse,
    GetScene,
    GetSceneResponse,
    ListCollisionObjects,
    ListCollisionObjectsResponse,
    ListLocations,
    ListLocationsResponse,
    MoveCollisionObject,
    MoveCollisionObjectResponse,
    Plan,
    PlanResponse,
    RemoveCollisionObjects,
    RemoveCollisionObjectsResponse,
    RemoveLocations,
    RemoveLocationsResponse,
)

from ..locations.declarations import declarations_from_dict, location_dict
from ..locations.manager import LocationPlan, LocationsManager
from ..model.errors import CodedError, InvalidPoseError, ManipulationError, ShuttingDownError, TransformError
from ..model.geometry import pose_to_matrix
from ..model.names import frame_name, listed, shown
from ..model.world_model import Phase
from ..scene.scene_yaml import collision_object_from_msg
from .conversions import (
    collision_object_dict,
    collision_object_msg,
    location_from_msg,
    location_msg,
    pose_from_msg,
    trajectory_msg,
)
from .handlers import respond, serve
from .scene_markers import SceneMarkers


class TfFrames:
    """Robot links from the scene (exact, no waiting); any other frame from TF with a timeout."""

    def __init__(self, scene, timeout: float) -> None:
        self.scene = scene
        self.timeout = timeout
        self.buffer = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.buffer)

    def in_planning_frame(self, frame: str) -> np.ndarray:
        """Planning frame -> `frame` (a robot link, else from TF; '/world' is 'world'); raises TransformError."""
        frame = frame_name(frame)
        if not frame or frame in self.scene.body.model.links:
            return self.scene.frame_pose(frame)
        try:
            tf = self.buffer.lookup_transform(self.scene.frame, frame, rospy.Time(0), rospy.Duration(self.timeout))
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as exc:
            raise TransformError(
                f"frame {shown(frame)}: no transform to {self.scene.frame!r} within {self.timeout} s "
                f"({shown(str(exc))})"
            ) from None
        t, q = tf.transform.translation, tf.transform.rotation
        return pose_to_matrix((t.x, t.y, t.z), (q.x, q.y, q.z, q.w))

    def transform(self, target: str, source: str) -> np.ndarray:
        """target <- source."""
        return np.linalg.inv(self.in_planning_frame(target)) @ self.in_planning_frame(source)


class JointStateMonitor:
    """The robot's joints from /joint_states into the scene; a NaN keeps that joint's last valid
    value (warned once per joint), and `describe()` says what a plan's start came from. It is also
    the skills' JointStates (execution/interfaces.py): the latest valid values by joint."""

    def __init__(self, scene) -> None:
        self.scene = scene
        self._known = set(scene.body.tree.defaults)
        self._lock = threading.Lock()
        self._received: float | None = None  # monotonic time of the last message with a valid value
        self._stale: set[str] = set()  # joints whose last message value was NaN or inf
        self._warned: set[str] = set()
        self._positions: dict[str, float] = {}
        self._velocities: dict[str, float] = {}

    def on_message(self, msg: JointState) -> None:
        """One /joint_states message: its finite values of known joints go into the scene."""
        values, bad = {}, []
        velocities = dict(zip(msg.name, msg.velocity)) if len(msg.velocity) == len(msg.name) else {}
        for name, position in zip(msg.name, msg.position):
            if name not in self._known:
                continue
            if math.isfinite(position):
                values[name] = float(position)
            else:
                bad.append(name)
        for name in bad:
            if name not in self._warned:
                self._warned.add(name)
                rospy.logwarn("/joint_states: %s is NaN or inf; its last valid value is kept (warned once)", name)
        if values:
            self.scene.set_robot_state(values)
        with self._lock:
            self._stale = (self._stale - set(values)) | set(bad)
            if values:
                self._received = time.monotonic()
            self._positions.update(values)
            self._velocities.update({n: float(v) for n, v in velocities.items() if n in values and math.isfinite(v)})

    def positions(self, names) -> np.ndarray | None:
        """The latest valid positions of `names` (None: some never received)."""
        with self._lock:
            if any(n not in self._positions for n in names):
                return None
            return np.array([self._positions[n] for n in names])

    def velocities(self, names) -> np.ndarray | None:
        """The latest valid velocities of `names` (None: some never received)."""
        with self._lock:
            if any(n not in self._velocities for n in names):
                return None
            return np.array([self._velocities[n] for n in names])

    def describe(self) -> str:
        """Where the current state (a plan's default start) comes from."""
        with self._lock:
            received, stale = self._received, sorted(self._stale)
        if received is None:
            return "the cell's default joint values (no /joint_states received yet)"
        text = f"/joint_states ({time.monotonic() - received:.2f} s old)"
        if stale:
            text += f"; NaN or inf received for {listed(stale)}: their last valid (or default) values were used"
        return text


class PlanningService:
    """Owns the scene's ROS side and the Locations Manager's services, under the node's namespace."""

    def __init__(
        self, manager: LocationsManager, tf_timeout: float = 0.5, joint_states: JointStateMonitor | None = None
    ) -> None:
        self.manager = manager
        self.scene = manager.scene
        self.frames = TfFrames(self.scene, tf_timeout)
        manager.transforms = self.frames
        self.markers = SceneMarkers(manager)
        self.skills = None  # SkillsService, when ~skills is set
        self.actions = None  # ActionsService, when ~actions is set
        self.pipeline = None  # PipelineService, when ~pipeline_file is set
        self.user: dict[str, dict] = {}  # what users added through the services, by kind and name
        self.persist: Callable[[dict], None] | None = None  # keeps `user` (the world model file's writer)
        self._stopping = threading.Event()
        rospy.on_shutdown(self.stop)
        self.joint_states = joint_states or JointStateMonitor(self.scene)
        self._subscriber = rospy.Subscriber("joint_states", JointState, self.joint_states.on_message, queue_size=1)
        services = [
            ("add_locations", AddLocations, self.add_locations),
            ("remove_locations", RemoveLocations, self.remove_locations),
            ("list_locations", ListLocations, self.list_locations),
            ("get_location_ik", GetLocationIk, self.get_location_ik),
            ("add_collision_objects", AddCollisionObjects, self.add_objects),
            ("remove_collision_objects", RemoveCollisionObjects, self.remove_objects),
            ("move_collision_object", MoveCollisionObject, self.move_object),
            ("list_collision_objects", ListCollisionObjects, self.list_objects),
            ("attach_object", AttachObject, self.attach),
            ("detach_object", DetachObject, self.detach),
            ("clear_octomap", Trigger, self.clear_octomap),
            ("get_scene", GetScene, self.get_scene),
            ("plan", Plan, self.plan),
        ]
        self._services = [serve("~" + name, kind, handler) for name, kind, handler in services]
        self.markers.publish()

    def stop(self) -> None:
        """Refuses plans from now on with SHUTTING_DOWN (rospy's shutdown calls this)."""
        self._stopping.set()

    def _changed(self, message: str) -> str:
        self.markers.publish()
        return message

    # ---- what users added, kept across restarts (in the world model file, when there is one) ----
    def keep(self, kind: str, entries: dict | None = None, gone: list[str] | None = None) -> None:
        """Records user additions (`entries` by name) or removals under `kind` (locations or
        scene_objects) and hands the whole record to `persist`."""
        self.user.setdefault(kind, {}).update(entries or {})
        for name in gone or []:
            self.user[kind].pop(name, None)
        if self.persist is not None:
            try:
                self.persist({k: list(v.values()) for k, v in self.user.items() if v})
            except OSError as exc:
                rospy.logerr("cannot keep what was added (it holds until a restart): %s", exc)

    def restore(self, user: dict) -> str:
        """Adds back what users had added before a restart (the world-YAML form); says what. An entry
        that no longer fits (a name now taken, out of reach) is logged and kept in the record."""
        locations, objects = declarations_from_dict(user)
        restored = 0
        for obj, frame in objects:
            try:
                self.scene.add_object(obj, frame)
                restored += 1
            except ManipulationError as exc:
                rospy.logerr("user object %s not restored: %s", obj.id, exc)
        try:
            stored = self.manager.add_locations(locations, skip_unreachable=True) if locations else []
        except ManipulationError as exc:  # a name the configuration now uses, for example
            rospy.logerr("user locations not restored: %s", exc)
            stored = []
        for loc in locations:
            if loc.name not in stored:
                rospy.logerr("user location %s not restored: out of reach now", loc.name)
        self.user = {
            "locations": {loc.name: location_dict(loc) for loc in locations},
            "scene_objects": {obj.id: self.object_dict(obj) for obj, _ in objects},
        }
        self.markers.publish()
        return f"{len(stored)} location(s) and {restored} scene object(s) added by users restored"

    def object_dict(self, obj) -> dict:
        return {
            **collision_object_dict(collision_object_msg(obj, self.scene.frame)),
            "header": {"frame_id": self.scene.frame},
        }

    # ---- locations -------------------------------------------------------------------------
    def add_locations(self, req) -> AddLocationsResponse:
        """All or none of the locations, solved for the groups asked for."""
        response = AddLocationsResponse()

        def run() -> str:
            locations = [location_from_msg(m) for m in req.locations]
            names = self.manager.add_locations(locations, list(req.groups) or None)
            response.added = names
            self.keep("locations", {loc.name: location_dict(loc) for loc in locations})
            return self._changed(f"added {len(names)} location(s): {listed(names)}")

        return respond(response, run)

    def remove_locations(self, req) -> RemoveLocationsResponse:
        """All named locations, or none."""
        response = RemoveLocationsResponse()

        def run() -> str:
            self.manager.remove_locations(list(req.names))
            self.keep("locations", gone=list(req.names))
            return self._changed(f"removed {len(req.names)} location(s): {listed(req.names)}")

        return respond(response, run)

    def list_locations(self, req) -> ListLocationsResponse:
        """Every stored location as it was added."""
        return ListLocationsResponse([location_msg(self.manager.get(n).location) for n in self.manager.names()])

    def get_location_ik(self, req) -> GetLocationIkResponse:
        """The cached solutions of one location for one group."""
        response = GetLocationIkResponse()

        def run() -> str:
            ik = self.manager.ik(req.name, req.group)
            rows = lambda arr: [JointPositions(q.tolist()) for q in arr]  # noqa: E731
            response.ik = LocationIkMsg(
                location=req.name,
                group=req.group,
                joint_names=list(ik.joint_names),
                pose=rows(ik.pose),
                approach=rows(ik.approach),
                leave=rows(ik.leave),
                costs=ik.costs.tolist(),
            )
            return f"{len(ik.pose)} solutions"

        return respond(response, run)

    # ---- scene -----------------------------------------------------------------------------
    def _frame(self, frame: str) -> np.ndarray:
        return self.frames.in_planning_frame(frame) if frame else np.eye(4)

    def add_objects(self, req) -> AddCollisionObjectsResponse:
        """All objects or none."""
        response = AddCollisionObjectsResponse()

        def run() -> str:
            objects = []
            for i, msg in enumerate(req.objects):
                obj = collision_object_from_msg(collision_object_dict(msg), f"objects[{i}] ({shown(msg.id)})")
                objects.append(obj.moved(self._frame(msg.frame_id) @ obj.pose))
            self.scene.add_objects(objects)
            self.keep("scene_objects", {o.id: self.object_dict(o) for o in objects})
            return self._changed(f"added {len(objects)} object(s): {listed(o.id for o in objects)}")

        return respond(response, run)

    def remove_objects(self, req) -> RemoveCollisionObjectsResponse:
        """All ids or none."""
        response = RemoveCollisionObjectsResponse()

        def run() -> str:
            self.scene.remove_objects(list(req.ids))
            self.keep("scene_objects", gone=list(req.ids))
            return self._changed(f"removed {len(req.ids)} object(s): {listed(req.ids)}")

        return respond(response, run)

    def move_object(self, req) -> MoveCollisionObjectResponse:
        """A new pose for one world object."""
        response = MoveCollisionObjectResponse()

        def run() -> str:
            pose = pose_from_msg(req.pose)
            self.scene.move_object(req.id, self._frame(pose.frame) @ pose.matrix())
            return self._changed(f"moved {shown(req.id)}")

        return respond(response, run)

    def list_objects(self, req) -> ListCollisionObjectsResponse:
        """World and attached object ids."""
        state = self.scene.snapshot()
        return ListCollisionObjectsResponse(sorted(state.world), sorted(state.attached))

    def attach(self, req) -> AttachObjectResponse:
        """Attach a world object to a link, with touch links."""
        response = AttachObjectResponse()

        def run() -> str:
            self.scene.attach(req.id, req.link, list(req.touch_links))
            return self._changed(f"attached {shown(req.id)} to {shown(req.link)}")

        return respond(response, run)

    def detach(self, req) -> DetachObjectResponse:
        """Put an attached object back into the world where it is."""
        response = DetachObjectResponse()

        def run() -> str:
            self.scene.detach(req.id)
            return self._changed(f"detached {shown(req.id)}")

        return respond(response, run)

    def clear_octomap(self, req) -> TriggerResponse:
        """Empty the OctoMap layer."""
        self.scene.clear_octomap()
        self.markers.publish()
        return TriggerResponse(True, "octomap cleared")

    def get_scene(self, req) -> GetSceneResponse:
        """The world objects, attached objects and OctoMap size of the current snapshot."""
        state = self.scene.snapshot()
        response = GetSceneResponse(frame_id=self.scene.frame, version=state.version)
        response.objects = [collision_object_msg(o, self.scene.frame) for _, o in sorted(state.world.items())]
        response.attached_ids = sorted(state.attached)
        response.attached_links = [state.attached[k].link for k in response.attached_ids]
        response.octomap_voxels = state.octomap.occupied_count if state.octomap is not None else 0
        return response

    # ---- planning --------------------------------------------------------------------------
    def plan(self, req) -> PlanResponse:
        """Plan only: to the cheapest of candidate locations, a joint goal or a pose goal."""
        response = PlanResponse(solution=-1, cost=float("nan"))

        def run() -> str:
            if self._stopping.is_set() or rospy.is_shutdown():
                raise ShuttingDownError("the planning server is shutting down: no new plans")
            start = np.array(req.start, dtype=float) if len(req.start) else None
            phase = Phase.parse(req.phase, default=Phase.POSE)
            origin = "the request" if start is not None else self.joint_states.describe()
            if start is None:
                start = self.manager.context(req.group).current_configuration()
            response.start = start.tolist()
            if req.locations:
                outcome = self.manager.plan_to(
                    req.group,
                    list(req.locations),
                    phase,
                    start,
                    cartesian=req.cartesian,
                    solution=None if req.solution < 0 else int(req.solution),
                )
            else:
                outcome = LocationPlan(self._plan_goal(req, start))
            result = outcome.result
            response.planning_time = result.planning_time
            response.total_time = outcome.total_time
            if not result:
                raise CodedError(result.code, f"{result.message} (start: {origin})")
            response.trajectory = trajectory_msg(result.trajectory)
            response.location, response.solution = outcome.location, outcome.solution
            response.cost = result.length
            self.markers.set_path(self.manager.group(req.group), result.path)
            return f"{result.message} (start: {origin})"

        return respond(response, run)

    def _plan_goal(self, req, start):
        group = self.manager.group(req.group)
        context = self.manager.context(req.group)
        if len(req.joint_goal):
            goal = group.chain.check_configuration(np.array(req.joint_goal, dtype=float))
            return context.plan_to_joints(goal[None], start)
        pose = pose_from_msg(req.pose_goal)
        q = req.pose_goal.pose.orientation
        if not pose.frame and (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 0.0):
            raise InvalidPoseError("plan: give candidate locations, a joint goal or a pose goal")
        target = self.scene.planning2base(group.config.base_link) @ self._frame(pose.frame) @ pose.matrix()
        return context.plan_to_pose(target, start)
