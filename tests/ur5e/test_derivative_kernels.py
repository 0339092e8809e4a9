"""The certificate's compiled Horner kernels against their numpy references, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.trajectory import JointTrajectory
from tests.helpers.trajectories import random_trajectory
from ur5e.torque_certificate import (
    derivative_enclosures,
    derivative_enclosures_reference,
    local_derivatives,
    local_derivatives_reference,
)

RNG_SEED = 20261221


def _cubic(seed: int) -> JointTrajectory:
    """A seeded random cubic Hermite trajectory (degree 3: fewer orders than the jets)."""
    rng = np.random.default_rng(seed)
    breaks = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.3, 7))])
    return JointTrajectory.from_cubic_hermite(breaks, rng.uniform(-2.0, 2.0, (8, 6)),
                                              rng.normal(0.0, 1.0, (8, 6)))


@pytest.mark.parametrize("seed", range(3))
def test_local_derivatives_equal_the_reference(seed):
    """At seeded random local times (negative, zero, inside, past the end), the compiled
    derivatives and rounding bounds of a quintic and a cubic equal numpy's bit for bit."""
    rng = np.random.default_rng(RNG_SEED + seed)
    for traj in (random_trajectory(seed, segments=9, scale=2.0), _cubic(seed)):
        seg = rng.integers(0, traj.num_segments, 40)
        s = rng.uniform(-0.1, 0.5, 40)
        s[:3] = 0.0
        for orders in (3, 4, 6, 7):
            got, got_err = local_derivatives(traj, seg, s, orders)
            want, want_err = local_derivatives_reference(traj, seg, s, orders)
            assert np.array_equal(got, want) and np.array_equal(got_err, want_err)


@pytest.mark.parametrize("seed", range(3))
def test_derivative_enclosures_equal_the_reference(seed):
    """Over seeded random sub-intervals (and whole segments), the compiled enclosures of
    q .. snap equal numpy's bit for bit."""
    rng = np.random.default_rng(RNG_SEED + 10 + seed)
    for traj in (random_trajectory(seed, segments=9, scale=2.0), _cubic(seed)):
        h = np.diff(traj.breaks_s)
        seg = rng.integers(0, traj.num_segments, 40)
        u = np.sort(rng.uniform(0.0, 1.0, (40, 2)), axis=1)
        whole = np.arange(traj.num_segments)
        for seg_k, a, b in ((seg, u[:, 0] * h[seg], u[:, 1] * h[seg]),
                            (whole, np.zeros(whole.size), h)):
            got = derivative_enclosures(traj, seg_k, a, b)
            want = derivative_enclosures_reference(traj, seg_k, a, b)
            assert len(got) == len(want)
            for g, w in zip(got, want):
                assert np.array_equal(g.lo, w.lo) and np.array_equal(g.hi, w.hi)
