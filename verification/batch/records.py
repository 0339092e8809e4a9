"""One campaign task's outcome as a record, and the JSON-lines file that holds them.

Each record is one line of JSON, written whole and flushed, so a killed campaign leaves at
most one partial last line; :func:`repair_tail` drops it before a resumed campaign appends.
Every field but ``solve_time_s`` depends on the task's seed and the campaign's settings
only (:meth:`TaskRecord.deterministic_fields`).
"""

from __future__ import annotations

import json
import os
import signal
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from enum import Enum
from pathlib import Path
from typing import IO

from ctc.errors import InputFileError


class TaskStatus(Enum):
    """What became of a task: planned (then verified), refused by the planner, or crashed."""

    PLANNED = "planned"
    REFUSED = "refused"
    CRASHED = "crashed"


class Verdict(Enum):
    """The exact verification's verdict on a planned task's trajectory."""

    PASS = "pass"
    FAIL = "fail"


@dataclass(frozen=True)
class TaskRecord:
    """A task's outcome.

    ``waypoints_rad`` (N, 6) [rad] as lists; ``duration_s`` and ``verdict`` only when
    planned; ``lower_bound_s`` the rest-to-rest bound of
    :mod:`verification.analysis.lower_bound`; ``worst_margin`` the smallest relative margin
    to any limit (negative: a violation) and ``worst_check`` where it is; ``worst_violation``
    the worst failed check's result; ``reason`` why a task was refused or crashed.
    """

    index: int
    seed: int
    near_limits: bool
    spec: str
    planner: str
    waypoints_rad: list[list[float]]
    status: TaskStatus
    campaign: dict[str, object] = field(default_factory=dict)
    duration_s: float | None = None
    lower_bound_s: float | None = None
    solve_time_s: float | None = None
    verdict: Verdict | None = None
    worst_margin: float | None = None
    worst_check: str | None = None
    worst_violation: dict | None = None
    reason: str | None = None

    def to_dict(self) -> dict[str, object]:
        out = asdict(self)
        out["status"] = self.status.value
        out["verdict"] = None if self.verdict is None else self.verdict.value
        return out

    def to_json_line(self) -> str:
        return json.dumps(self.to_dict(), allow_nan=False) + "\n"

    def deterministic_fields(self) -> dict[str, object]:
        """Every field but the one timing, ``solve_time_s``."""
        out = self.to_dict()
        out.pop("solve_time_s")
        return out

    @staticmethod
    def from_dict(data: dict) -> TaskRecord:
        values = dict(data)
        values["status"] = TaskStatus(values["status"])
        values["verdict"] = None if values.get("verdict") is None else Verdict(values["verdict"])
        return TaskRecord(**values)


def append_record(stream: IO[str], record: TaskRecord) -> None:
    """Write ``record`` as one whole line and flush it to the file; a Ctrl-C arriving
    meanwhile is held until the line is out (it would cut a write in two)."""
    line = record.to_json_line()
    with _interrupts_held():
        stream.write(line)
        stream.flush()


@contextmanager
def _interrupts_held() -> Iterator[None]:
    """SIGINT blocked in this thread for the block (where the platform can), delivered
    after it."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def repair_tail(path: str | Path) -> bool:
    """Drop a partial last line (a campaign killed mid-write); True when one was dropped."""
    with open(path, "rb+") as stream:
        size = stream.seek(0, os.SEEK_END)
        if size == 0:
            return False
        stream.seek(size - 1)
        if stream.read(1) == b"\n":
            return False
        # walk back to the last newline; everything after it is the partial line
        position = size
        while position > 0:
            step = min(4096, position)
            stream.seek(position - step)
            chunk = stream.read(step)
            cut = chunk.rfind(b"\n")
            if cut >= 0:
                stream.truncate(position - step + cut + 1)
                return True
            position -= step
        stream.truncate(0)
        return True


def iter_records(path: str | Path) -> Iterator[dict]:
    """The records of a campaign file, one at a time (memory stays flat).

    A line that is not a JSON object is an :class:`InputFileError` naming its row; call
    :func:`repair_tail` first to drop a partial last line.
    """
    with open(path, encoding="utf-8") as stream:
        for row, line in enumerate(stream, start=1):
            if not line.strip():
                continue
            try:
                data = json.loads(line)
            except json.JSONDecodeError as exc:
                raise InputFileError(f"not a campaign record ({exc.msg})", path=str(path),
                                     row=row) from None
            if not isinstance(data, dict) or "seed" not in data:
                raise InputFileError("not a campaign record (no seed)", path=str(path),
                                     row=row)
            yield data
