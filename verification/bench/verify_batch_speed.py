"""Batch verification speed (the ``verify-batch`` rows): a fleet's RTDE logs (10 s at 500 Hz,
:mod:`verification.bench.fleet_logs`) verified as ``ctc verify DIR --jobs N`` does, with
1 and 2 local workers.

Both engines' workers are started (imports, spec and robot model loaded) before the clock,
the start-up reported beside the rows; they take turns on rounds of the same files, so a
shared machine's changing load falls on both alike. As the command without ``--json`` or
``--junit``, workers build each file's line only; its status and line must be the same
with 2 workers as with 1: a row whose outcomes differ is flagged. The CPU time of the
workers is read beside the wall time, so the rows say how much of the cores a busy machine
gave them.
"""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import dataclass, field

from verification.batch.file_results import FileOutcome, FileStatus
from verification.batch.files import FileCheck, FileItem
from verification.batch.local_pool import LocalEngine
from verification.bench.campaign_speed import process_cpu_s
from verification.bench.fleet_logs import LOG_DURATION_S, write_fleet
from verification.bench.session import BenchSession

# Files per round: each engine verifies a round's files in turn, the order alternating.
ROUND_FILES = 10
JOBS = (1, 2)
SPEC = "table2"


@dataclass(frozen=True)
class BatchVerifyRun:
    """``files`` verified by ``jobs`` workers in ``elapsed_s`` after a start-up of
    ``start_up_s`` [s]; ``cpu_s`` the workers' CPU time meanwhile [s] (None: unknown);
    ``passed`` how many passed; ``same_outcomes`` whether every file's outcome equals the
    one-worker run's."""

    jobs: int
    files: int
    start_up_s: float
    elapsed_s: float
    passed: int
    same_outcomes: bool
    cpu_s: float | None = None

    @property
    def files_per_s(self) -> float:
        return self.files / self.elapsed_s if self.elapsed_s > 0.0 else float("nan")

    @property
    def cpu_per_file_s(self) -> float | None:
        return None if self.cpu_s is None or self.files == 0 else self.cpu_s / self.files

    @property
    def cpu_share(self) -> float | None:
        """The workers' CPU time per wall second (at most ``jobs``)."""
        return None if self.cpu_s is None else self.cpu_s / self.elapsed_s

    def to_dict(self) -> dict:
        return {"jobs": self.jobs, "files": self.files, "start_up_s": self.start_up_s,
                "elapsed_s": self.elapsed_s, "files_per_s": self.files_per_s,
                "passed": self.passed, "same_outcomes": self.same_outcomes,
                "cpu_s": self.cpu_s, "cpu_share": self.cpu_share,
                "cpu_per_file_s": self.cpu_per_file_s}


@dataclass(frozen=True)
class BatchVerifySpeed:
    """The runs, the logs' size and the 2-over-1 speed-up (files per second)."""

    runs: tuple[BatchVerifyRun, ...]
    log_duration_s: float
    log_bytes: int

    def run(self, jobs: int) -> BatchVerifyRun | None:
        return next((r for r in self.runs if r.jobs == jobs), None)

    @property
    def speedup(self) -> float | None:
        one, two = self.run(1), self.run(2)
        return None if one is None or two is None else two.files_per_s / one.files_per_s

    def to_dict(self) -> dict:
        return {"runs": [r.to_dict() for r in self.runs], "speedup_2_vs_1": self.speedup,
                "log_duration_s": self.log_duration_s, "log_bytes": self.log_bytes,
                "spec": SPEC}


@dataclass
class _Tally:
    elapsed_s: float = 0.0
    cpu_s: float | None = 0.0
    outcomes: dict[int, FileOutcome] = field(default_factory=dict)


def _comparable(outcome: FileOutcome) -> tuple[str, str]:
    return outcome.status.value, outcome.line


def _interleaved(engines: dict[int, LocalEngine], items: list[FileItem]) -> dict[int, _Tally]:
    """Each engine's wall and CPU time over every round, and its outcomes by file index."""
    out = {jobs: _Tally() for jobs in engines}
    order = list(engines)
    for k, first in enumerate(range(0, len(items), ROUND_FILES)):
        chunk = items[first:first + ROUND_FILES]
        for jobs in order[k % len(order):] + order[:k % len(order)]:
            engine, tally = engines[jobs], out[jobs]
            pids = engine.worker_pids()
            cpu_before = process_cpu_s(pids)
            begin = time.perf_counter()
            tally.outcomes.update((o.index, o) for o in engine.results(chunk))
            tally.elapsed_s += time.perf_counter() - begin
            cpu_after = process_cpu_s(pids)
            tally.cpu_s = (None if tally.cpu_s is None or cpu_before is None
                           or cpu_after is None else tally.cpu_s + cpu_after - cpu_before)
    return out


def batch_verify_speed(session: BenchSession) -> BatchVerifySpeed | None:
    """The ``verify-batch`` rows (None when the config asks for no logs)."""
    count = session.config.verify_batch_logs
    if count == 0:
        return None
    with tempfile.TemporaryDirectory(prefix="ctc-bench-fleet-") as folder:
        session.say(f"  writing {count} RTDE logs of {LOG_DURATION_S:g} s at 500 Hz")
        items = [FileItem(i, p) for i, p in enumerate(write_fleet(folder, count))]
        log_bytes = os.path.getsize(items[0].path)
        engines: dict[int, LocalEngine] = {}
        start_up: dict[int, float] = {}
        try:
            for jobs in JOBS:
                engines[jobs] = LocalEngine(jobs)
                start_up[jobs] = engines[jobs].start(FileCheck(spec=SPEC, json_entries=False,
                                                               junit_suites=False))
            session.say(f"  {count} logs on 1 and 2 workers, in rounds of {ROUND_FILES}")
            measured = _interleaved(engines, items)
        finally:
            for engine in engines.values():
                engine.close()
    reference = {i: _comparable(o) for i, o in measured[JOBS[0]].outcomes.items()}
    runs = tuple(
        BatchVerifyRun(jobs, len(t.outcomes), start_up[jobs], t.elapsed_s,
                       sum(o.status is FileStatus.PASS for o in t.outcomes.values()),
                       {i: _comparable(o) for i, o in t.outcomes.items()} == reference,
                       t.cpu_s)
        for jobs, t in measured.items())
    return BatchVerifySpeed(runs, LOG_DURATION_S, log_bytes)
