"""The closed-form jerk-limited rest-to-rest profile: ruckig, limits kept, distance reached."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.errors import ConfigError, ProblemError
from ctc.topp.jerk_profile import LineLimits, peak_speed, rest_to_rest_law


def _random_case(rng: np.random.Generator) -> tuple[float, LineLimits]:
    """A distance and limits spread over four decades each (every profile shape occurs)."""
    return (10 ** rng.uniform(-3, 1),
            LineLimits(10 ** rng.uniform(-1, 1), 10 ** rng.uniform(-1, 2),
                       10 ** rng.uniform(-1, 4)))


def test_duration_equals_ruckigs_single_axis_optimum():
    """Independent method: ruckig's time-optimal rest-to-rest duration, seeded cases."""
    ruckig = pytest.importorskip("ruckig")
    rng = np.random.default_rng(3)
    for case in range(300):
        distance, limits = _random_case(rng)
        inp = ruckig.InputParameter(1)
        inp.current_position, inp.target_position = [0.0], [distance]
        inp.max_velocity, inp.max_acceleration = [limits.speed], [limits.acceleration]
        inp.max_jerk = [limits.jerk]
        trajectory = ruckig.Trajectory(1)
        ruckig.Ruckig(1).calculate(inp, trajectory)
        law = rest_to_rest_law(distance, limits)
        assert law.duration_s == pytest.approx(trajectory.duration, rel=1e-9), (
            f"case {case}: D={distance} {limits}")


def test_law_keeps_every_limit_and_ends_at_rest_at_the_distance():
    """Seeded cases sampled densely: |v| <= V, |a| <= A, |j| = J or 0, rest at both ends."""
    rng = np.random.default_rng(4)
    for _ in range(200):
        distance, limits = _random_case(rng)
        law = rest_to_rest_law(distance, limits)
        t = np.linspace(0.0, law.duration_s, 4001)
        end = law.breaks_s[-1:]
        assert law.evaluate(end)[0] == pytest.approx(distance, rel=1e-9)
        for order in (1, 2):
            assert abs(law.evaluate(end, order)[0]) <= 1e-9 * max(1.0, limits.speed)
            assert abs(law.evaluate(law.breaks_s[:1], order)[0]) == 0.0
        assert np.max(np.abs(law.evaluate(t, 1))) <= limits.speed * (1 + 1e-9)
        assert np.max(np.abs(law.evaluate(t, 2))) <= limits.acceleration * (1 + 1e-9)
        assert np.all(np.diff(law.evaluate(t)) >= -1e-12), "the law never moves backwards"
        jerk = np.abs(law.coefficients[:, 3] * 6.0)
        assert np.all(np.isclose(jerk, limits.jerk) | (jerk == 0.0))


def _ramp_distance(v: float, limits: LineLimits) -> float:
    """Distance [unit] of the ramps up to v and back down to rest, from phase durations."""
    A, J = limits.acceleration, limits.jerk
    ramp = min(A / J, np.sqrt(v / J))
    return v * (2.0 * ramp + max(v / A - A / J, 0.0))


def test_peak_speed_against_bisection_on_the_travelled_distance():
    """Independent method: the peak is the largest v <= V whose ramps up and down fit in D
    (bisection on the ramp distance v T(v), T summed from the phase durations)."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        distance, limits = _random_case(rng)
        lo, hi = 0.0, limits.speed
        if _ramp_distance(hi, limits) > distance:
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if _ramp_distance(mid, limits) <= distance else (lo, mid)
        assert peak_speed(distance, limits) == pytest.approx(hi, rel=1e-9)


def test_bad_input_raises_the_toolkits_errors():
    """A non-positive distance or limit raises with the offending value."""
    with pytest.raises(ProblemError, match="distance"):
        rest_to_rest_law(0.0, LineLimits(1.0, 1.0, 1.0))
    with pytest.raises(ConfigError, match="jerk"):
        LineLimits(1.0, 1.0, -2.0)
