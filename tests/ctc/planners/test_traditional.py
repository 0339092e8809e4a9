"""Tests of the traditional CTC (the seed's Sec. 2.1)."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.problem import PlanningProblem
from ctc.core.spec import builtin_spec
from ctc.core.waypoints import TABLE1, Waypoints
from ctc.errors import ConfigError, PlanningError
from ctc.planners.heuristics import SegmentLimits, heuristic_velocities, static_limits
from ctc.planners.traditional import (
    TraditionalCtcConfig,
    TraditionalCtcPlanner,
    critical_duration,
    cubic_coefficients,
    max_critical_function,
)
from verification.bench.problems import random_task
from verification.suite import verify

SEED = 11


def limits(v: float = 3.0, a: float = 6.0, span: float = 10.0) -> SegmentLimits:
    n = 6
    return SegmentLimits(np.full(n, v), np.full(n, a), np.full(n, -span), np.full(n, span))


def test_rest_to_rest_critical_duration_matches_closed_form():
    """From rest to rest the cubic's critical T is max(sqrt(6|dq|/a), 1.5|dq|/v) per joint."""
    rng = np.random.default_rng(SEED)
    lim = limits()
    for _ in range(50):
        dq = rng.uniform(-2.0, 2.0, 6)
        expected = float(np.max(np.maximum(np.sqrt(6 * np.abs(dq) / 6.0),
                                           1.5 * np.abs(dq) / 3.0)))
        T = critical_duration(np.zeros(6), dq, np.zeros(6), np.zeros(6), lim)
        assert T == pytest.approx(expected, rel=1e-9), f"dq={dq.tolist()}"


def test_critical_duration_touches_the_limit():
    """At the critical T the largest critical function is 0 (touching), and < 0 just after."""
    rng = np.random.default_rng(SEED + 1)
    lim = limits()
    for _ in range(30):
        dq = rng.uniform(-1.5, 1.5, 6)
        v0, v1 = rng.uniform(-1, 1, 6) * np.sign(dq), rng.uniform(-1, 1, 6) * np.sign(dq)
        T = critical_duration(np.zeros(6), dq, v0, v1, lim)
        g = max_critical_function(np.zeros(6), dq, v0, v1, np.array([T, T * 0.999999]), lim)
        assert g[0] <= 1e-9 and g[1] > -1e-5, f"dq={dq.tolist()} v0={v0.tolist()}"


def test_cubic_coefficients_meet_the_boundary_conditions():
    """Eq. 5 with Eq. 7: q(0)=q0, q(1)=q0+dq, dq/dt at both ends = v0, v1."""
    rng = np.random.default_rng(SEED + 2)
    q0, dq, v0, v1 = rng.normal(size=(4, 6))
    T = np.array([0.7])
    a0, a1, a2, a3 = (c[0] for c in cubic_coefficients(q0, dq, v0, v1, T))
    np.testing.assert_allclose(a0, q0)
    np.testing.assert_allclose(a0 + a1 + a2 + a3, q0 + dq)
    np.testing.assert_allclose(a1 / T, v0)
    np.testing.assert_allclose((a1 + 2 * a2 + 3 * a3) / T, v1)


def test_heuristic_velocities_average_slopes_and_stop_on_reversal():
    """Via velocities are the mean of adjacent slopes, 0 where the slope changes sign."""
    q = np.array([[0.0], [1.0], [3.0], [2.0]])
    v = heuristic_velocities(q, np.array([1.0, 1.0, 1.0]), np.zeros(1), np.zeros(1))
    np.testing.assert_allclose(v[:, 0], [0.0, 1.5, 0.0, 0.0])


def test_table1_plan_keeps_table2_exactly():
    """The traditional CTC's Table 1 plan passes the exact verification suite."""
    problem = PlanningProblem(TABLE1, builtin_spec("table2"))
    result = TraditionalCtcPlanner().plan(problem)
    report = verify(result.trajectory, problem.spec, waypoints=TABLE1)
    assert report.passed, report.violations
    assert result.trajectory.duration_s > 1.0  # slower than the time-optimal 1.000 s


def test_torque_bound_plan_is_slowed_to_the_torque_limit():
    """With payload5 the kinematic plan exceeds torque; it is slowed until torque touches."""
    problem = PlanningProblem(TABLE1, builtin_spec("payload5"))
    result = TraditionalCtcPlanner().plan(problem)
    assert result.details["torque_time_scale"] > 1.0
    assert result.details["utilisation"]["torque_critical_scale"] == pytest.approx(1.0, abs=1e-6)
    assert verify(result.trajectory, problem.spec).passed


def test_static_limit_of_a_derated_spec_is_the_top_speed_value():
    """With derating the static acceleration is a0 - k * ||v_max|| (conservative)."""
    spec = builtin_spec("table2-derated")
    lim = static_limits(spec)
    np.testing.assert_allclose(lim.acceleration_rad_s2,
                               6.28 - 0.2 * np.linalg.norm(spec.velocity_max_rad_s))


def test_derating_that_leaves_no_static_limit_is_an_error():
    """A derating so strong that a0 - k ||v_max|| <= 0 raises PlanningError."""
    from dataclasses import replace

    spec = replace(builtin_spec("table2"), velocity_derating_per_s=np.full(6, 1.0))
    with pytest.raises(PlanningError, match="derated acceleration"):
        TraditionalCtcPlanner().plan(PlanningProblem(TABLE1, spec))


def test_config_is_validated():
    """Fewer than one velocity iteration raises ConfigError naming the record and field."""
    with pytest.raises(ConfigError, match=r"TraditionalCtcConfig\.max_velocity_iterations"):
        TraditionalCtcConfig(max_velocity_iterations=0)


def test_two_waypoints_plan_one_segment():
    """Two waypoints give one cubic segment from rest to rest."""
    problem = PlanningProblem(Waypoints(TABLE1.positions_rad[[0, 3]]), builtin_spec("table2"))
    result = TraditionalCtcPlanner().plan(problem)
    assert result.trajectory.num_segments == 1
    assert verify(result.trajectory, problem.spec, require_rest=True).passed


def test_spec_without_torque_limits_plans_kinematically():
    """A spec with no torque limits plans (no dynamics needed) and keeps its limits."""
    from dataclasses import replace

    spec = replace(builtin_spec("table2"), torque_max_Nm=None)
    result = TraditionalCtcPlanner().plan(PlanningProblem(TABLE1, spec))
    assert result.details["torque_time_scale"] == 1.0
    assert verify(result.trajectory, spec, waypoints=TABLE1).passed


def test_random_task_8068_keeps_torque_between_samples(model_cache):
    """Bench task random/8068, whose 2 kHz sampled torque scale missed 2.7e-5 N m on the
    shoulder: the plan passes the certified torque check (every instant)."""
    problem = random_task(8068).problem
    trajectory = TraditionalCtcPlanner().plan(problem).trajectory
    report = verify(trajectory, problem.spec, model=model_cache.get(problem.spec.payload_kg))
    torque = [r for r in report.results if r.check == "torque"]
    assert torque and all(r.passed for r in torque), [r for r in torque if not r.passed]
