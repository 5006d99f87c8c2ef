"""A latched MarkerArray of the scene (objects, OctoMap), the locations (axes) and the last path."""

from __future__ import annotations

import numpy as np
import rospy
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..locations.manager import LocationsManager
from ..model.shapes import Box, Cylinder, Mesh, Sphere
from ..model.world_model import Phase
from ..robot.move_group import MoveGroup
from .conversions import pose_msg_from_matrix

_OBJECT = ColorRGBA(0.3, 0.6, 0.9, 0.8)
_PATH = ColorRGBA(1.0, 0.6, 0.0, 1.0)
_AXES = (ColorRGBA(1, 0, 0, 1), ColorRGBA(0, 1, 0, 1), ColorRGBA(0, 0, 1, 1))


class SceneMarkers:
    """Publishes ~markers (latched) whenever the scene, the locations or the last plan change."""

    def __init__(self, manager: LocationsManager) -> None:
        self.manager = manager
        self.frame = manager.scene.frame
        self._paths: list[list[Point]] = []
        self.colors: dict[str, tuple[float, float, float, float]] = {}  # by object id (MoveIt's object_colors)
        self._pub = rospy.Publisher("~markers", MarkerArray, queue_size=1, latch=True)

    def set_path(self, group: MoveGroup, path: np.ndarray) -> None:
        """Show the end-link paths (one per end link) of a planned joint path."""
        base = self.manager.scene.frame_pose(group.config.base_link)
        ends = group.end_frames(np.asarray(path)) if len(path) else []
        self._paths = [[Point(*map(float, p)) for p in np.atleast_2d((base @ end)[..., :3, 3])] for end in ends]
        self.publish()

    def _marker(self, ns: str, ident: int, kind: int) -> Marker:
        m = Marker(type=kind, ns=ns, id=ident, action=Marker.ADD)
        m.header.frame_id = self.frame
        m.pose.orientation.w = 1.0
        return m

    def _shape(self, ident: int, shape, pose: np.ndarray, color: ColorRGBA = _OBJECT) -> Marker:
        if isinstance(shape, Box):
            m = self._marker("objects", ident, Marker.CUBE)
            m.scale.x, m.scale.y, m.scale.z = shape.size
        elif isinstance(shape, Sphere):
            m = self._marker("objects", ident, Marker.SPHERE)
            m.scale.x = m.scale.y = m.scale.z = 2 * shape.radius
        elif isinstance(shape, Cylinder):
            m = self._marker("objects", ident, Marker.CYLINDER)
            m.scale.x = m.scale.y = 2 * shape.radius
            m.scale.z = shape.length
        else:
            assert isinstance(shape, Mesh)
            m = self._marker("objects", ident, Marker.MESH_RESOURCE)
            m.mesh_resource = "file://" + shape.filename
            m.scale.x, m.scale.y, m.scale.z = shape.scale
        m.pose = pose_msg_from_matrix(pose)
        m.color = color
        return m

    def build(self) -> MarkerArray:
        """The whole picture, replacing what was shown before."""
        out = MarkerArray(markers=[Marker(action=Marker.DELETEALL)])
        state = self.manager.scene.snapshot()
        ident = 0
        for obj in state.world.values():
            color = ColorRGBA(*self.colors[obj.id]) if obj.id in self.colors else _OBJECT
            for (shape, _), pose in zip(obj.shapes, obj.shape_poses()):
                out.markers.append(self._shape(ident, shape, pose, color))
                ident += 1
        for k, name in enumerate(self.manager.names()):
            target = self.manager.get(name).targets[Phase.POSE]
            for axis in range(3):
                m = self._marker("locations", 3 * k + axis, Marker.ARROW)
                tip = target[:3, 3] + 0.05 * target[:3, axis]
                m.points = [Point(*map(float, target[:3, 3])), Point(*map(float, tip))]
                m.scale.x, m.scale.y, m.scale.z = 0.005, 0.01, 0.0
                m.color = _AXES[axis]
                out.markers.append(m)
            label = self._marker("location_names", k, Marker.TEXT_VIEW_FACING)
            label.pose.position = Point(*map(float, target[:3, 3] + [0, 0, 0.03]))
            label.scale.z, label.text, label.color = 0.03, name, ColorRGBA(1, 1, 1, 1)
            out.markers.append(label)
        for k, points in enumerate(self._paths):
            m = self._marker("last_path", k, Marker.LINE_STRIP)
            m.points, m.scale.x, m.color = points, 0.005, _PATH
            out.markers.append(m)
        return out

    def publish(self) -> None:
        """Publish the current picture (latched)."""
        self._pub.publish(self.build())
