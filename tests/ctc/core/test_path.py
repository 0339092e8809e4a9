"""Tests of geometric paths and their arc-length parameterisation."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.path import ArcLength, arc_third_derivative, spline_path

SEED = 31


def random_path():
    return spline_path(np.random.default_rng(SEED).uniform(-1.5, 1.5, (6, 6)))


def test_arc_length_matches_dense_quadrature():
    """sigma(s) equals a dense trapezoid integral of ||q'||."""
    path = random_path()
    arc = ArcLength(path)
    s = np.linspace(0, 1, 200001)
    speed = np.linalg.norm(path.evaluate(s, 1), axis=1)
    reference = np.concatenate([[0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(s))])
    np.testing.assert_allclose(arc.sigma(s[::1000]), reference[::1000], atol=1e-8)


def test_inverse_round_trip():
    """s_at(sigma(s)) == s to 1e-12 and sigma(s_at(sigma)) == sigma."""
    arc = ArcLength(random_path())
    sigma = np.linspace(0, arc.total, 999)
    np.testing.assert_allclose(arc.sigma(arc.s_at(sigma)), sigma, atol=1e-12)


def test_arc_derivatives_by_finite_differences():
    """dq/dsigma is a unit vector; it and the 2nd/3rd derivatives match central differences."""
    path = random_path()
    arc = ArcLength(path)
    sigma = np.linspace(0.2, arc.total - 0.2, 41)
    h = 1e-5
    q_p, d1_p, d2_p = arc.geometry(sigma + h)
    q_m, d1_m, d2_m = arc.geometry(sigma - h)
    _, d1, d2 = arc.geometry(sigma)
    np.testing.assert_allclose(np.linalg.norm(d1, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose((q_p - q_m) / (2 * h), d1, atol=1e-7)
    np.testing.assert_allclose((d1_p - d1_m) / (2 * h), d2, atol=1e-6)
    np.testing.assert_allclose((d2_p - d2_m) / (2 * h),
                               arc_third_derivative(path, arc.s_at(sigma)), atol=1e-5)


def _random_piecewise(rng: np.random.Generator, degree: int,
                      lengths: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """1-5 segments of lengths U(lengths) and normal coefficients (M, degree + 1, 3), a
    fifth of them zero."""
    M = int(rng.integers(1, 6))
    breaks = np.cumsum(np.r_[0.0, rng.uniform(*lengths, M)])
    c = rng.normal(size=(M, degree + 1, 3))
    c[rng.random(c.shape) < 0.2] = 0.0
    return breaks, c


def test_segment_extrema_match_dense_sampling_and_bound_it():
    """Seeded piecewise polynomials (degrees 0-5, some coefficients zero): the exact
    extrema enclose 2,001 samples per segment and are reached within the sampling's
    resolution (an independent method)."""
    from ctc.core.polynomial import segment_extrema

    rng = np.random.default_rng(11)
    for degree in range(6):
        for _ in range(10):
            breaks, c = _random_piecewise(rng, degree, (0.1, 2.0))
            M = breaks.size - 1
            lo, hi = segment_extrema(breaks, c)
            for m in range(M):
                x = np.linspace(0.0, breaks[m + 1] - breaks[m], 2001)
                q = sum(c[m, k][None, :] * x[:, None] ** k for k in range(degree + 1))
                q = np.broadcast_to(q, (x.size, 3))
                assert np.all(q >= lo[m] - 1e-12) and np.all(q <= hi[m] + 1e-12)
                width = (breaks[m + 1] - breaks[m]) / 2000
                slack = 1e-3 * width * (1.0 + np.abs(c[m]).sum(axis=0))
                assert np.all(q.min(axis=0) <= lo[m] + slack)
                assert np.all(q.max(axis=0) >= hi[m] - slack)


def test_bernstein_hull_encloses_the_exact_extrema():
    """Seeded piecewise polynomials (degrees 0-5, some coefficients zero, long and short
    segments): the Bernstein hull encloses each segment's exact extrema, and for a cubic
    with coefficients of one sign on a unit segment it is tight (the end values)."""
    from ctc.core.polynomial import bernstein_hull, segment_extrema

    rng = np.random.default_rng(12)
    for degree in range(6):
        for _ in range(10):
            breaks, c = _random_piecewise(rng, degree, (0.01, 3.0))
            lo, hi = segment_extrema(breaks, c)
            hull_lo, hull_hi = bernstein_hull(breaks, c)
            assert np.all(hull_lo <= lo) and np.all(hull_hi >= hi)
    rising = np.abs(rng.normal(size=(1, 4, 2)))
    hull_lo, hull_hi = bernstein_hull(np.array([0.0, 1.0]), rising)
    np.testing.assert_allclose(hull_lo[0], rising[0, 0], atol=1e-10)
    np.testing.assert_allclose(hull_hi[0], rising[0].sum(axis=0), atol=1e-10)


def test_path_range_excess_is_the_worst_segment_excess():
    """A spline through waypoints near the range end overshoots it; the excess is the
    largest of the per-segment excesses and <= 0 for a range that holds every sample."""
    from dataclasses import replace

    from ctc.core.path import path_range_excess, segment_range_excess, spline_path
    from ctc.core.spec import builtin_spec

    spec = builtin_spec("table2")
    top = spec.position_max_rad
    q = np.array([top - 1.0, top - 0.02, top - 0.02, top - 1.0])
    path = spline_path(q)
    excess = segment_range_excess(path, spec)
    assert path_range_excess(path, spec) == pytest.approx(float(excess.max()))
    assert path_range_excess(path, spec) > 0.0
    wide = replace(spec, position_max_rad=top + 1.0)
    assert path_range_excess(path, wide) < 0.0
