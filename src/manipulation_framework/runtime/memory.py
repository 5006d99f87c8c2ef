"""Process memory settings for long runs (the planning node, the simulated cell, soaks)."""

from __future__ import annotations

import ctypes
import ctypes.util
import logging

log = logging.getLogger(__name__)

M_MMAP_THRESHOLD = -3  # glibc mallopt parameter


def return_large_blocks(threshold: int = 1 << 20) -> bool:
    """Allocations of `threshold` bytes and more are mapped apart and given back to the system when
    freed. Every new scene builds checker arrays of megabytes; glibc otherwise raises its mmap
    threshold as such blocks are freed and serves the next ones from a heap that fragments, so a
    long-running process grows. Returns whether the setting took (False off glibc)."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        ok = bool(libc.mallopt(M_MMAP_THRESHOLD, int(threshold)))
    except (OSError, AttributeError):
        ok = False
    if not ok:
        log.info("mallopt(M_MMAP_THRESHOLD) is not available: large blocks stay with the allocator")
    return ok
