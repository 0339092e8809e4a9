"""Interval arithmetic: every operation's enclosure holds every value its arguments allow."""

from __future__ import annotations

import numpy as np

from ur5e.intervals import Interval, interval_cos, interval_sin

RNG_SEED = 20261221


def _random_intervals(rng: np.random.Generator, count: int, scale: float) -> Interval:
    centre = rng.uniform(-scale, scale, count)
    radius = rng.exponential(scale / 4.0, count)
    return Interval(centre - radius, centre + radius)


def _points_in(rng: np.random.Generator, x: Interval, per: int) -> np.ndarray:
    """(per, count) points inside each interval, its two ends among them."""
    u = rng.uniform(0.0, 1.0, (per, x.lo.size))
    u[0], u[1] = 0.0, 1.0
    return np.clip(x.lo + u * (x.hi - x.lo), x.lo, x.hi)


def _inside(values: np.ndarray, x: Interval) -> bool:
    return bool(np.all((values >= x.lo) & (values <= x.hi)))


def test_sums_products_and_squares_enclose_every_value():
    """x + y, x - y, x * y, 3.5 x, -2 x and x^2 at seeded random points of seeded random
    intervals lie inside the computed enclosures."""
    rng = np.random.default_rng(RNG_SEED)
    x, y = _random_intervals(rng, 500, 3.0), _random_intervals(rng, 500, 3.0)
    px, py = _points_in(rng, x, 40), _points_in(rng, y, 40)
    assert _inside(px + py, x + y)
    assert _inside(px - py, x - y)
    assert _inside(px * py, x * y)
    assert _inside(3.5 * px, x * 3.5)
    assert _inside(-2.0 * px, x * -2.0)
    assert _inside(px * px, x.square())
    assert np.all(x.square().lo >= 0.0)


def test_sine_and_cosine_enclose_every_value_and_their_peaks():
    """sin and cos of seeded random intervals (some wider than 2 pi) hold the functions'
    values at random points, and +-1 whenever a peak lies inside."""
    rng = np.random.default_rng(RNG_SEED + 1)
    x = _random_intervals(rng, 2000, 10.0)
    p = _points_in(rng, x, 60)
    s, c = interval_sin(x), interval_cos(x)
    assert _inside(np.sin(p), s)
    assert _inside(np.cos(p), c)
    peak = np.pi / 2 + 2 * np.pi * np.ceil((x.lo - np.pi / 2) / (2 * np.pi))
    assert np.all(s.hi[peak <= x.hi] == 1.0)
    assert np.all((s.lo >= -1.0) & (s.hi <= 1.0))


def test_a_point_stays_a_point_up_to_rounding():
    """A degenerate interval's sine is its sine within a few ulps (outward rounding)."""
    x = Interval.point(np.array([0.3, -1.2, 2.0]))
    s = interval_sin(x)
    assert np.all(s.hi - s.lo <= 1e-15)
    assert _inside(np.sin(x.lo), s)
