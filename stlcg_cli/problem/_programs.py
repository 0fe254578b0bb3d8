"""Compiled programs kept for the life of the process, so that planning the same mission again
(a benchmark's seeds, a library caller's loop, the judge after the planner) neither retraces
nor recompiles.

Entries are keyed by the identity of the object they were built from (a ``Mission`` or a
``Problem``) plus the settings that shape the program, and hold that object, so an id is never
reused while its entry lives. The cache is small (``LIMIT`` entries, least recently used
dropped first): a program is a few megabytes.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

T = TypeVar("T")

#: Entries kept at most.
LIMIT = 32

_ENTRIES: OrderedDict[tuple[Hashable, ...], tuple[object, Any]] = OrderedDict()
#: Guards ``_ENTRIES``: the planner builds two programs at once on two threads. A build itself
#: runs outside it, so the two compile concurrently.
_LOCK = threading.Lock()


def kept(owner: object, key: tuple[Hashable, ...], build: Callable[[], T]) -> T:
    """``build()``'s value for (``owner``, ``key``): built on the first call, then kept."""
    full = (id(owner), *key)
    with _LOCK:
        hit = _ENTRIES.get(full)
        if hit is not None and hit[0] is owner:
            _ENTRIES.move_to_end(full)
            value: T = hit[1]
            return value
    value = build()
    with _LOCK:
        _ENTRIES[full] = (owner, value)
        while len(_ENTRIES) > LIMIT:
            _ENTRIES.popitem(last=False)
    return value


def forget() -> None:
    """Drop every kept program (tests; a caller that wants its memory back)."""
    with _LOCK:
        _ENTRIES.clear()
