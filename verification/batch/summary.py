"""A campaign's summary, accumulated record by record (a file of any length, flat memory
but for one float per planned task for the medians)."""

from __future__ import annotations

import statistics
from dataclasses import dataclass, field

from verification.batch.records import TaskStatus, Verdict


@dataclass
class CampaignTally:
    """Counts and extremes over a campaign's records (mutable: fed one record at a time).

    ``worst_margin`` is the smallest margin of any planned task (negative: a violation),
    ``worst_seed`` its task's seed; ``durations_s`` and ``ratios`` (duration over the lower
    bound) feed the medians.
    """

    tasks: int = 0
    planned: int = 0
    refused: int = 0
    crashed: int = 0
    violations: int = 0
    near_limits: int = 0
    worst_margin: float | None = None
    worst_seed: int | None = None
    worst_check: str | None = None
    durations_s: list[float] = field(default_factory=list)
    lower_bounds_s: list[float] = field(default_factory=list)
    ratios: list[float] = field(default_factory=list)

    def add(self, record: dict) -> None:
        """Count one record (a :meth:`TaskRecord.to_dict` dict)."""
        self.tasks += 1
        self.near_limits += bool(record.get("near_limits"))
        status = TaskStatus(record["status"])
        if status is TaskStatus.REFUSED:
            self.refused += 1
            return
        if status is TaskStatus.CRASHED:
            self.crashed += 1
            return
        self.planned += 1
        if record.get("verdict") == Verdict.FAIL.value:
            self.violations += 1
        margin = record.get("worst_margin")
        if margin is not None and (self.worst_margin is None or margin < self.worst_margin):
            self.worst_margin, self.worst_seed = float(margin), int(record["seed"])
            self.worst_check = record.get("worst_check")
        duration, bound = record.get("duration_s"), record.get("lower_bound_s")
        if duration is not None:
            self.durations_s.append(float(duration))
        if bound is not None:
            self.lower_bounds_s.append(float(bound))
            if duration is not None and bound > 0.0:
                self.ratios.append(float(duration) / float(bound))

    @property
    def failed(self) -> bool:
        """A plan broke a limit or a task crashed (the campaign's exit 1)."""
        return self.violations > 0 or self.crashed > 0

    def to_dict(self) -> dict[str, object]:
        def median(values: list[float]) -> float | None:
            return statistics.median(values) if values else None

        return {"tasks": self.tasks, "planned": self.planned, "refused": self.refused,
                "crashed": self.crashed, "violations": self.violations,
                "near_limits": self.near_limits, "worst_margin": self.worst_margin,
                "worst_seed": self.worst_seed, "worst_check": self.worst_check,
                "median_duration_s": median(self.durations_s),
                "median_lower_bound_s": median(self.lower_bounds_s),
                "median_duration_over_lower_bound": median(self.ratios)}


def format_tally(tally: CampaignTally, ran: int, elapsed_s: float) -> list[str]:
    """The summary lines ``ctc campaign`` prints (``ran`` tasks in this run, in
    ``elapsed_s`` seconds after the workers started)."""
    d = tally.to_dict()

    def num(key: str, fmt: str) -> str:
        value = d[key]
        return "-" if value is None else format(value, fmt)

    rate = ran / elapsed_s if elapsed_s > 0.0 else float("nan")
    worst = ("-" if tally.worst_margin is None else
             f"{100.0 * tally.worst_margin:.4g}% ({tally.worst_check}, seed {tally.worst_seed})")
    return [
        f"tasks {tally.tasks} ({tally.near_limits} near the limits): planned {tally.planned}, "
        f"refused {tally.refused}, crashed {tally.crashed}, violations {tally.violations}",
        f"worst margin {worst}",
        f"median duration {num('median_duration_s', '.4f')} s, median lower bound "
        f"{num('median_lower_bound_s', '.4f')} s, median duration / lower bound "
        f"{num('median_duration_over_lower_bound', '.4f')}",
        f"this run: {ran} tasks in {elapsed_s:.2f} s ({rate:.3g} tasks/s)",
    ]
