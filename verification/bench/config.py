"""How much ``ctc bench`` measures (:class:`BenchConfig`) and the planners and peers it runs."""

from __future__ import annotations

from dataclasses import dataclass

from ctc.core.validate import Rule, check_fields, require
from ctc.planners.base import PlannerKind
from verification.bench.problems import RANDOM_TASK_SEED
from verification.bench.sections import ALL_SECTIONS, BenchSection

PLANNER_KINDS = (PlannerKind.TRADITIONAL, PlannerKind.IMPROVED, PlannerKind.DRAKE,
                 PlannerKind.TOPPRA)
GRID_PLANNER_KINDS = (PlannerKind.IMPROVED, PlannerKind.DRAKE, PlannerKind.TOPPRA)
IMPROVED = PlannerKind.IMPROVED.value
TOPPRA = PlannerKind.TOPPRA.value
TRADITIONAL = PlannerKind.TRADITIONAL.value
RUCKIG = "ruckig"
TOPPRA_NATIVE_GRID_POINTS = 100
TOPPRA_NATIVE = f"toppra-native-{TOPPRA_NATIVE_GRID_POINTS}"
# toppra as a user runs it for rest-to-rest motion through waypoints: 1,000 grid intervals
# on the shortest user spline inside the range; it chooses the spline every path-following
# row runs on.
TOPPRA_USER_GRID_INTERVALS = 1000
TOPPRA_USER = f"toppra-user-{TOPPRA_USER_GRID_INTERVALS}"
MIN_WAYPOINT_COUNT = 2
MIN_GRID_INTERVALS = 10



@dataclass(frozen=True)
class BenchConfig:
    """How much to measure; ``label`` names the preset (``full`` or ``quick``).

    ``*_repeats`` are timed calls after one warm-up; ``random_tasks`` and ``single_moves``
    are counts of fixed-seed problems (half the random tasks near the range ends; one
    timed call each by default, as 200 tasks give the medians); the sweeps' sizes are
    waypoint counts and grid intervals; ``verify_samples`` x 6 joints and
    ``verify_segments`` size the verification speed cases; ``campaign_tasks`` the campaign
    rows' size and ``verify_batch_logs`` the batch verification rows' (none in ``quick``:
    spawning workers and Ray take longer than the rest of a quick run); ``random_seed`` the
    first random task's seed; ``sections`` the parts measured (every one by default).
    """

    label: str = "full"
    table1_repeats: int = 100
    random_tasks: int = 200
    random_repeats: int = 1
    single_moves: int = 10
    single_repeats: int = 10
    ruckig_repeats: int = 1000
    waypoint_counts: tuple[int, ...] = (2, 4, 8, 16, 32, 64)
    grid_intervals: tuple[int, ...] = (50, 100, 200, 500, 1000, 2000)
    scaling_repeats: int = 3
    verify_samples: int = 10_000
    verify_segments: int = 1_000
    verify_repeats: int = 10
    # the campaign rows: tasks per run (0: none) and whether Ray runs beside local workers
    campaign_tasks: int = 100
    campaign_ray: bool = True
    # the verify-batch rows: RTDE logs (10 s at 500 Hz) verified on 1 and 2 workers (0: none)
    verify_batch_logs: int = 40
    random_seed: int = RANDOM_TASK_SEED
    sections: frozenset[BenchSection] = ALL_SECTIONS

    def __post_init__(self) -> None:
        object.__setattr__(self, "sections", frozenset(self.sections))
        require(all(isinstance(s, BenchSection) for s in self.sections), self, "sections",
                "a set of BenchSection")
        check_fields(self, Rule.INTEGER_AT_LEAST, "random_seed", minimum=0)
        check_fields(self, Rule.INTEGER_AT_LEAST, "table1_repeats", "random_repeats",
                     "single_repeats", "ruckig_repeats", "scaling_repeats", "verify_repeats",
                     "verify_samples", "verify_segments", minimum=1)
        check_fields(self, Rule.INTEGER_AT_LEAST, "random_tasks", "single_moves",
                     "campaign_tasks", "verify_batch_logs", minimum=0)
        object.__setattr__(self, "waypoint_counts", tuple(self.waypoint_counts))
        object.__setattr__(self, "grid_intervals", tuple(self.grid_intervals))
        require(not any(c < MIN_WAYPOINT_COUNT for c in self.waypoint_counts), self,
                "waypoint_counts", f"waypoint counts >= {MIN_WAYPOINT_COUNT}")
        require(not any(g < MIN_GRID_INTERVALS for g in self.grid_intervals), self,
                "grid_intervals", f"grid interval counts >= {MIN_GRID_INTERVALS}")

    @classmethod
    def quick(cls) -> BenchConfig:
        """A short run (well under a minute on an idle 2-core machine): few repeats and
        problems, small sweeps. Its p99 is the largest of a few calls."""
        return cls(label="quick", table1_repeats=3, random_tasks=4, random_repeats=1,
                   single_moves=1, single_repeats=1, ruckig_repeats=100,
                   waypoint_counts=(2, 4, 8), grid_intervals=(50, 100, 200),
                   scaling_repeats=1, verify_samples=10_000, verify_segments=1_000,
                   verify_repeats=1, campaign_tasks=0, verify_batch_logs=0)

    def measures(self, section: BenchSection) -> bool:
        """Whether this run measures ``section``."""
        return section in self.sections

    def to_dict(self) -> dict:
        out = {k: list(v) if isinstance(v, tuple) else v for k, v in vars(self).items()}
        out["sections"] = [s.value for s in BenchSection if s in self.sections]
        return out


__all__ = [
    "GRID_PLANNER_KINDS",
    "IMPROVED",
    "MIN_GRID_INTERVALS",
    "MIN_WAYPOINT_COUNT",
    "PLANNER_KINDS",
    "RUCKIG",
    "TOPPRA",
    "TOPPRA_NATIVE",
    "TOPPRA_NATIVE_GRID_POINTS",
    "TOPPRA_USER",
    "TOPPRA_USER_GRID_INTERVALS",
    "TRADITIONAL",
    "BenchConfig",
]
