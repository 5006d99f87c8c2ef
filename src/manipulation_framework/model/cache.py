"""Where derived data (ACM samples, compiled kernels) is cached on this machine."""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir(kind: str) -> Path:
    """`$MANIPULATION_FRAMEWORK_CACHE/<kind>` (default `~/.cache/manipulation_framework/<kind>`)."""
    root = os.environ.get("MANIPULATION_FRAMEWORK_CACHE", Path.home() / ".cache" / "manipulation_framework")
    return Path(root) / kind
