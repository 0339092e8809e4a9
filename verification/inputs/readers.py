"""Reading a trajectory file by format: exact JSON, sample CSV, a UR RTDE recorder log, or
one of the formats users exchange (ROS 2 YAML, ROS bags, URScript; registered through
:mod:`verification.inputs.exchange`, read by :func:`load_parts`).

- ``json``: the exact piecewise polynomial (:meth:`JointTrajectory.load_json`).
- ``csv``: ``t,q1..qn`` with optional ``qd1..qdn`` and ``qdd1..qddn`` (s, rad, rad/s,
  rad/s^2), read by :func:`ctc.core.samples.read_samples_csv`.
- ``rtde``: the CSV that Universal Robots' RTDE Python client (``examples/record.py`` with
  ``rtde/csv_writer.py``) writes: one header row of field names, vector fields expanded to
  ``name_0 .. name_5``, values separated by single spaces (commas are accepted too). The
  verified columns are ``timestamp`` [s, controller time] and ``target_q_*``,
  ``target_qd_*``, ``target_qdd_*`` (signal ``target``) or ``actual_q_*``, ``actual_qd_*``
  (signal ``actual``, which has no accelerations: they are estimated). Every other column
  (currents, TCP pose, modes, ...) is ignored.

Errors are :class:`ctc.errors.InputFileError` naming the file, the row (the header is row 1)
and the column.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Literal, overload

import numpy as np

from ctc.core.files import csv_rows
from ctc.core.samples import (
    RECORDED,
    TrajectorySamples,
    parse_numeric_rows,
    samples_from_csv_text,
)
from ctc.core.trajectory import JointTrajectory
from ctc.errors import InputFileError
from verification.inputs.exchange import exchange_format, recognised_by_path, recognised_by_text
from verification.inputs.parts import DEFAULT_READ_OPTIONS, ReadOptions, TrajectoryPart
from verification.inputs.text_files import read_text as _read_text

RTDE_TIME_COLUMN = "timestamp"
RTDE_JOINTS = 6


class TrajectoryFormat(Enum):
    """Trajectory file formats ``ctc verify`` reads (``auto``: by extension and header)."""

    AUTO = "auto"
    JSON = "json"
    CSV = "csv"
    RTDE = "rtde"
    ROS_YAML = "ros-yaml"  # the exchange formats (verification.inputs.exchange)
    ROSBAG = "rosbag"
    URSCRIPT = "urscript"


class RtdeSignal(Enum):
    """Which signal of an RTDE log to verify: the controller's target or the measured one."""

    TARGET = "target"
    ACTUAL = "actual"


def load_trajectory(path: str | Path, file_format: TrajectoryFormat = TrajectoryFormat.AUTO,
                    signal: RtdeSignal = RtdeSignal.TARGET,
                    ) -> JointTrajectory | TrajectorySamples:
    """The trajectory in ``path``: exact (JSON) or samples (CSV, RTDE log, the exchange
    formats when the file holds one trajectory; else see :func:`load_parts`)."""
    parts = load_parts(path, file_format, signal)
    if len(parts) != 1:
        raise InputFileError(f"holds {len(parts)} trajectories (one per message): read "
                             f"them with load_parts", path=str(path))
    return parts[0].trajectory


@dataclass(frozen=True)
class InputText:
    """A trajectory file opened once: its format and, for a text format, the text read
    (None for a bag, which is read by path)."""

    path: str
    format: TrajectoryFormat
    text: str | None

    def parts(self, signal: RtdeSignal = RtdeSignal.TARGET,
              options: ReadOptions = DEFAULT_READ_OPTIONS) -> tuple[TrajectoryPart, ...]:
        """Every trajectory it holds (see :func:`load_parts`)."""
        if self.text is None:
            exchange = exchange_format(self.format.value)
            if exchange is None:
                raise InputFileError("has no text to read", path=self.path)
            return exchange.read(self.path, options)
        return parse_parts(self.text, self.path, self.format, signal, options)


def open_input(path: str | Path, file_format: TrajectoryFormat = TrajectoryFormat.AUTO,
               ) -> InputText:
    """Read ``path`` once (``-``, pipes and FIFOs included) and tell its format: bags by
    path, everything else from the text already read (or as ``file_format`` says)."""
    fmt = file_format
    if fmt is TrajectoryFormat.AUTO:
        by_path = recognised_by_path(path)
        fmt = TrajectoryFormat(by_path) if by_path is not None else fmt
    exchange = exchange_format(fmt.value)
    if exchange is not None and exchange.parse is None:  # a bag: a folder or binary file
        return InputText(str(path), fmt, None)
    text = _read_text(path)
    if fmt is TrajectoryFormat.AUTO:
        fmt = format_of_text(path, text)
    return InputText(str(path), fmt, text)


def load_parts(path: str | Path, file_format: TrajectoryFormat = TrajectoryFormat.AUTO,
               signal: RtdeSignal = RtdeSignal.TARGET, options: ReadOptions = DEFAULT_READ_OPTIONS,
               ) -> tuple[TrajectoryPart, ...]:
    """Every trajectory in ``path``: one for JSON, CSV and RTDE logs; one per message for a
    bag topic or a YAML file of JointTrajectory messages. ``options`` carries the bag topic
    and the spec's joint order (ROS messages are matched to it by name).

    A text file is read once (``-``, pipes and FIFOs included): the format is detected from
    the text already read.
    """
    return open_input(path, file_format).parts(signal, options)


def parse_parts(text: str, source: str, fmt: TrajectoryFormat,
                signal: RtdeSignal = RtdeSignal.TARGET,
                options: ReadOptions = DEFAULT_READ_OPTIONS) -> tuple[TrajectoryPart, ...]:
    """:func:`load_parts` on text already read in a known format (not a bag)."""
    exchange = exchange_format(fmt.value)
    if exchange is not None:
        if exchange.parse is None:
            raise InputFileError(f"a {fmt.value} is not text; give its path", path=source)
        return exchange.parse(text, source, options)
    if fmt is TrajectoryFormat.JSON:
        return (TrajectoryPart(JointTrajectory.from_json_text(text, source)),)
    if fmt is TrajectoryFormat.CSV:
        return (TrajectoryPart(samples_from_csv_text(text, source)),)
    return (TrajectoryPart(rtde_from_text(text, source, signal)),)


def _header_tokens(line: str) -> list[str]:
    return [t.strip() for t in (line.split(",") if "," in line else line.split())]


def detect_format(path: str | Path) -> TrajectoryFormat:
    """JSON by ``.json`` or a leading ``{``; CSV by a first column ``t``; RTDE by a
    ``timestamp`` column or ``target_q_*``/``actual_q_*`` columns; the exchange formats by
    their recognisers (:mod:`verification.inputs.exchange`): bags by path, YAML and
    URScript by suffix or text."""
    by_path = recognised_by_path(path)
    if by_path is not None:
        return TrajectoryFormat(by_path)
    return format_of_text(path, _read_text(path))


def format_of_text(path: str | Path, text: str) -> TrajectoryFormat:
    """:func:`detect_format` from the text already read (and the path's suffix)."""
    if Path(path).suffix.lower() == ".json" or text.lstrip().startswith("{"):
        return TrajectoryFormat.JSON
    by_text = recognised_by_text(text)
    if by_text is not None:
        return TrajectoryFormat(by_text)
    first = _first_line(text)
    tokens = _header_tokens(first)
    if tokens and tokens[0] == "t":
        return TrajectoryFormat.CSV
    if RTDE_TIME_COLUMN in tokens or any(t.startswith(("target_q_", "actual_q_"))
                                         for t in tokens):
        return TrajectoryFormat.RTDE
    shown = " ".join(tokens[:3])[:60]
    raise InputFileError(
        f"unknown format: header starts {shown!r}; expected exact JSON, a CSV with columns "
        f"t,q1.., an RTDE log with a timestamp column, a ROS 2 message as YAML, a ROS bag or "
        f"a URScript servo program (or give --format)",
        path=str(path), row=1)


def _first_line(text: str) -> str:
    """The first non-blank line, without splitting the whole text."""
    start = 0
    while True:
        end = text.find("\n", start)
        line = text[start:] if end < 0 else text[start:end]
        if line.strip() or end < 0:
            return line
        start = end + 1


def _split_commas(line: str) -> list[str]:
    rows = csv_rows(line, "<rtde>")
    return rows[0] if rows else []


def _rtde_lines(text: str) -> tuple[list[str], bool, list[tuple[int, str]]]:
    """Header tokens, whether cells are separated by commas (else by whitespace), and
    (row number, line) of every non-blank data row (the header is row 1)."""
    numbered = [(i + 1, line) for i, line in enumerate(text.splitlines()) if line.strip()]
    header_line = numbered[0][1]
    comma = "," in header_line
    split = _split_commas if comma else str.split
    return [h.strip() for h in split(header_line)], comma, numbered[1:]


# Characters on which str.split or the csv module cut a line otherwise than numpy's parser
# (other whitespace and line breaks, quotes): a log holding any takes the careful path.
_IRREGULAR_CHARACTERS = ("\t", "\r", "\x0b", "\x0c", "\x1c", "\x1d", "\x1e", "\x1f", '"')


def _plain_table(lines: list[str], comma: bool, width: int, used: list[int]) -> np.ndarray | None:
    """The used columns by numpy's C parser when every line is ``width`` plain cells
    (one comma or one space between two) of finite numbers; None otherwise (the careful
    path then names the first bad row or cell). Only the used columns are converted."""
    body = "\n".join(lines)
    if not body.isascii() or any(c in body for c in _IRREGULAR_CHARACTERS):
        return None
    separator = "," if comma else " "
    if not comma and ("  " in body or " \n" in body or "\n " in body
                      or body.startswith(" ") or body.endswith(" ")):
        return None
    if any(line.count(separator) != width - 1 for line in lines):
        return None
    try:
        table = np.loadtxt(lines, dtype=float, delimiter="," if comma else None,
                           comments=None, usecols=used, ndmin=2)
    except ValueError:
        return None
    if table.shape != (len(lines), len(used)) or not np.all(np.isfinite(table)):
        return None
    return table


def _careful_table(lines: list[tuple[int, str]], comma: bool, header: list[str],
                   used: list[int], path: str) -> np.ndarray:
    """The used columns, every row split in Python: a ragged row or a bad cell is an
    :class:`InputFileError` naming its file row (and column)."""
    split = _split_commas if comma else str.split
    rows = [(row, [c.strip() for c in split(line)]) for row, line in lines]
    for row, cells in rows:
        if len(cells) != len(header):
            raise InputFileError(f"expected {len(header)} values, got {len(cells)}", path=path,
                                 row=row)
    return _numeric_table(rows, header, used, path)


@overload
def _vector_columns(header: list[str], name: str, path: str,
                    required: Literal[True]) -> list[int]: ...


@overload
def _vector_columns(header: list[str], name: str, path: str,
                    required: bool) -> list[int] | None: ...


def _vector_columns(header: list[str], name: str, path: str,
                    required: bool) -> list[int] | None:
    """Indices of ``name_0 .. name_5``; None when absent and not required."""
    index = {h: k for k, h in enumerate(header)}
    present = [f"{name}_{i}" for i in range(RTDE_JOINTS) if f"{name}_{i}" in index]
    if not present:
        if required:
            raise InputFileError(f"no column {name}_0..{name}_{RTDE_JOINTS - 1} (needed for "
                                 f"this signal)", path=path, row=1, column=f"{name}_0")
        return None
    missing = [f"{name}_{i}" for i in range(RTDE_JOINTS) if f"{name}_{i}" not in index]
    if missing:
        raise InputFileError(
            f"{len(present)} of {RTDE_JOINTS} joint columns of {name!r}: a UR log has "
            f"{name}_0..{name}_{RTDE_JOINTS - 1}", path=path, row=1, column=missing[0])
    return [index[c] for c in (f"{name}_{i}" for i in range(RTDE_JOINTS))]


def read_rtde_csv(path: str | Path, signal: RtdeSignal = RtdeSignal.TARGET) -> TrajectorySamples:
    """Samples of one signal of a UR RTDE recorder log (see the module docstring)."""
    return rtde_from_text(_read_text(path), str(path), signal)


def rtde_from_text(text: str, source: str, signal: RtdeSignal = RtdeSignal.TARGET,
                   ) -> TrajectorySamples:
    """:func:`read_rtde_csv` on text already read (``source`` names it in errors)."""
    p = source
    header, comma, lines = _rtde_lines(text)
    if RTDE_TIME_COLUMN not in header:
        raise InputFileError(f"no {RTDE_TIME_COLUMN!r} column (an RTDE log records it as "
                             f"the field 'timestamp')", path=p, row=1)
    repeated = sorted({h for h in header if header.count(h) > 1})
    if repeated:
        raise InputFileError("repeated column", path=p, row=1, column=repeated[0])
    prefix = signal.value
    q_cols = _vector_columns(header, f"{prefix}_q", p, required=True)
    qd_cols = _vector_columns(header, f"{prefix}_qd", p, required=False)
    qdd_cols = (_vector_columns(header, f"{prefix}_qdd", p, required=False)
                if signal is RtdeSignal.TARGET else None)
    if len(lines) < 2:
        raise InputFileError(f"need at least two data rows, got {len(lines)}", path=p)
    used = [header.index(RTDE_TIME_COLUMN), *q_cols, *(qd_cols or []), *(qdd_cols or [])]
    table = _plain_table([line for _, line in lines], comma, len(header), used)
    if table is None:
        table = _careful_table(lines, comma, header, used, p)
    t = table[:, 0]
    _check_time(t, lines, p)
    n = RTDE_JOINTS
    qd = table[:, 1 + n:1 + 2 * n] if qd_cols else None
    start = 1 + (2 if qd_cols else 1) * n
    qdd = table[:, start:start + n] if qdd_cols else None
    sources = {}
    if qd is not None:
        sources["velocity"] = RECORDED
    if qdd is not None:
        sources["acceleration"] = RECORDED
    return TrajectorySamples(t, table[:, 1:1 + n], qd, qdd, (), sources)


def _numeric_table(rows: list[tuple[int, list[str]]], header: list[str], used: list[int],
                   path: str) -> np.ndarray:
    """The used columns as floats; a bad cell names its file row and column."""
    cells = [[r[c] for c in used] for _, r in rows]
    try:
        table = np.array(cells, dtype=float)
        if np.all(np.isfinite(table)):
            return table
    except ValueError:
        pass
    # the slow path finds the offending cell and reports it by its file row
    names = [header[c] for c in used]
    return np.vstack([parse_numeric_rows([values], names, path, first_row=row)
                      for (row, _), values in zip(rows, cells)])


def _check_time(t: np.ndarray, rows: list[tuple[int, str]], path: str) -> None:
    """Time stamps increase strictly; the error names the file row (blank lines skipped)."""
    steps = np.diff(t)
    if np.all(steps > 0.0):
        return
    bad = int(np.flatnonzero(steps <= 0.0)[0]) + 1
    kind = "repeated" if steps[bad - 1] == 0.0 else "decreasing"
    raise InputFileError(f"{kind} time stamp {t[bad]!r} after {t[bad - 1]!r}", path=path,
                         row=rows[bad][0], column=RTDE_TIME_COLUMN)
