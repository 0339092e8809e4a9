"""Tests that the improved planner's grids and windows stay bounded: a tiny jerk limit
plans with a bounded number of knots or is refused with the figure it would need."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.problem import PlanningProblem
from ctc.core.spec import builtin_spec
from ctc.core.waypoints import TABLE1, Waypoints
from ctc.errors import PlanningError
from ctc.planners.base import PlanStatus
from ctc.planners.improved.piece import MAX_KNOTS
from ctc.planners.improved.planner import ImprovedCtcPlanner
from ctc.planners.improved.retimed import MAX_PIECE_DURATION_S


def _bent_table1() -> Waypoints:
    """Table 1 with its middle waypoint moved off the line (no closed-form straight law)."""
    q = np.array(TABLE1.positions_rad, dtype=float)
    q[1] += np.array([0.3, -0.2, 0.1, 0.2, -0.1, 0.3])
    return Waypoints(q, name="bent table1")


def test_jerk_limit_1e_9_is_refused_naming_the_duration_it_needs():
    """jerk_max 1e-9 rad/s^3 on a bent path is refused as infeasible, the message giving the
    duration one piece would need and the planner's bound (not a 48.8 GiB allocation)."""
    spec = builtin_spec("table2").with_overrides(jerk_max_rad_s3=1e-9)
    with pytest.raises(PlanningError) as info:
        ImprovedCtcPlanner().plan(PlanningProblem(_bent_table1(), spec))
    assert info.value.status is PlanStatus.INFEASIBLE
    assert info.value.details["duration_s"] > MAX_PIECE_DURATION_S
    assert "1e-09" in str(info.value) and "86400" in str(info.value)


def test_jerk_limit_1e_9_on_a_straight_line_plans_with_bounded_knots():
    """On Table 1's straight line jerk_max 1e-9 rad/s^3 gets the closed-form jerk-limited
    law: a finite motion under a day, each piece within MAX_KNOTS segments."""
    spec = builtin_spec("table2").with_overrides(jerk_max_rad_s3=1e-9)
    trajectory = ImprovedCtcPlanner().plan(PlanningProblem(TABLE1, spec)).trajectory
    assert 0.0 < trajectory.duration_s <= MAX_PIECE_DURATION_S
    assert trajectory.num_segments <= (TABLE1.count - 1) * (MAX_KNOTS + 10)


@pytest.mark.slow
def test_jerk_limit_1e_3_plans_with_bounded_knots():
    """jerk_max 1e-3 rad/s^3 plans (each piece within MAX_KNOTS segments) and keeps the
    jerk limit exactly."""
    from verification.checks.jerk import JerkCheck
    from verification.suite import verify

    spec = builtin_spec("table2").with_overrides(jerk_max_rad_s3=1e-3)
    trajectory = ImprovedCtcPlanner().plan(PlanningProblem(TABLE1, spec)).trajectory
    assert trajectory.num_segments <= (TABLE1.count - 1) * (MAX_KNOTS + 10)
    report = verify(trajectory, spec, checks=[JerkCheck()])
    assert all(r.passed for r in report.results_for("jerk")), report.results_for("jerk")
