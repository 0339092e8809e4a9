"""Campaign throughput: one seeded campaign on 1 and 2 local workers and on 2 Ray actors.

Each run's workers are started (and have built and warmed their planner) before the clock
starts, so the rows compare steady-state throughput; the start-up is reported beside it.
Ray's per-task overhead is measured twice: as the median round trip of an empty call to a
warm actor, and as the difference in wall time per task between Ray's two actors and the
two local processes on the same tasks. The runs' records must agree seed for seed (timing
aside): a row whose records differ from the one-worker run's is flagged.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

from verification.batch.campaign import run_campaign
from verification.batch.engine import Engine, EngineKind, make_engine
from verification.batch.ray_actors import RayEngine
from verification.batch.records import iter_records
from verification.batch.tasks import CampaignSettings
from verification.bench.session import BenchSession
from verification.errors import VerificationError

CAMPAIGN_SEED = 8300
CAMPAIGN_NEAR_LIMITS = 0.5
RAY_PINGS = 200


@dataclass(frozen=True)
class CampaignRun:
    """One engine's run: ``tasks`` planned and verified in ``elapsed_s`` after a start-up of
    ``start_up_s`` [s]; ``same_records`` whether they equal the one-worker run's."""

    engine: str
    jobs: int
    tasks: int
    start_up_s: float
    elapsed_s: float
    same_records: bool
    refused: int
    violations: int
    crashed: int

    @property
    def tasks_per_s(self) -> float:
        return self.tasks / self.elapsed_s if self.elapsed_s > 0.0 else float("nan")

    def to_dict(self) -> dict:
        return {"engine": self.engine, "jobs": self.jobs, "tasks": self.tasks,
                "start_up_s": self.start_up_s, "elapsed_s": self.elapsed_s,
                "tasks_per_s": self.tasks_per_s, "same_records": self.same_records,
                "refused": self.refused, "violations": self.violations,
                "crashed": self.crashed}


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


def _records(path: Path) -> dict[int, dict]:
    return {r["seed"]: {k: v for k, v in r.items() if k != "solve_time_s"}
            for r in iter_records(path)}


def _timed_run(settings: CampaignSettings, engine: Engine, name: str, out: Path,
               reference: dict[int, dict] | None) -> tuple[CampaignRun, dict[int, dict]]:
    outcome = run_campaign(settings, out, engine)
    records = _records(out)
    t = outcome.tally
    return CampaignRun(name, engine.jobs, outcome.ran, outcome.start_up_s, outcome.elapsed_s,
                       reference is None or records == reference, t.refused, t.violations,
                       t.crashed), records


def campaign_speed(session: BenchSession) -> CampaignSpeed | None:
    """The campaign rows (None when the config asks for no campaign tasks)."""
    config = session.config
    if config.campaign_tasks == 0:
        return None
    settings = CampaignSettings(tasks=config.campaign_tasks, seed=CAMPAIGN_SEED,
                                near_limits_fraction=CAMPAIGN_NEAR_LIMITS)
    runs: list[CampaignRun] = []
    round_trip, ray_error = None, None
    with tempfile.TemporaryDirectory() as folder:
        reference = None
        for kind, jobs in ((EngineKind.LOCAL, 1), (EngineKind.LOCAL, 2), (EngineKind.RAY, 2)):
            if kind is EngineKind.RAY and not config.campaign_ray:
                ray_error = "not asked for (campaign_ray off)"
                continue
            session.say(f"  {settings.tasks} tasks on {jobs} {kind.value} worker(s)")
            try:
                with make_engine(kind, jobs) as engine:
                    run, records = _timed_run(settings, engine, kind.value,
                                              Path(folder) / f"{kind.value}{jobs}.jsonl",
                                              reference)
                    if isinstance(engine, RayEngine):
                        round_trip = engine.round_trip_s(RAY_PINGS)
            except VerificationError as exc:  # Ray is an optional extra: say so in the row
                if kind is not EngineKind.RAY:
                    raise
                ray_error = str(exc)
                continue
            reference = records if reference is None else reference
            runs.append(run)
    return CampaignSpeed(tuple(runs), round_trip, ray_error)
