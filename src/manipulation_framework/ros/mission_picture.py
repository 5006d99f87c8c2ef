"""The mission's picture: the cell from above and from the side (scene objects, boxes' objects,
slots) with the tool paths the robot executed, one colour per action kind (one line style per arm)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no display: a file only
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from shape_msgs.msg import SolidPrimitive  # noqa: E402

from .conversions import identity_if_unset, pose_from_pose_msg  # noqa: E402

COLOURS = {"pick": "tab:blue", "place": "tab:green", "go_to": "tab:gray"}


def _matrix(pose) -> np.ndarray:
    return pose_from_pose_msg(identity_if_unset(pose)).matrix()


def _corners(prim, pose: np.ndarray) -> np.ndarray | None:
    """The 8 corners of a primitive's bounding box, in the frame of `pose`."""
    d = list(prim.dimensions)
    if prim.type == SolidPrimitive.BOX:
        half = np.array(d[:3]) / 2
    elif prim.type == SolidPrimitive.SPHERE:
        half = np.full(3, d[0])
    elif prim.type == SolidPrimitive.CYLINDER:
        half = np.array([d[1], d[1], d[0] / 2])
    else:
        return None
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    local = np.c_[signs * half, np.ones(8)]
    return (pose @ local.T).T[:, :3]


def _draw(ax, corners: np.ndarray, axes: tuple[int, int], **style) -> None:
    lo, hi = corners[:, axes].min(axis=0), corners[:, axes].max(axis=0)
    ax.add_patch(plt.Rectangle(lo, *(hi - lo), **style))


def draw_mission(path: Path, scene_objects, objects, groups, tool_paths, title: str) -> None:
    """Writes the picture to `path` (PNG)."""
    fig, (top, side) = plt.subplots(1, 2, figsize=(14, 6.5))
    names = {o.name for o in objects}
    for view, axes, labels in ((top, (0, 1), ("x (m)", "y (m)")), (side, (0, 2), ("x (m)", "z (m)"))):
        for obj in scene_objects:
            frame = _matrix(obj.pose)
            moved = obj.id in names
            for prim, local in zip(obj.primitives, obj.primitive_poses):
                corners = _corners(prim, frame @ _matrix(local))
                if corners is not None:
                    _draw(
                        view,
                        corners,
                        axes,
                        facecolor="tab:orange" if moved else "lightgray",
                        edgecolor="dimgray",
                        alpha=0.5 if moved else 0.35,
                        linewidth=0.6,
                    )
        for o in objects:
            p = o.pose.position
            xyz = (p.x, p.y, p.z)
            view.plot(xyz[axes[0]], xyz[axes[1]], "s", color="tab:orange", markersize=4)
        for g in groups:
            for s in g.slots:
                p = s.location.pose.position
                xyz = (p.x, p.y, p.z)
                view.plot(xyz[axes[0]], xyz[axes[1]], "v", color="tab:purple", markersize=7)
                if view is top:
                    view.annotate(s.name, (xyz[0], xyz[1]), fontsize=7, xytext=(3, 3), textcoords="offset points")
        shown = set()
        arms = sorted({label.split(" ")[0] for label in (lb for lb, _ in tool_paths) if " " in label})
        for label, points in tool_paths:
            arm, _, action = label.rpartition(" ")  # "left_arm pick" of several arms, "pick" of one
            kind = action if action in COLOURS else "other"
            kind = f"{arm} {kind}" if arm else kind
            colour = COLOURS.get(action, "tab:red")
            view.plot(
                points[:, axes[0]],
                points[:, axes[1]],
                "-" if not arm or arms.index(arm) == 0 else "--",  # every arm its own line style
                color=colour,
                linewidth=1.1,
                alpha=0.85,
                label=None if kind in shown else kind,
            )
            shown.add(kind)
        view.set_xlabel(labels[0])
        view.set_ylabel(labels[1])
        view.set_aspect("equal", adjustable="datalim")
        view.grid(True, linewidth=0.3)
    top.set_title("from above: tool paths, objects (orange), slots (purple)")
    side.set_title("from the side")
    top.legend(loc="upper left", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
