"""The Fig. 5 comparison at equal speed: the improved CTC slowed to the traditional's pace.

The improved CTC's Table 1 motion is faster than the traditional CTC's, so a smaller
tracking error at its own pace would say little about smoothness. Two more closed-loop
runs with the same controller set it against the traditional CTC at equal pace:

* :data:`EQUAL_DURATION`: the improved CTC's plan time-scaled (t -> f t, velocities / f,
  accelerations / f^2) to last exactly as long as the traditional CTC's;
* :data:`EQUAL_JERK`: the improved CTC planned with the traditional CTC's peak jerk
  (within segments) as its jerk limit.

:func:`with_equal_pace_runs` adds them to the report's simulation section.
"""

from __future__ import annotations

import importlib
import traceback
from dataclasses import dataclass, replace

from ctc.core.problem import PlanningProblem
from ctc.core.spec import ConstraintSpec
from ctc.planners.base import Planner, PlannerKind, PlanOutput
from ctc.planners.registry import make_planner
from verification.report.progress import Progress
from verification.report.scenarios import ScenarioRun
from verification.report.tracking import SimulationSection, tracking_run

EQUAL_DURATION = "improved, time-scaled to the traditional's duration"
EQUAL_JERK = "improved, jerk-limited at the traditional's peak jerk"
SCENARIO = "table1"


@dataclass(frozen=True)
class EqualPace:
    """The traditional CTC's Table 1 duration [s] and peak jerk [rad/s^3] to match."""

    duration_s: float
    peak_jerk_rad_s3: float

    @classmethod
    def of(cls, run: ScenarioRun | None) -> EqualPace | None:
        """From the table2 scenario (the spec the table1 simulation runs under)."""
        if run is None or run.jerk_matched_limit_rad_s3 is None:
            return None
        traditional = run.primary_row(PlannerKind.TRADITIONAL)
        if traditional is None or traditional.duration_s is None:
            return None
        return cls(traditional.duration_s, run.jerk_matched_limit_rad_s3)


class TimeScaledPlanner(Planner):
    """Another planner's plan, time-scaled to last ``duration_s`` [s]."""

    def __init__(self, inner: Planner, duration_s: float) -> None:
        self.kind = inner.kind
        self._inner = inner
        self.duration_s = duration_s

    def _solve(self, problem: PlanningProblem) -> PlanOutput:
        result = self._inner.plan(problem)
        factor = self.duration_s / result.trajectory.duration_s
        note = (f"time-scaled by {factor:.6g} from {result.trajectory.duration_s:.6g} s to "
                f"{self.duration_s:.6g} s")
        return PlanOutput(result.trajectory.time_scaled(factor),
                          {**result.details, "time_scale_factor": factor},
                          (*result.notes, note), result.path)


def _jerk_limited(spec: ConstraintSpec, jerk_rad_s3: float) -> ConstraintSpec:
    return spec.with_overrides(jerk_max_rad_s3=jerk_rad_s3)


def with_equal_pace_runs(section: SimulationSection, pace: EqualPace | None,
                         progress: Progress) -> SimulationSection:
    """``section`` with the two equal-pace table1 runs added (crashes kept as text)."""
    if not section.available or pace is None:
        return section
    loop = importlib.import_module("verification.simulation.loop")
    from verification.simulation.config import Scenario, SimulationConfig

    base = SimulationConfig(scenario=Scenario(SCENARIO), planner=PlannerKind.IMPROVED,
                            latency_samples=0, record_series=True)
    variants = (
        (EQUAL_DURATION, base, TimeScaledPlanner(make_planner(PlannerKind.IMPROVED),
                                                 pace.duration_s)),
        (EQUAL_JERK, replace(base, spec=_jerk_limited(base.spec, pace.peak_jerk_rad_s3)),
         None),
    )
    runs, crashes, summaries = list(section.runs), list(section.crashes), \
        list(section.summaries)
    for label, config, offline in variants:
        progress.line(f"simulation {SCENARIO}: {label} in closed loop")
        try:
            result = loop.ClosedLoopSimulation(config, offline_planner=offline).run()
        except Exception:
            crashes.append(f"{SCENARIO} {label}:\n{traceback.format_exc()}")
            progress.line(f"simulation {SCENARIO}: {label} CRASHED")
            continue
        run = replace(tracking_run(result), planner=label)
        runs.append(run)
        summaries.append(run.summary)
        progress.line(f"simulation {SCENARIO}: {label}: {run.duration_s:.3f} s, peak "
                      f"end-effector error {run.peak_error_norm_mm:.3f} mm")
    return replace(section, runs=tuple(runs), crashes=tuple(crashes),
                   summaries=tuple(summaries))
