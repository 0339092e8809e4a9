"""The filter's compiled Eq. 15 objective and descent against the numpy reference."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.spec import ConstraintSpec
from ctc.online.scaling_filter.adaptation import Horizon, ThetaAdaptation
from ctc.online.scaling_filter.config import FilterConfig
from ctc.online.scaling_filter.limits import LimitsInForce


def random_case(seed: int, spec: ConstraintSpec) -> tuple[ThetaAdaptation, Horizon,
                                                           LimitsInForce, float]:
    """An adaptation, a random horizon (some rows past the limits) and the limits in force."""
    rng = np.random.default_rng(seed)
    adaptation = ThetaAdaptation(FilterConfig(), spec, 1.0)
    H = adaptation.horizon_cycles.size
    horizon = Horizon(rng.normal(0.0, 2.0, (H, 6)), rng.normal(0.0, 8.0, (H, 6)),
                      rng.uniform(-0.1, 2.0, H))
    limits = LimitsInForce(spec.acceleration_max_rad_s2 * rng.uniform(0.3, 1.0, 6),
                           spec.velocity_max_rad_s * rng.uniform(0.5, 1.0, 6), False)
    return adaptation, horizon, limits, float(rng.uniform(0.0, 1.4))


@pytest.mark.parametrize("seed", (2, 8, 31))
@pytest.mark.parametrize("derated", (False, True))
def test_objective_kernel_matches_reference(table2: ConstraintSpec,
                                            table2_derated: ConstraintSpec, seed: int,
                                            derated: bool) -> None:
    """J and its gradient, compiled, equal the numpy objective at random theta."""
    adaptation, horizon, limits, rate = random_case(seed, table2_derated if derated
                                                    else table2)
    rng = np.random.default_rng(seed + 1)
    for _ in range(5):
        theta = np.array([rng.uniform(0.0, 1.0), rng.uniform(5.0, 60.0)])
        got = adaptation.objective(theta, rate, horizon, limits)
        ref = adaptation.objective_reference(theta, rate, horizon, limits)
        assert ref.cost > 0.0
        np.testing.assert_allclose(got.cost, ref.cost, rtol=1e-9, atol=0.0)
        np.testing.assert_allclose(got.gradient, ref.gradient, rtol=1e-9, atol=1e-12)


def test_descent_kernel_matches_reference_steps(table2_derated: ConstraintSpec) -> None:
    """The compiled descent takes the projected steps the numpy objective gives."""
    adaptation, horizon, limits, rate = random_case(5, table2_derated)
    theta = adaptation.theta.copy()
    first = adaptation.objective_reference(theta, rate, horizon, limits).cost
    for _ in range(adaptation.config.gradient_steps):
        gradient = adaptation.objective_reference(theta, rate, horizon, limits).gradient
        theta = np.minimum(np.maximum(theta - adaptation._alpha * gradient,
                                      adaptation._theta_lo), adaptation._theta_hi)
    cost = adaptation.descend(rate, horizon, limits)
    np.testing.assert_allclose(cost, first, rtol=1e-9)
    np.testing.assert_allclose(adaptation.theta, theta, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("rate_max", (1.0, 2.0))
def test_horizon_cycle_matches_reference(improved_table1, table2_derated: ConstraintSpec,
                                         rate_max: float) -> None:
    """The compiled horizon cycle gives the reference's q, q', q'' at the cycle's points
    (numpy evaluation), the set there (np.interp) and the descent and H(s)'s proposal of
    the separate calls, at seeded random states, limits and theta (uniform and grid
    sets)."""
    from ctc.online.scaling_filter.filter import AdaptiveScalingFilter

    rng = np.random.default_rng(int(rate_max * 10))
    scaling = AdaptiveScalingFilter(improved_table1, table2_derated)
    scaling.retime(rate_max)
    ev, adaptation, capacity = scaling._eval, scaling._adaptation, scaling._capacity
    for _ in range(25):
        scaling.set_limits(table2_derated.acceleration_max_rad_s2 * rng.uniform(0.4, 1.2, 6))
        sigma = float(rng.uniform(ev.start_s, ev.end_s))
        rate = float(rng.uniform(0.0, 2.0))
        theta = np.array([rng.uniform(0.0, rate_max), rng.uniform(5.0, 60.0)])
        points = np.minimum(sigma + rate * scaling._offsets, ev.end_s)
        Q, V, A = ev.many_reference(points)
        adaptation.theta = theta.copy()
        horizon = Horizon(V[2:], A[2:], capacity.capacity_many(points[2:]))
        cost = adaptation.descend(rate, horizon, scaling._limits)
        want_theta, nominal = adaptation.theta.copy(), adaptation.nominal_rate_dot(rate)
        adaptation.theta = theta.copy()
        out = np.empty((points.size, 18))
        got_cost, got_nominal = adaptation.horizon_cycle(
            sigma, rate, scaling._offsets, ev, capacity.reach_arguments(), scaling._limits,
            False, out)
        np.testing.assert_allclose(out, np.hstack([Q, V, A]), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(adaptation.theta, want_theta, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose([got_cost, got_nominal], [cost, nominal], rtol=1e-9,
                                   atol=1e-12)
    assert capacity.reach_arguments()[1].size > 0 or rate_max == 1.0
