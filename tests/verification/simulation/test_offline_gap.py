"""The plan in use against the offline improved plan from the same state (analysis)."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.problem import PlanningProblem
from ctc.core.spec import load_spec
from ctc.core.waypoints import TABLE1
from ctc.planners.improved.planner import ImprovedCtcPlanner
from verification.simulation.offline_gap import plan_gaps, response_gaps

SPEC = load_spec("table2")


@pytest.fixture(scope="module")
def offline_s() -> float:
    return ImprovedCtcPlanner().plan(PlanningProblem(TABLE1, SPEC)).trajectory.duration_s


def record(duration_s: float, event_s: float = 0.1, time_s: float = 0.104) -> dict:
    """A replan record starting at rest at Table 1's first waypoint toward the others."""
    zero = [0.0] * 6
    return {"succeeded": True, "trigger": "target_changed", "event_time_s": event_s,
            "time_s": time_s, "plan_in_use": "optimised", "duration_s": duration_s,
            "start_position_rad": TABLE1.positions_rad[0].tolist(),
            "start_velocity_rad_s": zero, "start_acceleration_rad_s2": zero,
            "waypoints_rad": TABLE1.positions_rad[1:].tolist(),
            "acceleration_limits_rad_s2": SPEC.acceleration_max_rad_s2.tolist()}


def test_plan_gap_is_the_relative_duration_against_the_offline_plan(offline_s):
    """A plan 1% longer than the offline improved plan from its state has gap_rel 0.01; as
    the run's last plan its played time counts too."""
    gap = plan_gaps((record(1.01 * offline_s),), SPEC, 0.104 + offline_s)[0]
    assert gap.offline_s == pytest.approx(offline_s, rel=1e-12)
    assert gap.gap_rel == pytest.approx(0.01, abs=1e-12)
    assert gap.played_gap_rel == pytest.approx(0.0, abs=1e-12)


def test_response_gap_counts_from_the_event(offline_s):
    """The answer to an event is timed from the event: the lead before the switch counts."""
    t = np.array([0.0, 0.1, 0.102])
    q = np.tile(TABLE1.positions_rad[0], (3, 1))
    zero = np.zeros_like(q)
    end = 0.1 + 1.02 * offline_s
    (response,) = response_gaps((record(offline_s),), SPEC, t, q, zero, zero, end)
    assert response["offline_improved_s"] == pytest.approx(offline_s, rel=1e-12)
    assert response["gap_rel"] == pytest.approx(0.02, abs=1e-9)
