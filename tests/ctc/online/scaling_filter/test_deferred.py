"""The controllable set computed off the control path: the scaled stand-in lies inside the
exact set, a deferred filter never computes a set inside step() and keeps the limits."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.spec import load_spec
from ctc.online.scaling_filter.capacity import BackwardPass
from ctc.online.scaling_filter.config import FilterConfig, FilterStatus
from ctc.online.scaling_filter.deferred import interim_factor
from ctc.online.scaling_filter.filter import AdaptiveScalingFilter
from ctc.online.scaling_filter.grid import lookahead_grid
from ctc.online.scaling_filter.reference import PiecewiseEvaluator

TABLE2 = load_spec("table2")


@pytest.mark.parametrize("derated", [False, True])
def test_scaled_set_lies_inside_the_exact_set(improved_table1, derated):
    """c K_old <= K_new at every grid point (exact backward passes), for seeded random drops
    of the accelerations and velocity limits, with and without the Eq. 9 derating."""
    spec = TABLE2
    if derated:
        from dataclasses import replace

        spec = replace(TABLE2, velocity_derating_per_s=np.full(6, 0.3))
    grid = lookahead_grid(PiecewiseEvaluator(improved_table1), 0.01, 4.0)
    backward = BackwardPass(grid, spec)
    rng = np.random.default_rng(11)
    a0, v0 = spec.acceleration_max_rad_s2, spec.velocity_max_rad_s
    for _ in range(8):
        sigma = float(rng.uniform(0.0, 0.8 * improved_table1.duration_s))
        acc_old = a0 * rng.uniform(0.8, 1.2, 6)
        acc_new = acc_old * rng.uniform(0.4, 1.1, 6)
        vel_new = v0 * rng.uniform(0.6, 1.0, 6)
        old = backward.bounds(sigma, acc_old, v0, 0.95, 4.0)
        new = backward.bounds(sigma, acc_new, vel_new, 0.95, 4.0)
        c = interim_factor(acc_old, v0, acc_new, vel_new, backward.derated)
        assert 0.0 < c <= 1.0
        assert np.all(c * old <= new * (1.0 + 1e-9) + 1e-12), float(np.max(c * old - new))


def test_interim_factor_is_one_when_no_limit_falls():
    """Limits that only rise keep the held set as it is (c = 1)."""
    a, v = np.full(6, 6.28), np.full(6, 3.14)
    assert interim_factor(a, v, 1.5 * a, v, True) == 1.0


def test_deferred_filter_computes_no_set_in_step_and_keeps_the_drop(improved_table1,
                                                                    monkeypatch):
    """A deferred filter under a 30% drop at 0.3 s (and a retime to rate 1.5) never runs the
    backward pass inside step(); the set computed between steps is taken, and every
    setpoint keeps the limit in force."""
    scaling = AdaptiveScalingFilter(improved_table1, TABLE2)
    scaling.defer_capacity(True)
    a0 = TABLE2.acceleration_max_rad_s2
    original = BackwardPass.bounds
    inside = {"step": False, "calls": 0}

    def counted(self, *args, **kwargs):
        assert not inside["step"], "the controllable set was computed inside step()"
        inside["calls"] += 1
        return original(self, *args, **kwargs)

    monkeypatch.setattr(BackwardPass, "bounds", counted)
    t, worst, retimed = 0.0, 0.0, False
    while not scaling.finished and t < 6.0:
        limits = a0 * (0.7 if t >= 0.3 else 1.0)
        if t >= 0.6 and not retimed:
            scaling.retime(1.5)
            retimed = True
        inside["step"] = True
        out = scaling.step(limits)
        inside["step"] = False
        assert out.status is not FilterStatus.UNFOLLOWABLE, t
        speed_ok = np.all(np.abs(out.velocity_rad_s) <= TABLE2.velocity_max_rad_s + 1e-9)
        worst = max(worst, float(np.max(np.abs(out.acceleration_rad_s2) / limits)) - 1.0)
        assert speed_ok, t
        request = scaling.capacity_request
        if request is not None:
            request.compute()  # the worker's share, between cycles
        t += 0.002
    assert scaling.finished
    assert worst <= 1e-6, worst
    assert inside["calls"] >= 2  # the drop and the retime each asked for a set


def test_a_filter_not_deferred_computes_its_set_at_once(improved_table1):
    """Without deferral a drop leaves no set pending after the step (the default)."""
    scaling = AdaptiveScalingFilter(improved_table1, TABLE2, FilterConfig(rate_max=1.5))
    for _ in range(100):
        scaling.step()
    scaling.step(TABLE2.acceleration_max_rad_s2 * 0.7)
    assert scaling.capacity_request is None


def test_compiled_evaluation_equals_the_numpy_reference(improved_table1):
    """PiecewiseEvaluator.many (compiled Horner) equals its numpy power-basis reference at
    seeded random instants, the breaks and points outside the domain (clamped)."""
    evaluator = PiecewiseEvaluator(improved_table1)
    rng = np.random.default_rng(5)
    end = improved_table1.duration_s
    t = np.concatenate([rng.uniform(-0.1, end + 0.1, 500), improved_table1.breaks_s])
    for got, want in zip(evaluator.many(t), evaluator.many_reference(t)):
        assert np.allclose(got, want, rtol=1e-12, atol=1e-12)
