"""Where derived data (ACM samples, pair tables, compiled kernels) is cached on this machine, and how.

Every entry has a sidecar `<entry>.crc32` holding the CRC-32 of its bytes (damage is what it
guards against, not forgery: CRC-32 reads 30 MB in 6 ms, sha256 in 24). Writers put the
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
import json
import logging
import os
import tempfile
import zlib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TypeVar

import numpy as np

from ..model.errors import ManipulationError

log = logging.getLogger(__name__)
CHECKSUM_SUFFIX = ".crc32"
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
    """The sidecar holding the checksum of the entry at `path`."""
    return path.with_name(path.name + CHECKSUM_SUFFIX)


def file_digest(path: Path) -> str:
    """The sha256 (hex) of a file's bytes, for content keys (kept per process while the file's size,
    modification time and inode stay: a robot's meshes are keyed by every tree, hull and mesh entry)."""
    stat = path.stat()
    return _file_digest(path.resolve(), stat.st_size, stat.st_mtime_ns, stat.st_ino)


@functools.lru_cache(maxsize=1024)
def _file_digest(path: Path, size: int, mtime_ns: int, inode: int) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def checksum(data: bytes) -> str:
    """The checksum a sidecar holds for an entry of bytes `data`."""
    return f"{zlib.crc32(data):08x}"


def file_checksum(path: Path) -> str:
    """The checksum of the file at `path`, as its sidecar should hold it."""
    crc = 0
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            crc = zlib.crc32(block, crc)
    return f"{crc:08x}"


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
    atomic_write(checksum_path(path), (checksum(data) + "\n").encode())
    atomic_write(path, data)


def install_file(built: Path, path: Path) -> None:
    """Moves the finished file `built` (in the same directory) to the new name `path`, its checksum first."""
    atomic_write(checksum_path(path), (file_checksum(built) + "\n").encode())
    os.replace(built, path)


def verify(path: Path, data: bytes | None = None) -> None:
    """Raises DamagedEntryError unless the file at `path` (whose bytes `data` may be given) matches its checksum."""
    try:
        expected = checksum_path(path).read_text().strip()
    except FileNotFoundError:
        raise DamagedEntryError("no checksum stored with it") from None
    actual = file_checksum(path) if data is None else checksum(data)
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


#: the first bytes of an array entry (`array_bytes`)
ARRAYS_MAGIC = b"MFARRAYS1\n"
_ALIGN = 64


def array_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """Arrays as one entry's bytes: a JSON header (name, dtype, shape, offset) and the raw data, each
    array aligned, so that loading is views of the bytes read (an .npz costs a zip member, a copy and
    a CRC per array: 55 ms for the UR5's 35 MB of sphere trees, against ~20 ms)."""
    layout, offset, blocks = {}, 0, []
    for name, value in arrays.items():
        data = np.asarray(value)  # not ascontiguousarray: it makes a 0-d array 1-d
        if data.dtype.hasobject:
            raise TypeError(f"array {name!r} holds Python objects")
        layout[name] = (data.dtype.str, list(data.shape), offset)
        blocks.append(data.tobytes())
        offset += -(-data.nbytes // _ALIGN) * _ALIGN
    header = json.dumps(layout).encode()
    start = -(-(len(ARRAYS_MAGIC) + 8 + len(header)) // _ALIGN) * _ALIGN
    out = bytearray(start + offset)
    out[: len(ARRAYS_MAGIC)] = ARRAYS_MAGIC
    out[len(ARRAYS_MAGIC) : len(ARRAYS_MAGIC) + 8] = len(header).to_bytes(8, "little")
    out[len(ARRAYS_MAGIC) + 8 : len(ARRAYS_MAGIC) + 8 + len(header)] = header
    for (_, _, at), block in zip(layout.values(), blocks):
        out[start + at : start + at + len(block)] = block
    return bytes(out)


def byte_arrays(data: bytes) -> dict[str, np.ndarray]:
    """The arrays of an entry made by `array_bytes`, as read-only views of `data` (DamagedEntryError
    when it is not one, or its header does not fit its size)."""
    if not data.startswith(ARRAYS_MAGIC):
        raise DamagedEntryError("not an array entry")
    size = int.from_bytes(data[len(ARRAYS_MAGIC) : len(ARRAYS_MAGIC) + 8], "little")
    header = json.loads(data[len(ARRAYS_MAGIC) + 8 : len(ARRAYS_MAGIC) + 8 + size])
    start = -(-(len(ARRAYS_MAGIC) + 8 + size) // _ALIGN) * _ALIGN
    out = {}
    for name, (dtype, shape, at) in header.items():
        dt = np.dtype(dtype)
        if dt.hasobject:
            raise DamagedEntryError(f"array {name!r} holds Python objects")
        count = int(np.prod(shape, dtype=np.int64))
        if start + at + count * dt.itemsize > len(data):
            raise DamagedEntryError(f"array {name!r} runs past the entry's {len(data)} bytes")
        out[name] = np.frombuffer(data, dtype=dt, count=count, offset=start + at).reshape(shape)
    return out


def cached_arrays(
    kind: str, key: str, build: Callable[[], dict[str, np.ndarray]], names: Iterable[str]
) -> dict[str, np.ndarray]:
    """Arrays cached as `<kind>/<key>.arrays` (their load test: every name in `names` is there), else built
    (read-only: the arrays are views of the bytes read)."""
    names = tuple(names)

    def load(data: bytes) -> dict[str, np.ndarray]:
        arrays = byte_arrays(data)
        missing = [n for n in names if n not in arrays]
        if missing:
            raise DamagedEntryError(f"arrays {missing} missing")
        return arrays

    return cached(cache_dir(kind) / f"{key}.arrays", load, build, array_bytes)
