"""Planning and verifying one campaign task: what each worker holds and runs.

A :class:`CampaignWork` (the settings, picklable and hashable) builds one
:class:`TaskRunner` per worker, which builds its planner once and then turns each task
into a :class:`~verification.batch.records.TaskRecord`. A planner's or problem's
deliberate error (the toolkit's own) is a refusal with its reason; any other exception,
in planning or in verification, is a crash recorded with the error.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

from ctc.core.problem import PlanningProblem
from ctc.core.spec import BuiltinSpec, builtin_spec
from ctc.core.waypoints import TABLE1
from ctc.planners.base import Planner
from ctc.planners.registry import make_planner
from ur5e.errors import ToolkitError
from verification.analysis.lower_bound import problem_lower_bound
from verification.batch.records import TaskRecord, TaskStatus, Verdict
from verification.batch.tasks import CampaignSettings, CampaignTask, task_problem
from verification.suite import VerificationReport, verify


@dataclass(frozen=True)
class CampaignWork:
    """What a worker needs to run a campaign's tasks (see :mod:`verification.batch.engine`)."""

    settings: CampaignSettings

    def build(self) -> TaskRunner:
        return TaskRunner(self.settings)

    def lost(self, task: CampaignTask, reason: str) -> TaskRecord:
        """The record of a task whose worker died before answering."""
        return TaskRecord(task.index, task.seed, False, "", self.settings.planner, [],
                          TaskStatus.CRASHED, campaign=self.settings.identity(),
                          reason=f"worker lost: {reason}")


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def _worst(report: VerificationReport) -> tuple[float | None, str | None]:
    """The smallest margin to any limit and where it is (check and joint)."""
    limited = [r for r in report.results if r.limit is not None and r.margin is not None]
    if not limited:
        return None, None
    worst = min(limited, key=lambda r: r.margin)
    margin = float(worst.margin)
    return (margin if math.isfinite(margin) else None), f"{worst.check} {worst.subject}"


class TaskRunner:
    """One worker's planner, built once, and the plan-and-verify of a task."""

    def __init__(self, settings: CampaignSettings) -> None:
        self.settings = settings
        self.planner: Planner = make_planner(settings.planner)
        # one warm-up plan, so compilation and first-call costs fall in the start-up
        self.planner.plan(PlanningProblem(TABLE1, builtin_spec(BuiltinSpec.TABLE2)))

    def run(self, task: CampaignTask) -> TaskRecord:
        """Plan the task, verify the plan exactly, and say how it went."""
        record = TaskRecord(task.index, task.seed, False, "", self.settings.planner, [],
                            TaskStatus.REFUSED, campaign=self.settings.identity())
        try:
            problem, near = task_problem(self.settings, task.seed)
        except ToolkitError as exc:
            return replace(record, reason=f"problem: {exc}")
        record = replace(record, near_limits=near, spec=problem.spec.name,
                         waypoints_rad=problem.waypoints.positions_rad.tolist())
        try:
            bound = problem_lower_bound(problem).duration_s
            start = time.perf_counter()
            result = self.planner.plan(problem)
            solve_s = time.perf_counter() - start
        except ToolkitError as exc:
            return replace(record, reason=str(exc))
        except Exception as exc:  # a crash is recorded, not a lost campaign
            return replace(record, status=TaskStatus.CRASHED, reason=_error_text(exc))
        record = replace(record, lower_bound_s=bound, solve_time_s=solve_s)
        try:
            spec = problem.spec.with_overrides(tolerance_rel=self.settings.tolerance_rel)
            report = verify(result.trajectory, spec, waypoints=problem.waypoints,
                            require_rest=True)
        except Exception as exc:  # verification must not fail on a planner's output
            return replace(record, status=TaskStatus.CRASHED,
                           reason=f"verification: {_error_text(exc)}")
        margin, where = _worst(report)
        violation = report.worst_violation
        return replace(record, status=TaskStatus.PLANNED,
                       duration_s=result.trajectory.duration_s,
                       verdict=Verdict.PASS if report.passed else Verdict.FAIL,
                       worst_margin=margin, worst_check=where,
                       worst_violation=None if violation is None else violation.to_dict())
