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
from ctc.core.trajectory import JointTrajectory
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
from verification.inputs.parts import ReadOptions, TrajectoryPart
from verification.inputs.readers import RtdeSignal, TrajectoryFormat, open_input
from verification.suite import VerificationReport, verify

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
    ``json_entries`` and ``junit_suites``: whether each outcome carries its ``--json`` entry
    and its JUnit testsuite (building them costs a few percent of a log's check; off when
    the command writes neither).
    """

    spec: str = "table2"
    tolerance_rel: float | None = None
    file_format: str = TrajectoryFormat.AUTO.value
    signal: str | None = None
    topic: str | None = None
    waypoints: str | None = None
    require_rest: bool = False
    json_entries: bool = True
    junit_suites: bool = True

    def build(self) -> FileChecker:
        return FileChecker(self)

    def lost(self, item: FileItem, reason: str) -> FileOutcome:
        return error_outcome(item.index, item.path, FileStatus.CRASHED,
                             f"worker lost: {reason}")


@dataclass(frozen=True, eq=False)
class VerifiedFile:
    """One file read and verified: ``source`` what was read (file, format, and the RTDE
    signal or the bag topic), each trajectory ``parts[k]`` and its ``reports[k]``."""

    source: dict[str, object]
    parts: tuple[TrajectoryPart, ...]
    reports: tuple[VerificationReport, ...]


class FileChecker:
    """A worker's spec, waypoints and robot model, loaded once, and the check of one file:
    the one implementation behind ``ctc verify FILE`` and ``ctc verify PATH... --jobs N``."""

    def __init__(self, check: FileCheck) -> None:
        self.check = check
        self.spec: ConstraintSpec = load_spec(check.spec).with_overrides(
            tolerance_rel=check.tolerance_rel)
        self.waypoints: Waypoints | None = (load_waypoints(check.waypoints)
                                            if check.waypoints else None)
        self._model: object | None = None

    def _robot_model(self) -> object | None:
        """The UR5e with the spec's payload when the spec limits torque (built on first use,
        then reused: building a plant costs tens of ms per file)."""
        if self.spec.torque_max_Nm is None:
            return None
        if self._model is None:
            from ur5e.model import load_model

            self._model = load_model(self.spec.payload_kg)
        return self._model

    def run(self, item: FileItem) -> FileOutcome:
        """The file's outcome; an unreadable file's or a crash's error, never a raise."""
        try:
            verified = self.verify_file(item.path)
        except ToolkitError as exc:
            return error_outcome(item.index, item.path, FileStatus.UNREADABLE, str(exc))
        except Exception as exc:  # one file's crash must not stop the batch
            return error_outcome(item.index, item.path, FileStatus.CRASHED,
                                 f"{type(exc).__name__}: {exc}")
        return outcome_of_reports(item.index, item.path, verified.source, verified.parts,
                                  verified.reports, with_document=self.check.json_entries,
                                  with_junit=self.check.junit_suites)

    def verify_file(self, path: str, *, strict_options: bool = False) -> VerifiedFile:
        """Read ``path`` once (``-``, pipes and FIFOs too) and verify every trajectory in it.

        ``strict_options``: ``signal`` on a file that is not an RTDE log, or ``topic`` on
        one that is not a bag, is an error (one file named by the user); otherwise they
        apply to the files they fit (a batch of mixed files).
        """
        opened = open_input(path, TrajectoryFormat(self.check.file_format))
        fmt = opened.format
        if strict_options:
            _require_option_fits(self.check.signal, "--signal", "RTDE logs",
                                 fmt is TrajectoryFormat.RTDE, fmt, path)
            _require_option_fits(self.check.topic, "--topic", "ROS bags",
                                 fmt is TrajectoryFormat.ROSBAG, fmt, path)
        signal = RtdeSignal(self.check.signal or RtdeSignal.TARGET.value)
        topic = self.check.topic if fmt is TrajectoryFormat.ROSBAG else None
        parts = opened.parts(signal, ReadOptions(topic=topic,
                                                 joint_order=self.spec.joint_names))
        del opened  # its text is as large as the file: free it before the checks run
        reports = tuple(self._verify_part(part, path) for part in parts)
        source: dict[str, object] = {"file": path, "format": fmt.value}
        if fmt is TrajectoryFormat.RTDE:
            source["signal"] = signal.value
        if parts[0].details.get("topic") is not None:
            source["topic"] = parts[0].details["topic"]
        return VerifiedFile(source, tuple(parts), reports)

    def _verify_part(self, part: TrajectoryPart, path: str) -> VerificationReport:
        try:
            # samples need no Drake model (the sampled torque check is vectorised)
            model = (self._robot_model() if isinstance(part.trajectory, JointTrajectory)
                     else None)
            return verify(part.trajectory, self.spec, waypoints=self.waypoints,
                          require_rest=self.check.require_rest, model=model)
        except VerificationError as exc:  # say which file (and message) does not fit
            where = f"{part.label}: " if part.label else ""
            raise InputFileError(f"{where}{exc}", path=path) from exc


def _require_option_fits(value: str | None, flag: str, kind: str, fits: bool,
                         fmt: TrajectoryFormat, path: str) -> None:
    if value is not None and not fits:
        raise InputFileError(f"{flag} applies to {kind} only; this file is read as "
                             f"{fmt.value}", path=path)
