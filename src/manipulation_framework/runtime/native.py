"""C sources shipped with the package, compiled once per machine into the cache and loaded with ctypes.

A library is cached as `<source stem>_<key>_<token>.so` in `cache_dir("native")`: the key hashes the
source, the flags, the compiler's identity (first line of `cc --version`) and the source's ABI
version, and for flags tuned to this machine's processor (`HOST_TUNED`) that processor's model and
features, so that a cache shared between machines keeps one build per processor; the token is new
for every build, so a rebuild never writes over a file that a running process may have mapped.
Before dlopen, a library must match the checksum stored with it (`cache.py`; a truncated file is
never mapped), after it its `mf_abi_version()` must return the ABI version its Python bindings know
and, for bindings that mirror C structs, its `mf_struct_sizes()` the sizes of their ctypes mirrors
(`structs`): a mismatch is refused with the struct's name and both sizes. Constants shared by C and
Python are defined once in Python and passed to the compiler as -D flags (`define_flags`), so they
are part of the cache key. A library failing a check is logged with its path, removed, and built
again once under a new name. What `load` found is kept for the process: a source that cannot be
built (no compiler, a failed build) is reported once, in one WARNING line with the fix, and `load`
raises NativeBuildError for it from then on without trying again.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import logging
import os
import platform
import secrets
import shlex
import subprocess
import tempfile
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.errors import ManipulationError
from . import cache
from .cache import DamagedEntryError, cache_dir, discard, install_file, verify

log = logging.getLogger(__name__)
FIX = "apt install build-essential"
#: code generated for the processor it runs on (decision 113); contractions into fused
#: multiply-adds stay off, so its arithmetic, and so every answer, is the portable build's
HOST_TUNED = ["-march=native", "-ffp-contract=off"]


class _Memory:
    """Memory at an address, described to numpy by the array interface."""

    def __init__(self, address: int, shape: tuple[int, ...], dtype: np.dtype) -> None:
        self.__array_interface__ = {"data": (address, False), "shape": shape, "typestr": dtype.str, "version": 3}


def array_at(address: int, shape: tuple[int, ...], dtype: type | str) -> np.ndarray:
    """A numpy view of C memory at `address` (no copy; valid while the memory is).

    Unlike `np.ctypeslib.as_array` or `ctypes.c_double * n`, it makes no ctypes type: those are
    cached by ctypes for the life of the process, one per distinct shape, and so grow without bound.
    """
    return np.asarray(_Memory(address, tuple(int(n) for n in shape), np.dtype(dtype)))


class NativeBuildError(ManipulationError):
    """A shipped C source could not be built or loaded on this machine (no compiler, a failed build)."""


@dataclass(frozen=True)
class NativeStatus:
    """Whether compiled code is available, with a one-line message saying so or why not."""

    available: bool
    message: str


@dataclass(frozen=True)
class Compiler:
    """The C compiler command and its identity (first line of its --version)."""

    command: tuple[str, ...]
    identity: str


_LOCK = threading.RLock()
_COMPILER: list[Compiler | NativeBuildError] = []
#: how OpenMP's workers wait for work unless the environment says otherwise (decision 98)
OMP_WAIT_POLICY = "PASSIVE"
_LOADED: dict[tuple, tuple[ctypes.CDLL, Path] | NativeBuildError] = {}  # by (source, flags, abi)
_REPORTED: set[str] = set()  # failure messages already logged


def compiler() -> Compiler:
    """The C compiler ($CC, else cc), found once per process; NativeBuildError when there is none."""
    with _LOCK:
        if not _COMPILER:
            _COMPILER.append(_find_compiler())
        found = _COMPILER[0]
    if isinstance(found, NativeBuildError):
        raise NativeBuildError(str(found))
    return found


def _find_compiler() -> Compiler | NativeBuildError:
    given = os.environ.get("CC", "").strip()
    command = tuple(shlex.split(given)) if given else ("cc",)
    try:
        proc = subprocess.run([*command, "--version"], capture_output=True, text=True, timeout=60, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        where = f"CC={given!r}: {getattr(exc, 'strerror', None) or exc}" if given else "CC is unset, no cc on PATH"
        return NativeBuildError(f"no C compiler ({where}): compiled code is off (slower planning); fix: {FIX}")
    lines = (proc.stdout.strip() or proc.stderr.strip()).splitlines()
    return Compiler(command, lines[0] if lines else " ".join(command))


def library_key(source: Path, flags: Sequence[str], abi: int, cc: Compiler) -> str:
    """The cache key of a library: its source, flags, ABI version and compiler (and the processor,
    for code tuned to it)."""
    host = processor_identity() if HOST_TUNED[0] in flags else ""
    return cache.content_key("native", " ".join(flags), f"abi {abi}", cc.identity, host, sources=[source], length=16)


@functools.lru_cache(maxsize=1)  # read once: every tuned library's key asks
def processor_identity() -> str:
    """This machine's processor: its model and feature flags (/proc/cpuinfo), else its platform name."""
    wanted = ("model name", "flags", "features", "cpu part", "cpu implementer")
    fields = []
    with contextlib.suppress(OSError):  # no /proc/cpuinfo: the platform's name below
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                if not line.strip():
                    break  # the first processor's block is everyone's (one model per machine)
                if line.split(":", 1)[0].strip().lower() in wanted:
                    fields.append(line.strip())
    return "\n".join(fields) if fields else f"{platform.machine()} {platform.processor()}"


def define_flags(defines: Mapping[str, int]) -> list[str]:
    """-D flags of constants shared with the C side (sorted: the same constants, the same key)."""
    return [f"-D{name}={int(value)}" for name, value in sorted(defines.items())]


def load(source: Path, flags: Sequence[str], abi: int, structs: Sequence[type[ctypes.Structure]] = ()) -> ctypes.CDLL:
    """The checked library of `source` (built now when the cache has no good one); NativeBuildError
    when it cannot be had (decided once per process). `structs`: the ctypes mirrors of the C structs,
    in the order of the library's mf_struct_sizes()."""
    key = (str(source), tuple(flags), abi)
    with _LOCK:
        found = _LOADED.get(key)
        if found is None:
            try:
                found = _find_or_build(source, tuple(flags), abi, tuple(structs))
            except NativeBuildError as exc:
                found = exc
                if str(exc) not in _REPORTED:  # one line per cause (no compiler: one for all sources)
                    _REPORTED.add(str(exc))
                    log.warning("%s", exc)
            _LOADED[key] = found
    if isinstance(found, NativeBuildError):
        raise NativeBuildError(str(found))
    return found[0]


def status(
    source: Path, flags: Sequence[str], abi: int, structs: Sequence[type[ctypes.Structure]] = ()
) -> NativeStatus:
    """Whether the library of `source` is available (loaded now if not tried yet), and which file or why not."""
    try:
        load(source, flags, abi, structs)
    except NativeBuildError as exc:
        return NativeStatus(False, str(exc))
    return NativeStatus(True, f"{source.name}: {_LOADED[(str(source), tuple(flags), abi)][1]}")


def _find_or_build(
    source: Path, flags: tuple[str, ...], abi: int, structs: tuple[type[ctypes.Structure], ...]
) -> tuple[ctypes.CDLL, Path]:
    """The newest good cached library (damaged ones are discarded), else a new build."""
    cc = compiler()
    directory = cache_dir("native")
    prefix = f"{source.stem}_{library_key(source, flags, abi, cc)}_"
    for path in sorted(directory.glob(f"{prefix}*.so"), key=_age):
        try:
            return _open(path, abi, structs), path
        except DamagedEntryError as exc:
            discard(path, str(exc))
    path = directory / f"{prefix}{secrets.token_hex(4)}.so"
    _build(cc, source, flags, path)
    try:
        return _open(path, abi, structs), path
    except DamagedEntryError as exc:
        raise NativeBuildError(f"{path} was just built from {source.name} but does not load: {exc}") from exc


def _age(path: Path) -> float:
    """Newest first (a file removed meanwhile last)."""
    try:
        return -path.stat().st_mtime
    except OSError:
        return 0.0


def _open(path: Path, abi: int, structs: tuple[type[ctypes.Structure], ...] = ()) -> ctypes.CDLL:
    """The library at `path` after its checksum (before dlopen), its ABI version and struct sizes
    (after); DamagedEntryError."""
    verify(path)
    # OpenMP's workers sleep at the end of a parallel region instead of spinning (libgomp reads
    # this once, when the first OpenMP library loads): beside other busy processes, spinning
    # workers and a descheduled one stall every batch (decision 98); a user's own setting stays
    os.environ.setdefault("OMP_WAIT_POLICY", OMP_WAIT_POLICY)
    try:
        lib = ctypes.CDLL(str(path))
    except OSError as exc:
        raise DamagedEntryError(f"dlopen failed: {exc}") from exc
    try:
        version = lib.mf_abi_version
    except AttributeError:
        raise DamagedEntryError("it has no mf_abi_version()") from None
    version.restype, version.argtypes = ctypes.c_int, []
    if version() != abi:
        raise DamagedEntryError(f"mf_abi_version() is {version()}, expected {abi}")
    if structs:
        _check_struct_sizes(lib, structs)
    return lib


def _check_struct_sizes(lib: ctypes.CDLL, structs: tuple[type[ctypes.Structure], ...]) -> None:
    """Each C struct as large as its ctypes mirror, else DamagedEntryError naming it."""
    try:
        sizes_of = lib.mf_struct_sizes
    except AttributeError:
        raise DamagedEntryError("it has no mf_struct_sizes()") from None
    sizes_of.restype, sizes_of.argtypes = ctypes.c_int, [ctypes.c_void_p, ctypes.c_int]
    sizes = (ctypes.c_int64 * len(structs))()
    count = sizes_of(sizes, len(structs))
    if count != len(structs):
        raise DamagedEntryError(f"mf_struct_sizes() knows {count} structs, the bindings {len(structs)}")
    for struct, size in zip(structs, sizes):
        if ctypes.sizeof(struct) != size:
            raise DamagedEntryError(
                f"struct {struct.__name__.lstrip('_')} is {size} bytes in C and {ctypes.sizeof(struct)} in its "
                "Python mirror: the bindings and the C source disagree"
            )


def _build(cc: Compiler, source: Path, flags: tuple[str, ...], path: Path) -> None:
    """Compiles `source` into the new file `path` (built aside, then renamed with its checksum)."""
    name = " ".join(cc.command)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=path.parent, prefix=".build-") as tmp:
            built = Path(tmp) / path.name
            proc = subprocess.run(
                [*cc.command, *flags, "-o", str(built), str(source), "-lm"], capture_output=True, text=True, check=False
            )
            if proc.returncode != 0:
                log.debug("%s on %s:\n%s", name, source.name, proc.stderr)
                lines = [line for line in proc.stderr.splitlines() if line.strip()]
                first = next((line for line in lines if "error" in line), lines[-1] if lines else "no output")
                raise NativeBuildError(
                    f"{name} failed to build {source.name} ({first.strip()}): compiled code is off (slower planning);"
                    f" fix: {FIX}"
                )
            install_file(built, path)
    except OSError as exc:
        raise NativeBuildError(f"cannot build {source.name} into {path.parent}: {exc}") from exc
    log.info("built %s", path)
