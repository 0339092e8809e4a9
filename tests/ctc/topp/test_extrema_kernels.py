"""The compiled per-segment extrema against the numpy reference (companion matrices)."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.trajectory import JointTrajectory
from ctc.topp.extrema_kernels import segment_abs_max_compiled, segment_range
from ctc.topp.feasibility import polynomial_range, segment_abs_max


def random_piecewise(seed: int, segments: int = 5, terms: int = 6) -> JointTrajectory:
    """Seeded random piecewise polynomial: intervals 1 ms .. 2 s, coefficients spread over
    orders of magnitude (several extrema inside most segments)."""
    rng = np.random.default_rng(seed)
    h = np.exp(rng.uniform(np.log(1e-3), np.log(2.0), segments))
    start = rng.uniform(-1, 1)
    breaks = np.concatenate([[start], start + np.cumsum(h)])
    powers = h[:, None, None] ** np.arange(terms)[None, :, None]
    scale = 10.0 ** rng.uniform(-2, 2, (segments, 1, 1)) / powers
    c = rng.normal(size=(segments, terms, 6)) * scale
    return JointTrajectory(breaks, c)


@pytest.mark.parametrize("seed", range(20))
def test_range_and_abs_max_match_the_reference(seed):
    """Min, max (order 0) and max |d^k q| (k = 1, 2) per segment equal the numpy
    reference's to 1e-9 of the segment's scale, on seeded random quintics."""
    trajectory = random_piecewise(seed)
    lo, hi = segment_range(trajectory.breaks_s, trajectory.coefficients, 0)
    lo_ref, hi_ref = polynomial_range(trajectory.breaks_s, trajectory.coefficients)
    scale = np.maximum(np.abs(lo_ref), np.abs(hi_ref)) + 1e-300
    assert np.max(np.abs(lo - lo_ref) / scale) <= 1e-9
    assert np.max(np.abs(hi - hi_ref) / scale) <= 1e-9
    for order in (1, 2):
        reference, _ = segment_abs_max(trajectory, order)
        compiled = segment_abs_max_compiled(trajectory.breaks_s, trajectory.coefficients, order)
        assert np.max(np.abs(compiled - reference) / (reference + 1e-300)) <= 1e-9


@pytest.mark.parametrize("seed", range(5))
def test_range_bounds_dense_samples(seed):
    """No dense sample of a segment lies outside its range, and the range is reached to
    1e-6 of its scale by the samples (an independent method)."""
    trajectory = random_piecewise(seed, terms=6)
    lo, hi = segment_range(trajectory.breaks_s, trajectory.coefficients, 0)
    b = trajectory.breaks_s
    for m in range(b.size - 1):
        x = np.linspace(0.0, b[m + 1] - b[m], 20001)
        values = (x[:, None, None] ** np.arange(6)[None, :, None]
                  * trajectory.coefficients[m][None]).sum(axis=1)
        scale = np.max(np.abs(values)) + 1e-300
        assert np.all(values >= lo[m] - 1e-12 * scale) and np.all(values <= hi[m] + 1e-12 * scale)
        assert np.max(np.abs(values.min(axis=0) - lo[m])) <= 1e-6 * scale
        assert np.max(np.abs(values.max(axis=0) - hi[m])) <= 1e-6 * scale


def test_low_degrees_and_constant_segments():
    """Lines, constants and a cubic with a double root are handled exactly."""
    c = np.zeros((3, 4, 1))
    c[0, :2, 0] = [1.0, -2.0]          # line 1 - 2x on [0, 1]
    c[1, 0, 0] = 3.0                   # constant
    c[2, :, 0] = [0.0, 0.0, -1.0, 1.0]  # x^2 (x - 1): min at 2/3 on [0, 2]
    breaks = np.array([0.0, 1.0, 2.0, 4.0])
    lo, hi = segment_range(breaks, c, 0)
    assert lo[:, 0] == pytest.approx([-1.0, 3.0, -4.0 / 27.0], abs=1e-15)
    assert hi[:, 0] == pytest.approx([1.0, 3.0, 4.0], abs=1e-15)
