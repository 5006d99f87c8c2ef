"""Where derived data (ACM samples, pair tables, compiled kernels) is cached on this machine, and how.

Every entry has a sidecar `<entry>.sha256` holding the sha256 of its bytes. Writers put the
sidecar in place before the entry (each through a temp file in the same directory and
os.replace), so an entry that is visible always has its checksum already. Readers verify the
checksum, then run their own load test; an entry failing either is damaged: it is logged
(WARNING, with its path and the reason), removed, and rebuilt once (`cached`). Keys come from
content (`content_key`): what an entry is made from, and the bytes of the code that makes it, so
an edit to that code is a new key and no version number has to be bumped by hand.
"""

from __future__ import annotations

import functools
import hashlib
import io
import logging
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TypeVar

import numpy as np

from .errors import ManipulationError

log = logging.getLogger(__name__)
CHECKSUM_SUFFIX = ".sha256"
T = TypeVar("T")


class DamagedEntryError(ManipulationError):
    """A cache entry has no checksum, a wrong one, or fails its load test."""


def cache_dir(kind: str) -> Path:
    """`$MANIPULATION_FRAMEWORK_CACHE/<kind>` (default `~/.cache/manipulation_framework/<kind>`)."""
    root = os.environ.get("MANIPULATION_FRAMEWORK_CACHE", Path.home() / ".cache" / "manipulation_framework")
    return Path(root) / kind


def content_key(kind: str, *parts: bytes | str, sources: Iterable[Path] = (), length: int = 32) -> str:
    """A cache key of an entry of `kind`: its inputs (`parts`) and the code that makes it (`sources`)."""
    digest = hashlib.sha256(kind.encode())
    for source in sources:
        digest.update(b"\0" + _source_digest(source))
    for part in parts:
        digest.update(b"\0" + (part if isinstance(part, bytes) else part.encode()))
    return digest.hexdigest()[:length]


@functools.lru_cache(maxsize=64)
def _source_digest(path: Path) -> bytes:
    """The sha256 of a source file (read once per process: the code a process runs is fixed)."""
    return hashlib.sha256(path.read_bytes()).digest()


def checksum_path(path: Path) -> Path:
    """The sidecar holding the sha256 of the entry at `path`."""
    return path.with_name(path.name + CHECKSUM_SUFFIX)


def file_digest(path: Path) -> str:
    """The sha256 (hex) of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def atomic_write(path: Path, data: bytes) -> None:
    """Puts `data` at `path` in one step: a temp file in the same directory, synced, then os.replace."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # as an ordinary file (mkstemp makes it private)
        os.replace(tmp, path)
        directory = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(directory)  # the rename itself survives a crash of the machine, not only of the process
        finally:
            os.close(directory)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_entry(path: Path, data: bytes) -> None:
    """Writes `data` to `path` atomically, its checksum first (OSError when the cache is not writable)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(checksum_path(path), (hashlib.sha256(data).hexdigest() + "\n").encode())
    atomic_write(path, data)


def install_file(built: Path, path: Path) -> None:
    """Moves the finished file `built` (in the same directory) to the new name `path`, its checksum first."""
    atomic_write(checksum_path(path), (file_digest(built) + "\n").encode())
    os.replace(built, path)


def verify(path: Path, data: bytes | None = None) -> None:
    """Raises DamagedEntryError unless the file at `path` (whose bytes `data` may be given) matches its checksum."""
    try:
        expected = checksum_path(path).read_text().strip()
    except FileNotFoundError:
        raise DamagedEntryError("no checksum stored with it") from None
    actual = file_digest(path) if data is None else hashlib.sha256(data).hexdigest()
    if actual != expected:
        size = path.stat().st_size if data is None else len(data)
        raise DamagedEntryError(f"checksum mismatch ({size} bytes)")


def read_entry(path: Path) -> bytes | None:
    """The entry's bytes, checked against its checksum; None when there is no entry."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return None
    verify(path, data)
    return data


def damage_reason(exc: BaseException) -> str:
    """Why an entry is damaged, in a few words."""
    return str(exc) if isinstance(exc, DamagedEntryError) else f"{type(exc).__name__}: {exc}"


def discard(path: Path, reason: str) -> None:
    """Logs a damaged entry (path and reason, WARNING) and removes it with its checksum."""
    log.warning("damaged cache entry %s (%s): removed, rebuilding it", path, reason)
    for stale in (path, checksum_path(path)):
        try:
            stale.unlink(missing_ok=True)
        except OSError as exc:  # a read-only cache: the rebuilt value is used, not stored
            log.warning("cannot remove %s: %s", stale, exc)


def cached(path: Path, load: Callable[[bytes], T], build: Callable[[], T], dump: Callable[[T], bytes]) -> T:
    """The entry at `path` read by `load` (its load test: any exception means damaged), or, when
    it is missing or damaged, built once, written and returned."""
    try:
        data = read_entry(path)
        if data is not None:
            return load(data)
    except Exception as exc:  # a checksum or the caller's load test failed
        discard(path, damage_reason(exc))
    value = build()
    try:
        write_entry(path, dump(value))
    except OSError as exc:  # a read-only home only costs the build next time
        log.warning("cannot cache %s: %s", path, exc)
    return value


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """Arrays as an .npz file's bytes (the form array entries are cached in)."""
    out = io.BytesIO()
    np.savez(out, **arrays)
    return out.getvalue()


def npz_arrays(data: bytes) -> dict[str, np.ndarray]:
    """The arrays of an .npz file's bytes (no pickles)."""
    with np.load(io.BytesIO(data), allow_pickle=False) as npz:
        return {name: npz[name] for name in npz.files}


def cached_arrays(
    kind: str, key: str, build: Callable[[], dict[str, np.ndarray]], names: Iterable[str]
) -> dict[str, np.ndarray]:
    """Arrays cached as `<kind>/<key>.npz` (their load test: every name in `names` is there), else built."""
    names = tuple(names)

    def load(data: bytes) -> dict[str, np.ndarray]:
        arrays = npz_arrays(data)
        missing = [n for n in names if n not in arrays]
        if missing:
            raise DamagedEntryError(f"arrays {missing} missing")
        return arrays

    return cached(cache_dir(kind) / f"{key}.npz", load, build, npz_bytes)
