"""Errors of the planning layer; all derive from the toolkit root :class:`ToolkitError`.

Each carries the offending value and, where there is one, the key, index or location, so a
caller can act on it and the command line can print one line that says what and where.
"""

from __future__ import annotations

from ur5e.errors import ToolkitError


class SpecError(ToolkitError):
    """A constraint specification is invalid: names the key and the joint index."""

    def __init__(self, message: str, *, key: str, index: int | None = None,
                 value: object = None) -> None:
        where = key if index is None else f"{key}[{index}]"
        super().__init__(f"spec {where}: {message}")
        self.key = key
        self.index = index
        self.value = value


class InputFileError(ToolkitError):
    """A file cannot be read or holds invalid data: names file, row and column."""

    def __init__(self, message: str, *, path: str, row: int | None = None,
                 column: str | None = None) -> None:
        where = path
        if row is not None:
            where += f", row {row}"
        if column is not None:
            where += f", column {column!r}"
        super().__init__(f"{where}: {message}")
        self.path = path
        self.row = row
        self.column = column
        self.reason = message


class TrajectoryError(ToolkitError):
    """A trajectory is malformed or was queried outside its domain."""

    def __init__(self, message: str, *, value: object = None) -> None:
        super().__init__(message)
        self.value = value


class WaypointError(ToolkitError):
    """A waypoint set cannot be planned through (out of range, too few, zero motion)."""

    def __init__(self, message: str, *, index: int | None = None, joint: int | None = None,
                 value: float | None = None, limit: float | None = None) -> None:
        super().__init__(message)
        self.index = index
        self.joint = joint
        self.value = value
        self.limit = limit


class ProblemError(ToolkitError):
    """A planning problem is inconsistent (boundary state, joint count, spec mismatch)."""

    def __init__(self, message: str, *, name: str, joint: int | None = None,
                 value: object = None, limit: object = None) -> None:
        super().__init__(message)
        self.name = name
        self.joint = joint
        self.value = value
        self.limit = limit
