"""What a campaign plans: its settings and its seeded random tasks.

Task ``i`` of a campaign with seed ``S`` has the seed ``task_seed(S, i)`` (a
``numpy.random.SeedSequence([S, i])`` draw), so its problem depends on S and i only, never
on how many workers run the campaign or in which order. From that seed:

* whether the task is near the limits: a uniform draw of the seed's own stream
  (``default_rng([seed, 2])``) below ``near_limits_fraction``;
* under ``--spec random`` (:data:`RANDOM_SPEC`) its limits, drawn exactly as
  :func:`verification.bench.problems.random_task` draws them (derating and payload on or
  off, then :func:`~verification.bench.problems.random_spec`); otherwise the given spec;
* the number of waypoints, uniform in [waypoints_min, waypoints_max], drawn next from the
  same stream (so the defaults 2..8 under ``random`` give exactly the bench's random task);
* the waypoints, :func:`verification.bench.problems.random_waypoints` (a second stream of
  the seed; near-limit tasks have two or three joints of every waypoint within 1-8% of a
  range end).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache

import numpy as np

from ctc.core.problem import PlanningProblem
from ctc.core.spec import ConstraintSpec, load_spec
from ctc.core.validate import Rule, check_fields, check_range, check_type, require
from ctc.planners.base import PlannerKind
from verification.bench.problems import random_spec, random_waypoints

RANDOM_SPEC = "random"
# The stream of a task's seed that decides whether it is a near-limit task.
_NEAR_LIMIT_STREAM = 2


@dataclass(frozen=True)
class CampaignSettings:
    """Everything that decides a campaign's tasks and how each is planned and verified.

    ``spec`` is ``"random"`` (limits drawn per task), a built-in spec name or a TOML path;
    ``planner`` a :class:`PlannerKind` value; ``tasks`` how many; ``seed`` the campaign's
    seed; ``near_limits_fraction`` the share of near-limit tasks in [0, 1];
    ``tolerance_rel`` the relative slack the verification allows on every limit, a
    fraction in [0, 1) (None: each task's spec's own, 0 for the drawn and built-in specs).
    """

    tasks: int
    seed: int = 0
    spec: str = RANDOM_SPEC
    planner: str = PlannerKind.IMPROVED.value
    waypoints_min: int = 2
    waypoints_max: int = 8
    near_limits_fraction: float = 0.0
    tolerance_rel: float | None = None

    def __post_init__(self) -> None:
        check_fields(self, Rule.INTEGER_AT_LEAST, "tasks", minimum=1)
        check_fields(self, Rule.INTEGER_AT_LEAST, "seed", minimum=0)
        check_fields(self, Rule.INTEGER_AT_LEAST, "waypoints_min", "waypoints_max", minimum=2)
        require(self.waypoints_max >= self.waypoints_min, self, "waypoints_max",
                f">= waypoints_min ({self.waypoints_min})")
        check_range(self, "near_limits_fraction", 0.0, 1.0)
        check_type(self, "spec", str)
        if self.tolerance_rel is not None:
            check_range(self, "tolerance_rel", 0.0, 1.0, high_open=True)
        require(self.planner in {k.value for k in PlannerKind}, self, "planner",
                f"one of {', '.join(k.value for k in PlannerKind)}")

    def identity(self) -> dict[str, object]:
        """The settings a task's record depends on (a resumed file must match them;
        ``tolerance_rel`` only when given, so files written without it still resume)."""
        identity: dict[str, object] = {
            "campaign_seed": self.seed, "spec": self.spec, "planner": self.planner,
            "waypoints_min": self.waypoints_min, "waypoints_max": self.waypoints_max,
            "near_limits_fraction": self.near_limits_fraction}
        if self.tolerance_rel is not None:
            identity["tolerance_rel"] = self.tolerance_rel
        return identity


@dataclass(frozen=True)
class CampaignTask:
    """Task ``index`` of a campaign and its ``seed``."""

    index: int
    seed: int


def task_seed(campaign_seed: int, index: int) -> int:
    """The seed of task ``index`` of the campaign seeded ``campaign_seed`` (a uint32)."""
    return int(np.random.SeedSequence([campaign_seed, index]).generate_state(1)[0])


def campaign_tasks(settings: CampaignSettings, skip_seeds: frozenset[int] = frozenset()
                   ) -> Iterator[CampaignTask]:
    """The campaign's tasks in index order, lazily, without those whose seed is skipped."""
    for index in range(settings.tasks):
        seed = task_seed(settings.seed, index)
        if seed not in skip_seeds:
            yield CampaignTask(index, seed)


def is_near_limits(seed: int, fraction: float) -> bool:
    """Whether the task seeded ``seed`` is a near-limit one, in a campaign with that
    share of them."""
    return bool(np.random.default_rng([seed, _NEAR_LIMIT_STREAM]).uniform() < fraction)


@cache
def fixed_spec(spec: str) -> ConstraintSpec:
    """The campaign's one spec (a built-in name or a TOML file), loaded once per process."""
    return load_spec(spec)


def task_problem(settings: CampaignSettings, seed: int) -> tuple[PlanningProblem, bool]:
    """The problem of the task seeded ``seed`` and whether it is a near-limit task."""
    rng = np.random.default_rng(seed)
    if settings.spec == RANDOM_SPEC:
        derating, payload = bool(rng.integers(2)), bool(rng.integers(2))
        spec = random_spec(rng, derating=derating, payload=payload)
    else:
        spec = fixed_spec(settings.spec)
    count = int(rng.integers(settings.waypoints_min, settings.waypoints_max + 1))
    near = is_near_limits(seed, settings.near_limits_fraction)
    return PlanningProblem(random_waypoints(seed, spec, count, near_limits=near), spec), near
