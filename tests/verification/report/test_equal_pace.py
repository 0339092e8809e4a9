"""The improved CTC at the traditional CTC's pace, for the Fig. 5 comparison."""

from __future__ import annotations

import pytest

from ctc.core.problem import PlanningProblem
from ctc.core.spec import load_spec
from ctc.core.waypoints import TABLE1
from ctc.planners.base import PlannerKind
from ctc.planners.registry import make_planner
from verification.report.equal_pace import TimeScaledPlanner
from verification.suite import verify


def test_time_scaled_plan_lasts_the_given_duration_and_keeps_every_limit():
    """The improved CTC's Table 1 plan stretched to 1.64 s: exactly that long, through
    every waypoint, inside every limit (slower never breaks a kinematic limit)."""
    problem = PlanningProblem(TABLE1, load_spec("table2"))
    result = TimeScaledPlanner(make_planner(PlannerKind.IMPROVED), 1.64).plan(problem)
    assert result.trajectory.duration_s == pytest.approx(1.64, rel=1e-12)
    assert result.details["time_scale_factor"] > 1.0
    assert verify(result.trajectory, problem.spec, waypoints=TABLE1,
                  require_rest=True).passed
