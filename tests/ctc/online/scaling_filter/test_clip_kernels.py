"""The filter's compiled per-cycle clip against its plain Python reference."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import replace

import numpy as np
import pytest

from ctc.core.kernels import evaluate_kernel
from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.online.scaling_filter.clip_kernels import clip_cycle, filter_cycle
from ctc.online.scaling_filter.config import FilterStatus
from ctc.online.scaling_filter.cycle import Cycle
from ctc.online.scaling_filter.filter import AdaptiveScalingFilter
from ctc.online.scaling_filter.kernels import adaptation_descent, horizon_cycle
from ctc.warmup import warm_up

SEED = 20261221


def cycle_of(scaling: AdaptiveScalingFilter, sigma: float, rate: float) -> Cycle:
    """The cycle the filter's step would clip at (sigma, rate)."""
    ev, dt = scaling._eval, scaling.config.period_s
    sigma_next = min(sigma + rate * dt, ev.end_s)
    Q, V, A = ev.many(np.array([sigma, sigma_next]))
    return Cycle.start(sigma, rate, dt, Q, V, A, sigma_next)


def compare_random_cycles(scaling: AdaptiveScalingFilter, rng: np.random.Generator,
                          count: int) -> Counter:
    """Clip ``count`` seeded random cycles (state, limits, H(s)'s proposal) both ways and
    require the same status and path acceleration, interval and excess to 1e-9; returns
    the statuses seen."""
    spec = scaling.spec
    seen: Counter = Counter()
    ev = scaling._eval
    for _ in range(count):
        scaling.set_limits(spec.acceleration_max_rad_s2 * rng.uniform(0.25, 1.3, 6))
        scaling._capacity.take_ready()
        sigma = float(rng.uniform(ev.start_s, ev.end_s))
        rate = float(rng.choice([rng.uniform(0.0, 2.2), 1.0, 0.0]))
        nominal = float(rng.normal(0.0, 30.0))
        steady = bool(rng.random() < 0.2)
        cycle = cycle_of(scaling, sigma, rate)
        got = scaling._clipper.clip_compiled(cycle, scaling._limits, nominal, steady)
        want = scaling._clipper.clip_reference(cycle, scaling._limits, nominal, steady)
        if got is None:  # the excess path: the reference's alone (it moves the set)
            seen["reference"] += 1
            continue
        assert got.status is want.status, (sigma, rate, nominal, steady)
        for name in ("rate_dot_per_s", "lower_per_s", "upper_per_s", "excess"):
            g, w = getattr(got, name), getattr(want, name)
            if math.isinf(w):
                assert g == w, name
            else:
                assert abs(g - w) <= 1e-9 * max(1.0, abs(w)), (name, g, w)
        seen[want.status] += 1
    return seen


@pytest.mark.parametrize("derated", (False, True))
def test_clip_kernel_matches_reference_kinematic(improved_table1: JointTrajectory,
                                                 table2: ConstraintSpec,
                                                 table2_derated: ConstraintSpec,
                                                 derated: bool) -> None:
    """Without torque rows the compiled clip equals the reference at seeded random states,
    limits and proposals, under a uniform set, a computed set and a deferred one."""
    spec = replace(table2_derated if derated else table2, torque_max_Nm=None)
    rng = np.random.default_rng(SEED + derated)
    seen: Counter = Counter()
    for rate_max, deferred in ((1.0, False), (2.0, False), (2.0, True)):
        scaling = AdaptiveScalingFilter(improved_table1, spec)
        scaling.defer_capacity(deferred)
        scaling.retime(rate_max)
        seen += compare_random_cycles(scaling, rng, 60)
    for status in (FilterStatus.NOMINAL, FilterStatus.CLIPPED, FilterStatus.UNFOLLOWABLE):
        assert seen[status] > 0, seen


def test_clip_kernel_matches_reference_with_torque(improved_table1: JointTrajectory,
                                                   table2: ConstraintSpec,
                                                   ur5e_model) -> None:
    """With the torque rows (compiled Newton-Euler terms against Drake's in the reference)
    the compiled clip equals the reference, braking while an exact set is pending too."""
    rng = np.random.default_rng(SEED + 7)
    seen: Counter = Counter()
    for rate_max, deferred in ((1.0, True), (2.0, True), (2.0, False)):
        scaling = AdaptiveScalingFilter(improved_table1, table2, model=ur5e_model)
        scaling.defer_capacity(deferred)
        scaling.retime(rate_max)
        seen += compare_random_cycles(scaling, rng, 60)
    assert seen[FilterStatus.CLIPPED] > 0 and seen[FilterStatus.UNFOLLOWABLE] > 0, seen
    assert seen[FilterStatus.BRAKING_AT_LIMIT] > 0, seen


def test_no_kernel_compiles_inside_a_step(improved_table1: JointTrajectory,
                                          table2: ConstraintSpec, ur5e_model) -> None:
    """After the warm-up, playing a reference through a limit drop and a retime adds no
    specialisation to the kernels a step calls (none compiles inside the loop)."""
    warm_up()
    kernels = (filter_cycle, clip_cycle, evaluate_kernel, adaptation_descent, horizon_cycle)
    before = [len(k.signatures) for k in kernels]
    scaling = AdaptiveScalingFilter(improved_table1, table2, model=ur5e_model)
    scaling.defer_capacity(True)
    low = table2.acceleration_max_rad_s2 * 0.7
    for k in range(300):
        if k == 100:
            scaling.retime(2.0)
        limits = table2.acceleration_max_rad_s2 if k < 50 else low
        scaling.step(limits)
        request = scaling.capacity_request
        if request is not None and k % 7 == 0:
            request.compute()
    assert [len(k.signatures) for k in kernels] == before


@pytest.mark.parametrize("torque", (False, True))
def test_compiled_step_matches_step_reference(improved_table1: JointTrajectory,
                                              table2_derated: ConstraintSpec, ur5e_model,
                                              torque: bool) -> None:
    """A filter stepped by the compiled cycle commands the statuses, positions, velocities,
    reference times and rates of one stepped from the plain parts to 1e-9 through a 35%
    limit drop, a retime to rate 2 and a partial recovery; the path acceleration, the
    accelerations and theta to 1e-7: rounding (Horner against the power basis) crossing a
    kink of Eq. 15's relu terms moves one gradient step by ~1e-8 for a few cycles, and
    H(s)'s proposal with it, before the difference decays again."""
    spec = table2_derated if torque else replace(table2_derated, torque_max_Nm=None)
    model = ur5e_model if torque else None
    compiled = AdaptiveScalingFilter(improved_table1, spec, model=model)
    plain = AdaptiveScalingFilter(improved_table1, spec, model=model)
    rated = spec.acceleration_max_rad_s2
    statuses: Counter = Counter()
    for k in range(900):
        if k == 250:
            compiled.retime(2.0)
            plain.retime(2.0)
        limits = rated if k < 60 else rated * (0.65 if k < 500 else 0.9)
        got, want = compiled.step(limits), plain.step_reference(limits)
        assert got.status is want.status, k
        for name in ("position_rad", "velocity_rad_s"):
            np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=1e-9,
                                       atol=1e-9, err_msg=f"{name} at cycle {k}")
        np.testing.assert_allclose([got.sigma_s, got.rate], [want.sigma_s, want.rate],
                                   rtol=1e-9, atol=1e-9, err_msg=str(k))
        np.testing.assert_allclose([*got.acceleration_rad_s2, got.rate_dot_per_s, *got.theta],
                                   [*want.acceleration_rad_s2, want.rate_dot_per_s,
                                    *want.theta], rtol=1e-7, atol=1e-7, err_msg=str(k))
        statuses[want.status] += 1
        if compiled.finished:
            break
    assert statuses[FilterStatus.CLIPPED] > 0 and statuses[FilterStatus.NOMINAL] > 0, statuses
