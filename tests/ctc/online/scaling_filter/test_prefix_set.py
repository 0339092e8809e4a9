"""The first controllable set computed on a reference's prefix (``kept_from_s``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ctc.core.spec import load_spec
from ctc.core.waypoints import TABLE1
from ctc.errors import ProblemError
from ctc.online.replanning import critical_reference
from ctc.online.scaling_filter.config import FilterConfig, FilterStatus
from ctc.online.scaling_filter.filter import AdaptiveScalingFilter
from ctc.online.scaling_filter.reference import segment_usage

KINEMATIC = replace(load_spec("table2"), torque_max_Nm=None)
RATE_ONE = FilterConfig(rate_max=1.0)
DT = RATE_ONE.period_s


def play(scaling: AdaptiveScalingFilter, limits_at, max_time_s: float = 6.0) -> list:
    """(t, rated accelerations (n,), output) of every cycle until the filter finishes."""
    out, t = [], 0.0
    while not scaling.finished and t < max_time_s:
        out.append((t, limits_at(t), scaling.step(limits_at(t))))
        t += DT
    return out


def worst_excess(cycles: list) -> float:
    """Largest (|qdd_i| - a_i,0) / a_i,0 or |qd_i| / v_i - 1 over the setpoints (no
    derating in the spec used here)."""
    return max(float(max(np.max(np.abs(o.acceleration_rad_s2) / a - 1.0),
                         np.max(np.abs(o.velocity_rad_s) / KINEMATIC.velocity_max_rad_s - 1.0)))
               for _, a, o in cycles)


def assert_continuous(cycles: list) -> None:
    """Consecutive setpoints obey q' = qd (trapezoid rule, to dt^2 max |qdd|)."""
    q = np.array([o.position_rad for _, _, o in cycles])
    qd = np.array([o.velocity_rad_s for _, _, o in cycles])
    qdd = np.array([o.acceleration_rad_s2 for _, _, o in cycles])
    dq = q[1:] - q[:-1] - 0.5 * DT * (qd[1:] + qd[:-1])
    assert np.max(np.abs(dq)) <= DT * DT * np.max(np.abs(qdd)) + 1e-9


@pytest.fixture(scope="module")
def heavy_first() -> tuple:
    """A two-segment critical reference and a spec at 90% of table2's accelerations: its
    first segment leaves them at rate 1, its second keeps them less the lookahead margin."""
    w = TABLE1.positions_rad
    reference = critical_reference(np.vstack([w[0], w[1], 0.5 * (w[1] + w[2])]),
                                   replace(KINEMATIC, acceleration_max_rad_s2=0.98
                                           * KINEMATIC.acceleration_max_rad_s2),
                                   np.zeros(6), np.zeros(6))
    tight = replace(KINEMATIC, acceleration_max_rad_s2=0.9 * KINEMATIC.acceleration_max_rad_s2)
    usage, _ = segment_usage(reference, np.zeros(6))
    limit = np.asarray(tight.acceleration_max_rad_s2)
    assert np.any(usage[0] > limit) and np.all(usage[1] <= (1 - RATE_ONE.lookahead_margin) * limit)
    return reference, tight


def test_prefix_set_plays_within_the_limits_as_fast_as_the_whole_set(heavy_first):
    """Played with the set of its first segment only, the reference keeps the limits at
    every setpoint, never reports an excess, ends at its goal and takes the time the set
    of the whole reference gives for rates up to 1 (to two cycles)."""
    reference, tight = heavy_first
    limit = np.asarray(tight.acceleration_max_rad_s2)
    prefix = AdaptiveScalingFilter(reference, tight, RATE_ONE,
                                   kept_from_s=float(reference.breaks_s[1]))
    whole = AdaptiveScalingFilter(reference, tight, RATE_ONE)
    assert prefix._capacity._pass.grid.s[-1] == pytest.approx(reference.breaks_s[1])
    runs = [play(f, lambda t: limit) for f in (prefix, whole)]
    for cycles in runs:
        assert worst_excess(cycles) <= 1e-9
        assert all(o.status is not FilterStatus.UNFOLLOWABLE for _, _, o in cycles)
        assert np.allclose(cycles[-1][2].position_rad, reference.position(reference.end_time_s),
                           atol=1e-9)
        assert_continuous(cycles)
    assert abs(runs[0][-1][0] - runs[1][-1][0]) <= 2 * RATE_ONE.period_s + 1e-12
    assert min(o.rate for _, _, o in runs[0]) < 0.99  # the set did slow it


def test_prefix_set_gives_way_to_the_whole_reference_after_a_drop(heavy_first):
    """A 20% drop mid-motion is kept from that cycle on with the prefix's first set: the
    set for the new limits is the whole reference's."""
    reference, tight = heavy_first
    a0 = np.asarray(tight.acceleration_max_rad_s2)

    def limits(t: float) -> np.ndarray:
        return a0 * (0.8 if t >= 0.2 else 1.0)

    scaling = AdaptiveScalingFilter(reference, tight, RATE_ONE,
                                    kept_from_s=float(reference.breaks_s[1]))
    cycles = play(scaling, limits)
    assert worst_excess(cycles) <= 1e-9
    assert scaling._capacity._pass is scaling._capacity._whole
    assert_continuous(cycles)


def test_kept_from_must_be_an_interior_break(heavy_first):
    """An instant that is not an interior break of the reference is refused with its value."""
    reference, tight = heavy_first
    for bad in (0.1234, float(reference.breaks_s[0]), float(reference.breaks_s[-1])):
        with pytest.raises(ProblemError, match="kept_from_s"):
            AdaptiveScalingFilter(reference, tight, RATE_ONE, kept_from_s=bad)
