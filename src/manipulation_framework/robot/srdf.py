"""SRDF files: the link pairs they disable collision checking for (`<disable_collisions>`)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from ..model.errors import ConfigError


def disabled_pairs(path: str | Path, where: str = "") -> set[tuple[str, str]]:
    """The (link1, link2) pairs of an SRDF's `<disable_collisions>` elements; ConfigError names
    `where` (default: the file) and what is wrong."""
    where = where or str(path)
    try:
        root = ET.fromstring(Path(path).read_text())
    except OSError as exc:
        raise ConfigError(f"{where}: cannot read the SRDF: {exc.strerror}") from None
    except ET.ParseError as exc:
        raise ConfigError(f"{where}: malformed SRDF XML: {exc}") from None
    pairs = set()
    for i, element in enumerate(root.iter("disable_collisions")):
        a, b = element.get("link1"), element.get("link2")
        if not a or not b:
            raise ConfigError(f"{where}: disable_collisions #{i}: link1 and link2 are required")
        pairs.add((a, b))
    return pairs
