"""C sources shipped with the package, compiled once per machine into the cache and loaded with ctypes."""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import subprocess
import tempfile
from pathlib import Path

from .cache import cache_dir
from .errors import ManipulationError

log = logging.getLogger(__name__)


class NativeBuildError(ManipulationError):
    """The C compiler could not build a shipped C source."""


def compiled_path(source: Path, flags: list[str]) -> Path:
    """The shared library built from `source` with `flags` (built now when the cache has none)."""
    digest = hashlib.sha256(source.read_bytes() + " ".join(flags).encode()).hexdigest()[:16]
    path = cache_dir("native") / f"{source.stem}_{digest}.so"
    if path.exists():
        return path
    path.parent.mkdir(parents=True, exist_ok=True)
    compiler = os.environ.get("CC", "cc")
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
        built = Path(tmp) / path.name
        proc = subprocess.run(
            [compiler, *flags, "-o", str(built), str(source), "-lm"], capture_output=True, text=True, check=False
        )
        if proc.returncode != 0:
            raise NativeBuildError(f"{compiler} failed to build {source.name}: {proc.stderr.strip()}")
        os.replace(built, path)  # atomic: concurrent builders each install a complete file
    log.info("built %s", path)
    return path


def load(source: Path, flags: list[str]) -> ctypes.CDLL:
    """The loaded library of `source` (ctypes releases the GIL during its calls)."""
    return ctypes.CDLL(str(compiled_path(source, flags)))
