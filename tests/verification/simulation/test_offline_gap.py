"""The plan in use against the offline improved plan from the same state (analysis)."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.problem import PlanningProblem
from ctc.core.spec import load_spec
from ctc.core.waypoints import TABLE1
from ctc.errors import PlanningError
from ctc.planners.base import PlanStatus
from ctc.planners.improved.planner import ImprovedCtcPlanner
from verification.simulation import offline_gap
from verification.simulation.offline_gap import (
    plan_gaps,
    remaining_path,
    response_gaps,
)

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


@pytest.fixture(scope="module")
def improved_plan():
    return ImprovedCtcPlanner().plan(PlanningProblem(TABLE1, SPEC)).trajectory


@pytest.mark.parametrize("seed", range(3))
def test_remaining_path_is_the_reference_from_sigma_on(improved_plan, seed):
    """From a seeded random reference time on, the path's q, q', q'' equal the reference's
    up to its last break (to 1e-12); its last segment starts with the reference's state
    there, ends at the goal with the chord's tangent, and the path passes its breaks."""
    plan = improved_plan
    rng = np.random.default_rng(seed)
    sigma = float(rng.uniform(0.05, 0.9) * plan.duration_s)
    path = remaining_path(plan, sigma)
    assert path.breaks[0] == sigma and path.breaks[-1] == pytest.approx(plan.end_time_s)
    s = np.linspace(sigma, path.breaks[-2], 997)
    for order in range(3):
        assert np.max(np.abs(path.evaluate(s, order) - plan.evaluate(s, order))) <= 1e-12
    start, end = path.breaks[-2], path.breaks[-1]
    for order in range(3):
        assert np.allclose(path.evaluate(np.array([start]), order),
                           plan.evaluate(np.array([start]), order), rtol=0.0, atol=1e-9)
    goal = plan.position(np.array([end]))
    assert np.allclose(path.evaluate(np.array([end])), goal, rtol=0.0, atol=1e-12)
    chord = (goal[0] - plan.position(np.array([start]))[0]) / (end - start)
    assert np.allclose(path.evaluate(np.array([end]), 1)[0], chord, rtol=1e-9, atol=1e-12)
    assert np.array_equal(path.waypoint_s, path.breaks)


def test_retime_is_compared_along_its_own_path(improved_plan, monkeypatch):
    """plan_gaps asks the offline planner for a retime's plan along the path given for its
    switch time, and for any other replan's on a path of its own (none stated)."""
    seen = []

    class Recorder:
        def plan(self, problem):
            seen.append(problem.path)
            raise PlanningError("recorded", planner="recorder", status=PlanStatus.INFEASIBLE)

    monkeypatch.setattr(offline_gap, "ImprovedCtcPlanner", Recorder)
    sigma = 0.4 * improved_plan.duration_s
    path = remaining_path(improved_plan, sigma)
    retime = {**record(0.0), "plan_in_use": "retimed", "time_s": 0.5,
              "start_position_rad": improved_plan.position(np.array([sigma]))[0].tolist(),
              "start_velocity_rad_s": improved_plan.velocity(np.array([sigma]))[0].tolist()}
    gaps = plan_gaps((retime, record(1.0)), SPEC, None, {0.5: path})
    assert seen == [path, None]
    assert all(g.offline_s is None and "recorded" in (g.error or "") for g in gaps)
