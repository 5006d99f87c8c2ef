"""Names and frames as requests give them: checked at the door, and shown bounded in messages.

A name (location, object id, group, link, frame) is a non-empty string of at most
MAX_NAME_LENGTH characters without control characters. A frame may be written with one
leading slash, as ROS 1 users often write it (`/world`): it means the frame without it.
Messages that echo what a request gave show long names shortened and long lists capped.
"""

from __future__ import annotations

import math
import unicodedata
from collections.abc import Iterable

from .errors import DuplicateNameError, InvalidNameError

#: characters in a name, at most
MAX_NAME_LENGTH = 256
#: entries a message lists before it says "... and N more"
LIST_LIMIT = 8
#: characters of a name a message shows before it shortens it
SHOWN_LENGTH = 64
_FORBIDDEN = {"Cc", "Zl", "Zp"}  # control characters, line and paragraph separators


def shown(name: object) -> str:
    """`name` quoted for a message, shortened when long (its length said)."""
    text = repr(name) if isinstance(name, str) else repr(str(name))
    if len(text) <= SHOWN_LENGTH + 2:
        return text
    return f"{text[:SHOWN_LENGTH]}...' ({len(str(name))} characters)"


def listed(items: Iterable[object], limit: int = LIST_LIMIT) -> str:
    """The items quoted and comma-separated, at most `limit` of them, then "and N more"."""
    items = list(items)
    head = ", ".join(shown(i) if isinstance(i, str) else str(i) for i in items[:limit])
    more = len(items) - limit
    return f"[{head}]" if more <= 0 else f"[{head}] and {more} more"


def capped(lines: list[str], limit: int = LIST_LIMIT) -> list[str]:
    """At most `limit` of the lines, then one that says how many more there were."""
    return lines if len(lines) <= limit else [*lines[:limit], f"and {len(lines) - limit} more"]


def number(value: float) -> str:
    """A number short enough for a message (6 significant digits, 1e+300 stays short)."""
    return f"{value:.6g}" if isinstance(value, float) and math.isfinite(value) else str(value)


def check_name(name: object, what: str = "name") -> str:
    """`name` when it is a usable name; raises InvalidNameError saying what is wrong with it."""
    if not isinstance(name, str):
        raise InvalidNameError(f"{what} must be a string, got {type(name).__name__}")
    if not name.strip():
        raise InvalidNameError(f"{what} is empty: a non-empty name is required")
    if len(name) > MAX_NAME_LENGTH:
        raise InvalidNameError(f"{what} {shown(name)} is {len(name)} characters long (at most {MAX_NAME_LENGTH})")
    for position, char in enumerate(name):
        if unicodedata.category(char) in _FORBIDDEN:
            raise InvalidNameError(
                f"{what} {shown(name)} contains the control character U+{ord(char):04X} at position {position}"
            )
    return name


def check_names(names: Iterable[object], what: str = "name") -> list[str]:
    """Every name checked; a name given twice is refused too (DuplicateNameError)."""
    out: list[str] = []
    seen: set[str] = set()
    for name in names:
        check_name(name, what)
        if name in seen:
            raise DuplicateNameError(f"{what} {shown(name)} appears twice in the request")
        seen.add(name)
        out.append(name)
    return out


def frame_name(frame: object, what: str = "frame") -> str:
    """A frame name with one leading slash removed ('' stays '': the planning frame)."""
    if frame == "":
        return ""
    if isinstance(frame, str) and frame.startswith("/"):
        frame = frame[1:]
        if not frame:
            raise InvalidNameError(f"{what} '/' names no frame")
    return check_name(frame, what)
