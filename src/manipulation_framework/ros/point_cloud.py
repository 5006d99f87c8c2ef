"""sensor_msgs/PointCloud2 <-> (N, 3) numpy arrays through views of the message's bytes (no per-point Python)."""

from __future__ import annotations

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from ..model.errors import InvalidRequestError

# PointField datatype -> numpy type
_TYPES = {
    PointField.INT8: "i1",
    PointField.UINT8: "u1",
    PointField.INT16: "i2",
    PointField.UINT16: "u2",
    PointField.INT32: "i4",
    PointField.UINT32: "u4",
    PointField.FLOAT32: "f4",
    PointField.FLOAT64: "f8",
}


def cloud_points(msg: PointCloud2) -> np.ndarray:
    """The x, y, z of every point (N, 3, float64), NaNs kept (a sensor's misses); raises
    InvalidRequestError for a cloud without x, y and z."""
    fields = {f.name: f for f in msg.fields}
    missing = [n for n in "xyz" if n not in fields]
    if missing:
        raise InvalidRequestError(f"point cloud has no field(s) {missing} (fields: {sorted(fields)})")
    order = ">" if msg.is_bigendian else "<"
    dtype = np.dtype(
        {
            "names": list("xyz"),
            "formats": [order + _TYPES[fields[n].datatype] for n in "xyz"],
            "offsets": [fields[n].offset for n in "xyz"],
            "itemsize": msg.point_step,
        }
    )
    count = msg.width * msg.height
    if count == 0:
        return np.zeros((0, 3))
    rows = np.frombuffer(msg.data, dtype=np.uint8).reshape(msg.height, msg.row_step)[:, : msg.width * msg.point_step]
    view = np.ascontiguousarray(rows).view(dtype).reshape(-1)
    return np.stack([view["x"], view["y"], view["z"]], axis=1).astype(np.float64)


def cloud_msg(points: np.ndarray, frame: str, stamp=None) -> PointCloud2:
    """An unorganised PointCloud2 (float32 x, y, z) of `points` (N, 3)."""
    pts = np.ascontiguousarray(points, dtype="<f4").reshape(-1, 3)
    header = Header(frame_id=frame)
    if stamp is not None:
        header.stamp = stamp
    return PointCloud2(
        header=header,
        height=1,
        width=len(pts),
        fields=[PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, n in enumerate("xyz")],
        is_bigendian=False,
        point_step=12,
        row_step=12 * len(pts),
        data=pts.tobytes(),
        is_dense=True,
    )
