"""move_group's planning-scene interfaces over our shared scene: `get_planning_scene` (by components),
`apply_planning_scene`, the `planning_scene`, `collision_object` and `attached_collision_object` topics
subscribed, and `move_group/monitored_planning_scene` published (the whole scene after every change).
World objects users add this way are kept like those of our own services (the world model's file)."""

from __future__ import annotations

import threading

import numpy as np
import rospy
from geometry_msgs.msg import Point
from moveit_msgs.msg import (
    AllowedCollisionEntry,
    AllowedCollisionMatrix,
    AttachedCollisionObject,
    CollisionObject,
    ObjectColor,
    PlanningScene,
    PlanningSceneComponents,
)
from moveit_msgs.srv import (
    ApplyPlanningScene,
    ApplyPlanningSceneResponse,
    GetPlanningScene,
    GetPlanningSceneResponse,
)
from octomap_msgs.msg import Octomap
from shape_msgs.msg import Mesh as MeshMsg
from shape_msgs.msg import MeshTriangle
from std_msgs.msg import ColorRGBA

from ..model.errors import ManipulationError
from ..model.shapes import Mesh
from ..runtime.cache import cache_dir
from ..runtime.meshes import load_mesh
from ..scene.objects import CollisionObject as SceneObject
from .conversions import pose_msg_from_matrix, primitive_msg
from .handlers import serve
from .moveit_scene_diff import SceneEdit, scene_edit

#: where inline meshes of collision objects become files (on the node's host: no shared filesystem)
MESH_FOLDER = "inline_meshes"


class MoveItScene:
    """The planning scene's MoveIt interfaces; `service` is the PlanningService (its frames, markers and
    record of what users added)."""

    def __init__(self, service, robot) -> None:
        self.service, self.scene, self.robot = service, service.scene, robot
        self.colors: dict[str, tuple[float, float, float, float]] = {}
        self.detach_postures: dict[str, object] = {}
        self.mesh_folder = cache_dir(MESH_FOLDER)
        self._lock = threading.Lock()  # one diff at a time: the record follows the scene's order
        self._published = rospy.Publisher("move_group/monitored_planning_scene", PlanningScene, queue_size=2)
        self._services = [
            serve("get_planning_scene", GetPlanningScene, self.get_planning_scene),
            serve("apply_planning_scene", ApplyPlanningScene, self.apply_planning_scene),
        ]
        self._subscribers = [
            rospy.Subscriber("planning_scene", PlanningScene, self._on_scene, queue_size=16),
            rospy.Subscriber("collision_object", CollisionObject, self._on_object, queue_size=64),
            rospy.Subscriber("attached_collision_object", AttachedCollisionObject, self._on_attached, queue_size=64),
        ]

    # ---- changes ---------------------------------------------------------------------------
    def apply(self, msg) -> str:
        """Applies a PlanningScene diff whole (ManipulationError naming the first problem: nothing changed)
        and says what changed."""
        with self._lock:
            edit = scene_edit(msg, self.scene, self.service.frames.in_planning_frame, self.mesh_folder)
            edit.apply(self.scene)
            self._record(edit)
        for note in edit.notes:
            rospy.logwarn("planning scene diff: %s", note)
        self.publish()
        return _summary(edit)

    def _record(self, edit: SceneEdit) -> None:
        kept = self.service.user.get("scene_objects", {})
        entries = {
            oid: self.service.object_dict(obj) for oid, obj in edit.added.items() if oid in edit.created or oid in kept
        }
        gone = [oid for oid in edit.removed if oid in kept and oid not in entries]
        if entries or gone:
            self.service.keep("scene_objects", entries, gone)
        self.colors.update(edit.colors)
        self.detach_postures.update(edit.detach_postures)
        self.service.markers.colors = dict(self.colors)
        self.service.markers.publish()

    def apply_planning_scene(self, req) -> ApplyPlanningSceneResponse:
        """ApplyPlanningScene: success, or false with the reason logged (the message has no text)."""
        try:
            rospy.loginfo("apply_planning_scene: %s", self.apply(req.scene))
        except ManipulationError as exc:
            rospy.logwarn("apply_planning_scene refused, nothing changed: %s", exc)
            return ApplyPlanningSceneResponse(False)
        return ApplyPlanningSceneResponse(True)

    def _on_scene(self, msg) -> None:
        self._on_topic("planning_scene", msg)

    def _on_object(self, msg) -> None:
        scene = PlanningScene(is_diff=True)
        scene.world.collision_objects.append(msg)
        self._on_topic("collision_object", scene)

    def _on_attached(self, msg) -> None:
        scene = PlanningScene(is_diff=True)
        scene.robot_state.is_diff = True
        scene.robot_state.attached_collision_objects.append(msg)
        self._on_topic("attached_collision_object", scene)

    def _on_topic(self, topic: str, msg) -> None:
        try:
            rospy.loginfo("%s: %s", topic, self.apply(msg))
        except ManipulationError as exc:
            rospy.logwarn("%s: refused, nothing changed: %s", topic, exc)

    # ---- read-back -------------------------------------------------------------------------
    def get_planning_scene(self, req) -> GetPlanningSceneResponse:
        """The parts of the scene the components bit mask asks for."""
        return GetPlanningSceneResponse(scene=self.scene_msg(req.components.components))

    def publish(self) -> None:
        """The whole scene on move_group/monitored_planning_scene."""
        everything = (1 << 10) - 1
        self._published.publish(self.scene_msg(everything))

    def scene_msg(self, components: int) -> PlanningScene:
        """A moveit_msgs/PlanningScene (not a diff) of the current snapshot's parts in `components`."""
        c = PlanningSceneComponents
        state = self.scene.snapshot()
        frame = self.scene.frame
        msg = PlanningScene(is_diff=False)
        if components & c.SCENE_SETTINGS:
            msg.name, msg.robot_model_name = "manipulation_framework", self.robot.model.name
        if components & c.ROBOT_STATE:
            names = [n for n, j in self.robot.model.joints.items() if j.type != "fixed" and j.mimic is None]
            msg.robot_state.joint_state.name = [n for n in names if n in state.robot_state]
            msg.robot_state.joint_state.position = [state.robot_state[n] for n in msg.robot_state.joint_state.name]
        if components & (c.ROBOT_STATE | c.ROBOT_STATE_ATTACHED_OBJECTS):
            for oid, att in sorted(state.attached.items()):
                out = AttachedCollisionObject(link_name=att.link, touch_links=sorted(att.touch_links))
                out.object = moveit_object(att.object, att.link)
                if oid in self.detach_postures:
                    out.detach_posture = self.detach_postures[oid]
                msg.robot_state.attached_collision_objects.append(out)
        if components & (c.WORLD_OBJECT_NAMES | c.WORLD_OBJECT_GEOMETRY):
            geometry = bool(components & c.WORLD_OBJECT_GEOMETRY)
            for oid, obj in sorted(state.world.items()):
                out = moveit_object(obj, frame) if geometry else CollisionObject(id=oid)
                out.header.frame_id = frame
                msg.world.collision_objects.append(out)
        if components & c.OCTOMAP and state.octomap is not None:
            msg.world.octomap.header.frame_id = msg.world.octomap.octomap.header.frame_id = frame
            msg.world.octomap.origin.orientation.w = 1.0
            msg.world.octomap.octomap = Octomap(
                binary=True, id="OcTree", resolution=state.octomap.resolution, data=octomap_bytes(state.octomap)
            )
            msg.world.octomap.octomap.header.frame_id = frame
        if components & c.ALLOWED_COLLISION_MATRIX:
            msg.allowed_collision_matrix = acm_msg(state, self.robot.model.links)
        if components & c.OBJECT_COLORS:
            present = set(state.world) | set(state.attached)
            msg.object_colors = [
                ObjectColor(id=oid, color=ColorRGBA(*rgba))
                for oid, rgba in sorted(self.colors.items())
                if oid in present
            ]
        return msg


def octomap_bytes(layer) -> list[int]:
    """octomap_msgs' int8[] of a layer's binary stream."""
    return np.frombuffer(layer.binary_data(), dtype=np.int8).tolist()


def moveit_object(obj: SceneObject, frame: str) -> CollisionObject:
    """A moveit_msgs/CollisionObject (ADD) of a scene object whose pose is in `frame`: primitives and
    meshes inline (their vertices and triangles), each posed relative to the object's pose."""
    msg = CollisionObject(id=obj.id, operation=CollisionObject.ADD, pose=pose_msg_from_matrix(obj.pose))
    msg.header.frame_id = frame
    for shape, local in obj.shapes:
        if isinstance(shape, Mesh):
            mesh = load_mesh(shape.filename, tuple(shape.scale))
            # an STL repeats each corner per triangle: each vertex once, as the client sent it
            vertices, index = np.unique(mesh.vertices, axis=0, return_inverse=True)
            triangles = index.reshape(-1)[mesh.triangles]
            msg.meshes.append(
                MeshMsg(
                    triangles=[MeshTriangle(vertex_indices=list(map(int, t))) for t in triangles],
                    vertices=[Point(*map(float, v)) for v in vertices],
                )
            )
            msg.mesh_poses.append(pose_msg_from_matrix(local))
        else:
            msg.primitives.append(primitive_msg(shape))
            msg.primitive_poses.append(pose_msg_from_matrix(local))
    for name, local in sorted(obj.subframes.items()):
        msg.subframe_names.append(name)
        msg.subframe_poses.append(pose_msg_from_matrix(local))
    return msg


def acm_msg(state, links) -> AllowedCollisionMatrix:
    """The ACM over the robot's links and the scene's objects (True: contact allowed)."""
    names = sorted({*links, *state.world, *state.attached})
    msg = AllowedCollisionMatrix(entry_names=names)
    for a in names:
        msg.entry_values.append(AllowedCollisionEntry(enabled=[a != b and state.allowed.allowed(a, b) for b in names]))
    return msg


def _summary(edit: SceneEdit) -> str:
    parts = []
    if edit.created:
        parts.append(f"added {sorted(edit.created)}")
    others = sorted(set(edit.added) - edit.created)
    if others:
        parts.append(f"changed {others}")
    if edit.removed:
        parts.append(f"removed or attached {sorted(edit.removed)}")
    if edit.colors:
        parts.append(f"colours of {sorted(edit.colors)}")
    return "; ".join(parts) or f"{len(edit.changes)} change(s)"
