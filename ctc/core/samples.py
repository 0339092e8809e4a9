"""Sampled joint trajectories: what a CSV file or a robot log holds.

Samples are not the exact trajectory: between sample instants nothing is known, and
derivatives that were not recorded are estimates. :class:`TrajectorySamples` says which
(``derivative_sources``), so a check can report that its verdict rests on an estimate.
"""

from __future__ import annotations

import io
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ctc.core.files import csv_rows, iter_csv_rows, read_text_file, write_text_atomic
from ctc.errors import InputFileError, TrajectoryError

EXACT = "exact"
RECORDED = "recorded"
CENTRAL_DIFFERENCE = "estimate: central finite difference of the samples"
# Beyond this magnitude a sample (time [s], position [rad] or a derivative) is no motion of
# any arm: it is refused as too large to evaluate, before squares and products in the
# dynamics overflow.
MAX_MAGNITUDE = 1e12
# Lines parsed per block of the fast CSV path: bounds the memory beyond the table itself.
_CSV_BLOCK_LINES = 65_536


@dataclass(frozen=True, eq=False)
class TrajectorySamples:
    """Samples at instants ``time_s`` (K,) [s], strictly increasing.

    ``position_rad`` (K, n); ``velocity_rad_s`` and ``acceleration_rad_s2`` (K, n) or None
    when not recorded; ``derivative_sources`` maps "velocity"/"acceleration" to where the
    values came from (exact, recorded, or an estimate).
    """

    time_s: np.ndarray
    position_rad: np.ndarray
    velocity_rad_s: np.ndarray | None = None
    acceleration_rad_s2: np.ndarray | None = None
    joint_names: tuple[str, ...] = ()
    derivative_sources: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.array(self.time_s, dtype=float).reshape(-1)
        q = np.array(self.position_rad, dtype=float)
        if q.ndim != 2 or q.shape[0] != t.size:
            raise TrajectoryError(
                f"position must be (K={t.size}, n), got {q.shape}", value=q.shape)
        if t.size < 2:
            raise TrajectoryError(f"need at least two samples, got {t.size}", value=t.size)
        if np.any(np.diff(t) <= 0.0):
            bad = int(np.flatnonzero(np.diff(t) <= 0.0)[0])
            raise TrajectoryError(
                f"time must increase strictly: sample {bad + 1} at {t[bad + 1]!r} s after "
                f"{t[bad]!r} s", value=bad + 1)
        _check_magnitudes("time", t[:, None])
        _check_magnitudes("position", q)
        names = tuple(self.joint_names) or tuple(f"q{i + 1}" for i in range(q.shape[1]))
        if len(names) != q.shape[1]:
            raise TrajectoryError(f"{len(names)} joint names for {q.shape[1]} joints",
                                  value=names)
        object.__setattr__(self, "time_s", _frozen(t))
        object.__setattr__(self, "position_rad", _frozen(q))
        for name in ("velocity_rad_s", "acceleration_rad_s2"):
            value = getattr(self, name)
            if value is not None:
                arr = np.array(value, dtype=float)
                if arr.shape != q.shape:
                    raise TrajectoryError(f"{name} must be {q.shape}, got {arr.shape}",
                                          value=arr.shape)
                _check_magnitudes(name.split("_")[0], arr)
                object.__setattr__(self, name, _frozen(arr))
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "derivative_sources",
                           MappingProxyType(dict(self.derivative_sources)))

    @property
    def num_joints(self) -> int:
        return int(self.position_rad.shape[1])

    @property
    def num_samples(self) -> int:
        return int(self.time_s.size)

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    def __repr__(self) -> str:
        return (f"TrajectorySamples(samples={self.num_samples}, joints={self.num_joints}, "
                f"duration_s={self.duration_s:.6f}, "
                f"derivatives={dict(self.derivative_sources)})")

    def with_estimated_derivatives(self) -> TrajectorySamples:
        """Fill missing velocity/acceleration by central differences (second order).

        Non-uniform spacing is handled by ``numpy.gradient``; the sources say "estimate".
        """
        sources = dict(self.derivative_sources)
        qd = self.velocity_rad_s
        if qd is None:
            qd = np.gradient(self.position_rad, self.time_s, axis=0, edge_order=2)
            sources["velocity"] = CENTRAL_DIFFERENCE
        qdd = self.acceleration_rad_s2
        if qdd is None:
            qdd = np.gradient(qd, self.time_s, axis=0, edge_order=2)
            sources["acceleration"] = CENTRAL_DIFFERENCE
        return TrajectorySamples(self.time_s, self.position_rad, qd, qdd, self.joint_names,
                                 sources)

    def to_csv_text(self) -> str:
        """CSV with header ``t,q1..qn[,qd1..qdn][,qdd1..qddn]`` (s, rad, rad/s, rad/s^2)."""
        n = self.num_joints
        header = ["t"] + [f"q{i + 1}" for i in range(n)]
        blocks = [self.time_s[:, None], self.position_rad]
        if self.velocity_rad_s is not None:
            header += [f"qd{i + 1}" for i in range(n)]
            blocks.append(self.velocity_rad_s)
        if self.acceleration_rad_s2 is not None:
            header += [f"qdd{i + 1}" for i in range(n)]
            blocks.append(self.acceleration_rad_s2)
        table = np.hstack(blocks)
        buffer = io.StringIO()
        buffer.write(",".join(header) + "\n")
        for row in table:
            buffer.write(",".join(repr(float(x)) for x in row) + "\n")
        return buffer.getvalue()

    def save_csv(self, path: str | Path) -> None:
        """Write the CSV form (whole or not at all)."""
        write_text_atomic(path, self.to_csv_text())


def _check_magnitudes(what: str, values: np.ndarray) -> None:
    """Every value finite and within :data:`MAX_MAGNITUDE`; the error names the sample."""
    bad = ~(np.abs(values) <= MAX_MAGNITUDE)  # NaN fails the comparison too
    if np.any(bad):
        k, j = (int(x[0]) for x in np.nonzero(bad))
        raise TrajectoryError(f"{what} of sample {k}, joint {j + 1} is {values[k, j]!r}: "
                              f"not finite or beyond {MAX_MAGNITUDE:g} (too large to "
                              f"evaluate)", value=float(values[k, j]))


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr.flags.writeable = False
    return arr


def _column_groups(header: list[str], path: str) -> tuple[list[int], list[int], list[int]]:
    """Column indices of q1..qn, qd1..qdn, qdd1..qddn; errors name the offending column."""
    names = [h.strip() for h in header]
    if not names or names[0] != "t":
        raise InputFileError("first column must be 't' (time in s)", path=path, row=1,
                             column=names[0] if names else None)
    groups: dict[str, dict[int, int]] = {"q": {}, "qd": {}, "qdd": {}}
    for col, name in enumerate(names[1:], start=1):
        prefix = name.rstrip("0123456789")
        digits = name[len(prefix):]
        if prefix not in groups or not digits:
            raise InputFileError("unknown column (expected q<i>, qd<i> or qdd<i>)", path=path,
                                 row=1, column=name)
        if int(digits) in groups[prefix]:
            raise InputFileError("repeated column", path=path, row=1, column=name)
        groups[prefix][int(digits)] = col
    n = len(groups["q"])
    if n == 0:
        raise InputFileError("no position columns q1..qn", path=path, row=1)
    out = []
    for prefix in ("q", "qd", "qdd"):
        found = groups[prefix]
        if found and sorted(found) != list(range(1, n + 1)):
            raise InputFileError(
                f"{prefix} columns must be {prefix}1..{prefix}{n} to match q1..q{n}, "
                f"got {sorted(found)}", path=path, row=1)
        out.append([found[i] for i in range(1, n + 1)] if found else [])
    return out[0], out[1], out[2]


def parse_numeric_rows(rows: list[list[str]], header: list[str], path: str,
                       first_row: int) -> np.ndarray:
    """Rows of text to a float table; a non-number, NaN or inf names its row and column."""
    width = len(header)
    table = np.empty((len(rows), width))
    for r, row in enumerate(rows):
        if len(row) != width:
            raise InputFileError(f"expected {width} values, got {len(row)}", path=path,
                                 row=first_row + r)
        for c, cell in enumerate(row):
            try:
                value = float(cell)
            except ValueError:
                raise InputFileError(f"not a number: {cell.strip()!r}", path=path,
                                     row=first_row + r, column=header[c].strip()) from None
            if not np.isfinite(value):
                raise InputFileError(f"value is {cell.strip()} (must be finite)", path=path,
                                     row=first_row + r, column=header[c].strip())
            if abs(value) > MAX_MAGNITUDE:
                raise InputFileError(f"value {cell.strip()} is beyond {MAX_MAGNITUDE:g} (too "
                                     f"large to evaluate)", path=path, row=first_row + r,
                                     column=header[c].strip())
            table[r, c] = value
    return table


def check_time_column(t: np.ndarray, path: str, first_row: int, column: str) -> None:
    """Time stamps must increase strictly; the error names the first offending row."""
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        bad = int(np.flatnonzero(steps <= 0.0)[0]) + 1
        kind = "repeated" if steps[bad - 1] == 0.0 else "decreasing"
        raise InputFileError(f"{kind} time stamp {t[bad]!r} after {t[bad - 1]!r}", path=path,
                             row=first_row + bad, column=column)


def _header_end(text: str) -> int:
    """The offset just past the first non-blank line (the header)."""
    start = 0
    while True:
        end = text.find("\n", start)
        line = text[start:] if end < 0 else text[start:end]
        if line.strip() or end < 0:
            return len(text) if end < 0 else end + 1
        start = end + 1


def _count_rows(text: str, start: int, at_most: int) -> int:
    """Non-blank lines from ``start``, counted up to ``at_most``."""
    count = 0
    while start < len(text) and count < at_most:
        end = text.find("\n", start)
        end = len(text) if end < 0 else end
        count += bool(text[start:end].strip())
        start = end + 1
    return count


def _line_blocks(text: str, start: int) -> Iterator[list[str]]:
    """The lines of ``text`` from ``start`` in blocks of about :data:`_CSV_BLOCK_LINES`."""
    while start < len(text):
        end = start
        for _ in range(_CSV_BLOCK_LINES):
            end = text.find("\n", end) + 1
            if end == 0:
                end = len(text)
                break
        yield text[start:end].splitlines()
        start = end


def _fast_table(text: str, start: int, width: int) -> np.ndarray | None:
    """The numeric table below the header by numpy's C parser, or None when any line is
    not plain numbers of ``width`` columns (the careful path then says where)."""
    rows = text.count("\n", start) + 1
    table = np.empty((rows, width))
    filled = 0
    try:
        for lines in _line_blocks(text, start):
            block = np.loadtxt(lines, delimiter=",", ndmin=2, comments=None, quotechar='"')
            if block.size == 0:
                continue
            if block.shape[1] != width:
                return None
            table[filled:filled + block.shape[0]] = block
            filled += block.shape[0]
    except ValueError:
        return None
    table = table[:filled]
    if not np.all(np.abs(table) <= MAX_MAGNITUDE):
        return None
    return table


def _careful_table(text: str, start: int, header: list[str], path: str) -> np.ndarray:
    """Row by row (blank rows skipped, row numbers counting the header as row 1): the first
    bad cell or ragged row is an :class:`InputFileError` naming its row and column."""
    blocks = []
    pending: list[list[str]] = []
    row = 2
    for cells in iter_csv_rows(text[start:], path, first_row=2):
        if not any(c.strip() for c in cells):
            continue
        pending.append(cells)
        if len(pending) == _CSV_BLOCK_LINES:
            blocks.append(parse_numeric_rows(pending, header, path, first_row=row))
            row += len(pending)
            pending = []
    if pending:
        blocks.append(parse_numeric_rows(pending, header, path, first_row=row))
    return np.vstack(blocks) if blocks else np.empty((0, len(header)))


def csv_header(text: str, path: str) -> tuple[list[str], int]:
    """The header cells of a CSV text and the offset where its rows begin."""
    if not text.strip():
        raise InputFileError("file is empty", path=path)
    start = _header_end(text)
    rows = csv_rows(text[:start], path)
    return (rows[0] if rows else []), start


def csv_body(text: str, start: int, header: list[str], path: str) -> np.ndarray:
    """The numeric rows of a CSV text below its header; time and memory linear in its size.

    Plain numeric rows take numpy's C parser block by block; anything else (a text cell,
    a ragged row, NaN, a value beyond :data:`MAX_MAGNITUDE`) the careful path, which names
    the file, row and column of the first bad cell.
    """
    table = _fast_table(text, start, len(header))
    return _careful_table(text, start, header, path) if table is None else table


def samples_from_csv_text(text: str, source: str = "<csv>") -> TrajectorySamples:
    """:func:`read_samples_csv` on text already read (``source`` names it in errors)."""
    header, start = csv_header(text, source)
    q_cols, qd_cols, qdd_cols = _column_groups(header, source)
    rows = _count_rows(text, start, at_most=2)
    if rows < 2:
        raise InputFileError(f"need at least two data rows, got {rows}", path=source)
    table = csv_body(text, start, header, source)
    if table.shape[0] < 2:
        raise InputFileError(f"need at least two data rows, got {table.shape[0]}", path=source)
    check_time_column(table[:, 0], source, first_row=2, column="t")
    sources = {}
    qd = table[:, qd_cols] if qd_cols else None
    qdd = table[:, qdd_cols] if qdd_cols else None
    if qd is not None:
        sources["velocity"] = RECORDED
    if qdd is not None:
        sources["acceleration"] = RECORDED
    return TrajectorySamples(table[:, 0], table[:, q_cols], qd, qdd, (), sources)


def read_samples_csv(path: str | Path) -> TrajectorySamples:
    """Read ``t,q1..qn`` with optional ``qd*``/``qdd*`` columns (s, rad, rad/s, rad/s^2).

    Row numbers in errors count the header as row 1 (blank rows are skipped). ``-`` is
    standard input.
    """
    return samples_from_csv_text(read_text_file(path), str(path))
