"""The online planner's settings and its vocabulary: replan modes, triggers, methods, status."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from ctc.core.validate import Rule, check_fields, check_range, check_type, require
from ctc.online.scaling_filter.config import FilterConfig
from ctc.planners.base import PlannerKind


class ReplanMode(Enum):
    """How a replan for a new target builds the new reference."""

    PLANNER = "planner"        # the configured Planner plans from the commanded state
    REFERENCE = "reference"    # the critical quintic reference, timed online by the filter


class LimitReplan(Enum):
    """What a change of the limits in use triggers."""

    RETIME = "retime"          # a new time law along the current path, by the filter
    REPLAN = "replan"          # a new reference as for a new target (``replan_mode``)


class ReplanMethod(Enum):
    """How one replan was made (in its record)."""

    PLANNER = "planner"
    REFERENCE = "reference"
    RETIME = "retime"


class ReplanTrigger(Enum):
    """Why the online planner replanned."""

    INITIAL = "initial"
    TARGET_CHANGED = "target_changed"
    LIMITS_CHANGED = "limits_changed"


class PlanInUse(Enum):
    """Which plan the loop plays after a replan (in its record)."""

    RUNNING = "running"                        # the plan that ran before (the replan failed)
    CRITICAL_REFERENCE = "critical_reference"  # the first answer: the critical reference
    OPTIMISED = "optimised"                    # the configured planner's plan, warm-started
    RETIMED = "retimed"                        # the running path with a new time law


class WorkerMode(Enum):
    """Where a replan is computed while the loop keeps playing the running plan."""

    SIMULATED = "simulated"    # in the loop's idle time, ready after the lead in loop time
    THREAD = "thread"          # on a worker thread, ready when done (wall time)


class OnlineStatus(Enum):
    """What the online planner commanded this cycle."""

    FOLLOWING = "following"    # playing the reference (the filter's status says how)
    REPLANNED = "replanned"    # a new reference started this cycle
    FINISHED = "finished"      # at the goal, at rest
    HOLDING = "holding"        # no reference (the first plan failed): holding still


@dataclass(frozen=True)
class OnlineConfig:
    """Settings of the online planner; every figure has its unit in its name.

    ``sigma_margin`` turns a ``LimitEstimate`` into planning limits (mean minus that many
    standard deviations). ``moving_start_path`` lists the planners that follow a stated
    path and so get the reference's path when they replan from a moving state (their own
    spline through the waypoints would not start along the current velocity).

    A replan runs beside the loop (``worker``): the loop keeps playing the running plan and
    switches to the new one at a switch instant fixed when the replan starts, from the
    state the running plan will have then. The first answer to a new target is the
    critical reference, switched to ``first_answer_lead_s`` after the event; in
    :attr:`ReplanMode.PLANNER` the planner's plan, warm-started from the critical
    reference and with ``planner_budget_s`` of wall time for its swarm (None: no budget,
    the run is then reproducible whatever the machine's load), follows
    ``optimised_lead_s`` later. The critical reference is timed against
    ``1 - reference_sample_margin`` of the rated accelerations: its critical scale is
    sampled, and the margin keeps most references inside the real limits between the
    samples, so their filter needs no backward pass before the first setpoint (the exact
    check still decides). A plan that is not ready by its switch instant is dropped
    (the running plan stays) and asked for again with twice the lead, up to
    ``late_retries`` times.
    """

    period_s: float = 0.002
    replan_mode: ReplanMode = ReplanMode.PLANNER
    limit_replan: LimitReplan = LimitReplan.RETIME
    limit_change_rel: float = 0.05
    limit_hysteresis_rel: float = 0.04
    limit_filter_s: float = 0.05
    limit_drop_rel: float = 0.1
    min_replan_interval_s: float = 0.05
    waypoint_defer_s: float = 0.01
    sigma_margin: float = 3.0
    filter: FilterConfig = field(default_factory=FilterConfig)
    reference_rate_max: float = 2.0
    reference_samples_per_segment: int = 16
    reference_candidates: int = 16
    reference_sample_margin: float = 0.02
    moving_start_path: frozenset[PlannerKind] = frozenset({PlannerKind.TOPPRA,
                                                          PlannerKind.DRAKE})
    worker: WorkerMode = WorkerMode.SIMULATED
    first_answer_lead_s: float = 0.004
    optimised_lead_s: float = 0.02
    planner_budget_s: float | None = 0.02
    late_retries: int = 2

    def __post_init__(self) -> None:
        check_fields(self, Rule.POSITIVE, "period_s", "limit_change_rel", "reference_rate_max")
        check_fields(self, Rule.NON_NEGATIVE, "limit_hysteresis_rel", "min_replan_interval_s",
                     "waypoint_defer_s", "sigma_margin", "limit_filter_s", "limit_drop_rel")
        check_type(self, "replan_mode", ReplanMode)
        check_type(self, "limit_replan", LimitReplan)
        check_type(self, "filter", FilterConfig)
        check_type(self, "worker", WorkerMode)
        check_fields(self, Rule.POSITIVE, "first_answer_lead_s", "optimised_lead_s")
        if self.planner_budget_s is not None:
            check_fields(self, Rule.POSITIVE, "planner_budget_s")
        check_fields(self, Rule.INTEGER_AT_LEAST, "late_retries", minimum=0)
        require(self.first_answer_lead_s >= self.period_s - 1e-15, self,
                "first_answer_lead_s", f">= period_s ({self.period_s} s)")
        require(abs(self.filter.period_s - self.period_s) <= 1e-15, self, "period_s",
                f"equal to filter.period_s ({self.filter.period_s} s)")
        check_fields(self, Rule.INTEGER_AT_LEAST, "reference_samples_per_segment", minimum=4)
        check_fields(self, Rule.INTEGER_AT_LEAST, "reference_candidates", minimum=2)
        check_range(self, "reference_sample_margin", 0.0, 0.5, high_open=True)
