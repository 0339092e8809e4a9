"""What one plan computes more than once about the same path, kept by the path's content.

The improved CTC meets the same geometric path several times in one plan: the search
rebuilds a candidate's path from its durations and velocities each time it judges it (first
under the kinematic limits, then with torque), and the winner is checked against the
position range and retimed again on the fine grid. Paths rebuilt from the same numbers are
equal bit for bit, so their arc length table, their grid geometry and their range excess
are looked up here by the path's bytes (breaks and coefficients) instead of computed again;
a different path, however close, is a different key, so every result is the one a fresh
computation gives. The reference paths themselves are kept by the numbers they are built
from (:meth:`PathMemo.keyed`), so a candidate judged twice is built once. Stored arrays
are read-only: a caller that tried to change one would raise instead of corrupting a later
lookup.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import TypeVar

import numpy as np

from ctc.core.path import ArcLength, JointPath

T = TypeVar("T")
MEMO_ENTRIES = 256  # entries kept before the memo starts afresh (bounded memory)


def path_key(path: JointPath) -> tuple[bytes, tuple[int, ...], bytes, bytes]:
    """The path's content as a dictionary key: breaks, coefficient shape and bytes, and
    the waypoint coordinates (two paths with equal keys evaluate identically)."""
    return (np.ascontiguousarray(path.breaks).tobytes(), path.coefficients.shape,
            np.ascontiguousarray(path.coefficients).tobytes(),
            np.ascontiguousarray(path.waypoint_s).tobytes())


def _frozen(value: T) -> T:
    """``value`` with every numpy array in it (or in a tuple of it) made read-only."""
    items = value if isinstance(value, tuple) else (value,)
    for item in items:
        if isinstance(item, np.ndarray):
            item.flags.writeable = False
    return value


class PathMemo:
    """Results per path content for one plan (or one caller's sequence of plans)."""

    def __init__(self, max_entries: int = MEMO_ENTRIES) -> None:
        self._store: dict[tuple[str, Hashable], object] = {}
        self._max_entries = max_entries
        self.hits = 0
        self.misses = 0

    def get(self, kind: str, path: JointPath, extra: Hashable, compute: Callable[[], T]) -> T:
        """The ``kind`` result for ``path`` (and ``extra``, the other inputs), computed by
        ``compute`` the first time."""
        return self.keyed(kind, (path_key(path), extra), compute)

    def keyed(self, kind: str, key: Hashable, compute: Callable[[], T]) -> T:
        """The ``kind`` result for inputs ``key`` (their exact content, e.g. bytes),
        computed by ``compute`` the first time (e.g. a path built from numbers)."""
        full = (kind, key)
        if full in self._store:
            self.hits += 1
            return self._store[full]  # type: ignore[return-value]
        self.misses += 1
        if len(self._store) >= self._max_entries:
            self._store.clear()
        value = _frozen(compute())
        self._store[full] = value
        return value

    def arc_length(self, path: JointPath) -> ArcLength:
        """The path's arc length table (:class:`ArcLength`), built once per path content."""
        return self.get("arc", path, None, lambda: ArcLength(path))


__all__ = ["MEMO_ENTRIES", "PathMemo", "path_key"]
