"""Verifying many trajectory files: finding them, and checking each on an engine's worker.

Directories are searched recursively for the suffixes the readers know (exact JSON and
CSV / RTDE logs here, the exchange formats' own in :mod:`verification.inputs.exchange`);
a ROS 2 bag folder (one with ``metadata.yaml``) is one input, not searched. Each file
becomes a :class:`FileOutcome`: its reports, or the one-line reason it could not be read.
A file that cannot be read never stops the others. Workers send back text and plain data
only (:mod:`verification.batch.file_results`), never the reports themselves.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ctc.core.spec import ConstraintSpec, load_spec
from ctc.core.waypoints import Waypoints, load_waypoints
from ctc.errors import InputFileError
from ur5e.errors import ToolkitError
from verification.batch.file_results import (
    FileOutcome,
    FileStatus,
    error_outcome,
    outcome_of_reports,
)
from verification.errors import VerificationError
from verification.inputs.exchange import exchange_suffixes, recognised_by_path
from verification.inputs.parts import ReadOptions
from verification.inputs.readers import RtdeSignal, TrajectoryFormat, detect_format, load_parts
from verification.suite import verify

# The readers' own formats: exact JSON, and CSV samples or UR RTDE logs (told by header).
READER_SUFFIXES = (".json", ".csv")
# A bag folder's index: part of the bag, never a trajectory of its own.
BAG_METADATA = "metadata.yaml"


@dataclass(frozen=True)
class FileItem:
    """The ``index``-th file of a batch and its path."""

    index: int
    path: str


def known_suffixes() -> tuple[str, ...]:
    """Every suffix a directory search picks up."""
    return READER_SUFFIXES + exchange_suffixes()


def collect_files(paths: list[str]) -> list[str]:
    """The files (and bag folders) ``paths`` name, directories searched recursively in
    name order, each once; a path that is neither a file nor a directory is kept (it is
    reported unreadable)."""
    suffixes = known_suffixes()
    found: list[str] = []
    for path in paths:
        p = Path(path)
        if not p.is_dir() or recognised_by_path(p) is not None:
            found.append(path)
            continue
        hits: list[str] = []
        for root, dirs, files in os.walk(p):
            here = Path(root)
            bags = [d for d in dirs if recognised_by_path(here / d) is not None]
            hits.extend(str(here / d) for d in bags)
            dirs[:] = sorted(d for d in dirs if d not in bags)
            hits.extend(str(here / f) for f in files
                        if Path(f).suffix.lower() in suffixes and f != BAG_METADATA)
        if not hits:
            raise InputFileError(f"no trajectory files ({', '.join(suffixes)}) in this "
                                 f"directory", path=path)
        found.extend(sorted(hits))
    unique: dict[str, str] = {}
    for path in found:
        unique.setdefault(os.path.realpath(path), path)
    return list(unique.values())


@dataclass(frozen=True)
class FileCheck:
    """How every file of a batch is read and checked (the ``ctc verify`` options).

    ``signal`` applies to RTDE logs and ``topic`` to bags only; the other files ignore them.
    """

    spec: str = "table2"
    tolerance_rel: float | None = None
    file_format: str = TrajectoryFormat.AUTO.value
    signal: str | None = None
    topic: str | None = None
    waypoints: str | None = None
    require_rest: bool = False

    def build(self) -> FileChecker:
        return FileChecker(self)

    def lost(self, item: FileItem, reason: str) -> FileOutcome:
        return error_outcome(item.index, item.path, FileStatus.CRASHED,
                             f"worker lost: {reason}")


class FileChecker:
    """A worker's spec and waypoints, loaded once, and the check of one file."""

    def __init__(self, check: FileCheck) -> None:
        self.check = check
        self.spec: ConstraintSpec = load_spec(check.spec).with_overrides(
            tolerance_rel=check.tolerance_rel)
        self.waypoints: Waypoints | None = (load_waypoints(check.waypoints)
                                            if check.waypoints else None)

    def run(self, item: FileItem) -> FileOutcome:
        """The file's outcome; an unreadable file's or a crash's error, never a raise."""
        try:
            return self._verify(item)
        except ToolkitError as exc:
            return error_outcome(item.index, item.path, FileStatus.UNREADABLE, str(exc))
        except Exception as exc:  # one file's crash must not stop the batch
            return error_outcome(item.index, item.path, FileStatus.CRASHED,
                                 f"{type(exc).__name__}: {exc}")

    def _verify(self, item: FileItem) -> FileOutcome:
        requested = TrajectoryFormat(self.check.file_format)
        fmt = detect_format(item.path) if requested is TrajectoryFormat.AUTO else requested
        signal = RtdeSignal(self.check.signal or RtdeSignal.TARGET.value)
        topic = self.check.topic if fmt is TrajectoryFormat.ROSBAG else None
        parts = load_parts(item.path, fmt, signal,
                           ReadOptions(topic=topic, joint_order=self.spec.joint_names))
        reports = []
        for part in parts:
            try:
                reports.append(verify(part.trajectory, self.spec, waypoints=self.waypoints,
                                      require_rest=self.check.require_rest))
            except VerificationError as exc:  # say which file (and message) does not fit
                where = f"{part.label}: " if part.label else ""
                raise InputFileError(f"{where}{exc}", path=item.path) from exc
        source: dict[str, object] = {"file": item.path, "format": fmt.value}
        if fmt is TrajectoryFormat.RTDE:
            source["signal"] = signal.value
        if parts[0].details.get("topic") is not None:
            source["topic"] = parts[0].details["topic"]
        return outcome_of_reports(item.index, item.path, source, parts, reports)
