"""Resolution of package:// and file:// resource URIs to files on disk."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from urllib.parse import unquote, urlparse

from ..model.errors import RobotModelError

#: this package's own root (src/manipulation_framework/robot -> repository root), found without ROS
_OWN_NAME = "manipulation_framework"
_OWN_ROOT = Path(__file__).resolve().parents[3]


def _package_roots() -> list[Path]:
    """Folders that may hold ROS packages: ROS_PACKAGE_PATH, then cmeel prefixes (PyPI robot data)."""
    roots = [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    for entry in sys.path:
        prefix = Path(entry) / "cmeel.prefix" / "share"
        if prefix.is_dir():
            roots.append(prefix)
    roots.append(Path("/usr/share"))
    return roots


def _find_package(name: str, roots: list[Path]) -> Path | None:
    for root in roots:
        candidate = root / name
        if candidate.is_dir():
            return candidate
        # A ROS_PACKAGE_PATH entry may itself be the package folder.
        if root.name == name and (root / "package.xml").is_file():
            return root
    return None


def resolve_uri(uri: str, base_dir: Path | None = None, packages: dict[str, str] | None = None) -> Path:
    """The file a resource URI names: package://pkg/rel, file:///abs, or a path relative to base_dir."""
    parsed = urlparse(uri)
    if parsed.scheme == "package":
        name, rel = parsed.netloc, unquote(parsed.path).lstrip("/")
        if packages and name in packages:
            root = Path(packages[name])
        elif name == _OWN_NAME and (_OWN_ROOT / "package.xml").is_file():
            root = _OWN_ROOT
        else:
            root = _find_package(name, _package_roots())
        if root is None:
            raise RobotModelError(f"cannot resolve {uri!r}: package {name!r} not found on ROS_PACKAGE_PATH")
        return root / rel
    if parsed.scheme == "file":
        return Path(unquote(parsed.path))
    if parsed.scheme:
        raise RobotModelError(f"unsupported URI scheme {parsed.scheme!r} in {uri!r}")
    path = Path(uri)
    return path if path.is_absolute() or base_dir is None else base_dir / path


def conventional_srdf(urdf: Path) -> Path:
    """Where the ROS / example-robot-data convention puts a URDF's SRDF: `<pkg>/srdf/<urdf stem>.srdf`."""
    return urdf.parent.parent / "srdf" / f"{urdf.stem}.srdf"
