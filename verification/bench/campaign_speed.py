"""Campaign throughput: one seeded campaign on 1 and 2 local workers and on 2 Ray actors.

Every engine's workers are started (and have built and warmed their planner) before the
clock starts, so the rows compare steady-state throughput; the start-up is reported beside
it. The engines take turns on rounds of the same tasks, so a shared machine's changing load
falls on all of them alike.
Ray's per-task overhead is measured twice: as the median round trip of an empty call to a
warm actor, and as the difference in wall time per task between Ray's two actors and the
two local processes on the same tasks. The runs' records must agree seed for seed (timing
aside): a row whose records differ from the one-worker run's is flagged.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from verification.batch.engine import Engine, EngineKind, make_engine
from verification.batch.ray_actors import RayEngine
from verification.batch.records import TaskRecord, TaskStatus, Verdict
from verification.batch.runner import CampaignWork
from verification.batch.tasks import CampaignSettings, campaign_tasks
from verification.bench.session import BenchSession
from verification.errors import VerificationError

CAMPAIGN_SEED = 8300
CAMPAIGN_NEAR_LIMITS = 0.5
RAY_PINGS = 200


@dataclass(frozen=True)
class CampaignRun:
    """One engine's run: ``tasks`` planned and verified in ``elapsed_s`` after a start-up of
    ``start_up_s`` [s]; ``same_records`` whether they equal the one-worker run's; ``cpu_s``
    the CPU time its workers used meanwhile [s] (None when it cannot be read)."""

    engine: str
    jobs: int
    tasks: int
    start_up_s: float
    elapsed_s: float
    same_records: bool
    refused: int
    violations: int
    crashed: int
    cpu_s: float | None = None

    @property
    def tasks_per_s(self) -> float:
        return self.tasks / self.elapsed_s if self.elapsed_s > 0.0 else float("nan")

    @property
    def cpu_per_task_s(self) -> float | None:
        """The workers' CPU time per task [s]: what the engine costs, whatever share of the
        cores a busy machine gives it."""
        return None if self.cpu_s is None or self.tasks == 0 else self.cpu_s / self.tasks

    @property
    def cpu_share(self) -> float | None:
        """The workers' CPU time per wall second (at most ``jobs``; well below it on a
        machine whose cores are busy with other work)."""
        return None if self.cpu_s is None else self.cpu_s / self.elapsed_s

    def to_dict(self) -> dict:
        return {"engine": self.engine, "jobs": self.jobs, "tasks": self.tasks,
                "start_up_s": self.start_up_s, "elapsed_s": self.elapsed_s,
                "tasks_per_s": self.tasks_per_s, "same_records": self.same_records,
                "refused": self.refused, "violations": self.violations,
                "crashed": self.crashed, "cpu_s": self.cpu_s, "cpu_share": self.cpu_share,
                "cpu_per_task_s": self.cpu_per_task_s}


@dataclass(frozen=True)
class CampaignSpeed:
    """The runs, the 2-over-1 local speed-up and Ray's per-task overhead [s] (None when
    Ray was not run; ``ray_error`` says why)."""

    runs: tuple[CampaignRun, ...]
    ray_round_trip_s: float | None = None
    ray_error: str | None = None

    def run(self, engine: str, jobs: int) -> CampaignRun | None:
        return next((r for r in self.runs if r.engine == engine and r.jobs == jobs), None)

    @property
    def local_speedup(self) -> float | None:
        one, two = self.run("local", 1), self.run("local", 2)
        return None if one is None or two is None else two.tasks_per_s / one.tasks_per_s

    @property
    def ray_overhead_per_task_s(self) -> float | None:
        """Wall time per task on 2 Ray actors minus on 2 local processes."""
        ray, local = self.run("ray", 2), self.run("local", 2)
        if ray is None or local is None:
            return None
        return ray.elapsed_s / ray.tasks - local.elapsed_s / local.tasks

    def to_dict(self) -> dict:
        return {"runs": [r.to_dict() for r in self.runs], "local_speedup": self.local_speedup,
                "ray_round_trip_s": self.ray_round_trip_s,
                "ray_overhead_per_task_s": self.ray_overhead_per_task_s,
                "ray_error": self.ray_error}


# Tasks per round: every engine runs each round's tasks in turn (the order rotating), so a
# change in the machine's background load falls on all of them alike.
ROUND_TASKS = 10
ENGINES = ((EngineKind.LOCAL, 1), (EngineKind.LOCAL, 2), (EngineKind.RAY, 2))


def process_cpu_s(pids: tuple[int, ...]) -> float | None:
    """The CPU time [s] (user + system) the processes have used so far, from Linux's
    /proc (None when any of them cannot be read there: another OS, a remote node)."""
    import os

    ticks = os.sysconf("SC_CLK_TCK")
    total = 0.0
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat") as stream:
                fields = stream.read().rsplit(")", 1)[1].split()
        except OSError:
            return None
        total += (int(fields[11]) + int(fields[12])) / ticks  # utime, stime
    return total if pids else None


def _deterministic(records: list[TaskRecord]) -> dict[int, dict]:
    return {r.seed: r.deterministic_fields() for r in records}


def _start(session: BenchSession, settings: CampaignSettings
           ) -> tuple[dict[str, tuple[Engine, float]], str | None]:
    """Every engine asked for, started and warm, with its start-up time [s]; and why Ray
    is missing, if it is."""
    started: dict[str, tuple[Engine, float]] = {}
    ray_error = None
    for kind, jobs in ENGINES:
        if kind is EngineKind.RAY and not session.config.campaign_ray:
            ray_error = "not asked for (campaign_ray off)"
            continue
        engine = make_engine(kind, jobs)
        try:
            started[f"{kind.value}{jobs}"] = engine, engine.start(CampaignWork(settings))
        except VerificationError as exc:  # Ray is an optional extra: say so in the row
            engine.close()
            if kind is not EngineKind.RAY:
                _close(started)
                raise
            ray_error = str(exc)
        except BaseException:
            engine.close()
            _close(started)
            raise
    return started, ray_error


def _close(engines: dict[str, tuple[Engine, float]]) -> None:
    for engine, _ in engines.values():
        engine.close()


@dataclass
class _Tally:
    """One engine's measured wall time [s], its workers' CPU time [s] (None: unknown) and
    its records, summed over the rounds."""

    elapsed_s: float = 0.0
    cpu_s: float | None = 0.0
    records: list[TaskRecord] = field(default_factory=list)


def _interleaved(engines: dict[str, tuple[Engine, float]], settings: CampaignSettings
                 ) -> dict[str, _Tally]:
    """Each engine's wall and CPU time over every round, and its records."""
    tasks = list(campaign_tasks(settings))
    names = list(engines)
    pids = {name: engines[name][0].worker_pids() for name in names}
    out = {name: _Tally() for name in names}
    for k, first in enumerate(range(0, len(tasks), ROUND_TASKS)):
        chunk = tasks[first:first + ROUND_TASKS]
        for name in names[k % len(names):] + names[:k % len(names)]:
            tally = out[name]
            cpu_before = process_cpu_s(pids[name])
            begin = time.perf_counter()
            tally.records.extend(engines[name][0].results(chunk))
            tally.elapsed_s += time.perf_counter() - begin
            cpu_after = process_cpu_s(pids[name])
            tally.cpu_s = (None if tally.cpu_s is None or cpu_before is None
                           or cpu_after is None else tally.cpu_s + cpu_after - cpu_before)
    return out


def campaign_speed(session: BenchSession) -> CampaignSpeed | None:
    """The campaign rows (None when the config asks for no campaign tasks)."""
    config = session.config
    if config.campaign_tasks == 0:
        return None
    settings = CampaignSettings(tasks=config.campaign_tasks, seed=CAMPAIGN_SEED,
                                near_limits_fraction=CAMPAIGN_NEAR_LIMITS)
    session.say(f"  starting the engines ({', '.join(f'{k.value} x{j}' for k, j in ENGINES)})")
    engines, ray_error = _start(session, settings)
    round_trip = None
    try:
        session.say(f"  {settings.tasks} tasks on each, in rounds of {ROUND_TASKS}")
        measured = _interleaved(engines, settings)
        ray = engines.get("ray2")
        if ray is not None and isinstance(ray[0], RayEngine):
            round_trip = ray[0].round_trip_s(RAY_PINGS)
    finally:
        _close(engines)
    reference = _deterministic(measured["local1"].records)
    runs = []
    for name, tally in measured.items():
        engine, start_up = engines[name]
        statuses = [r.status for r in tally.records]
        runs.append(CampaignRun(
            name.rstrip("0123456789"), engine.jobs, len(tally.records), start_up,
            tally.elapsed_s, _deterministic(tally.records) == reference,
            statuses.count(TaskStatus.REFUSED),
            sum(r.verdict is Verdict.FAIL for r in tally.records),
            statuses.count(TaskStatus.CRASHED), tally.cpu_s))
    return CampaignSpeed(tuple(runs), round_trip, ray_error)
