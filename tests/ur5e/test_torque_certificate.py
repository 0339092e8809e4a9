"""The torque certificate's pieces against dense sampling and finite differences, and its
work budget."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.trajectory import JointTrajectory
from tests.helpers.trajectories import random_trajectory
from ur5e.errors import TorqueCertificateError
from ur5e.torque_certificate import (
    Subintervals,
    certify_torque,
    coarse_torque_bound,
    curvature_enclosure,
    derivative_enclosures,
    envelope,
)

RNG_SEED = 20261223


def _random_subintervals(trajectory: JointTrajectory, rng: np.random.Generator, count: int
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(count,) segment indices and local ends a < b [s] inside those segments."""
    seg = rng.integers(0, trajectory.num_segments, count)
    h = np.diff(trajectory.breaks_s)[seg]
    u = np.sort(rng.uniform(0.0, 1.0, (count, 2)), axis=1)
    return seg, u[:, 0] * h, u[:, 1] * h


def _dense_local(trajectory, model, seg: int, a: float, b: float, count: int = 201):
    """Torque (count, n) at ``count`` local instants of [a, b] of one segment, the instants
    and q .. qdd there."""
    s = np.linspace(a, b, count)
    t = trajectory.breaks_s[seg] + s
    q, qd, qdd = (trajectory.evaluate(np.clip(t, trajectory.breaks_s[seg],
                                              trajectory.breaks_s[seg + 1]), o)
                  for o in range(3))
    return s, model.inverse_dynamics_batch(q, qd, qdd), (q, qd, qdd)


@pytest.mark.parametrize("seed", range(2))
def test_derivative_enclosures_hold_dense_values(seed):
    """Over seeded random sub-intervals, q .. snap at 201 instants lie in the enclosures."""
    traj = random_trajectory(seed, scale=2.0)
    rng = np.random.default_rng(RNG_SEED + seed)
    seg, a, b = _random_subintervals(traj, rng, 30)
    enclosures = derivative_enclosures(traj, seg, a, b)
    for k in range(seg.size):
        t = traj.breaks_s[seg[k]] + np.linspace(a[k], b[k], 201)[1:-1]
        for order, e in enumerate(enclosures):
            values = traj.evaluate(t, order)
            assert np.all(values >= e.lo[k]) and np.all(values <= e.hi[k]), (k, order)


@pytest.mark.parametrize("seed", range(2))
def test_curvature_and_envelope_never_below_the_dense_torque(seed, ur5e_model_5kg):
    """On seeded random sub-intervals (5 kg payload), d2tau/dt2 by central differences of
    Drake's torque lies in the curvature enclosure, and the envelope from the end values
    holds every densely sampled torque."""
    traj = random_trajectory(seed, scale=2.0)
    rng = np.random.default_rng(RNG_SEED + 10 + seed)
    seg, a, b = _random_subintervals(traj, rng, 20)
    model = ur5e_model_5kg
    ends_a = np.array([_dense_local(traj, model, s, x, x, 1)[1][0] for s, x in zip(seg, a)])
    ends_b = np.array([_dense_local(traj, model, s, x, x, 1)[1][0] for s, x in zip(seg, b)])
    ivs = Subintervals(seg, a, b, ends_a, ends_b)
    c_lo, c_hi = curvature_enclosure(traj, ivs, 5.0, (0.0, 0.0, 0.0))
    upper, lower = envelope(ends_a, ends_b, b - a, c_lo, c_hi)
    for k in range(seg.size):
        s, tau, _ = _dense_local(traj, model, seg[k], a[k], b[k])
        ds = s[1] - s[0]
        second = (tau[2:] - 2 * tau[1:-1] + tau[:-2]) / ds**2
        slack = 1e-3 * (1.0 + np.abs(second))
        assert np.all(second >= c_lo[k] - slack) and np.all(second <= c_hi[k] + slack), k
        assert np.all(tau <= upper[k] + 1e-9) and np.all(tau >= lower[k] - 1e-9), k


def dense_peak(traj: JointTrajectory, model, count: int = 20001) -> np.ndarray:
    t = np.linspace(traj.start_time_s, traj.end_time_s, count)
    tau = model.inverse_dynamics_batch(traj.position(t), traj.velocity(t),
                                       traj.acceleration(t))
    return np.abs(tau).max(axis=0)


def test_work_beyond_the_budget_is_an_error(ur5e_model_5kg):
    """A limit at the peak itself cannot be settled in 40 intervals: the certificate raises
    the toolkit's error naming the budget instead of passing."""
    traj = random_trajectory(3, scale=2.0)
    allowed = dense_peak(traj, ur5e_model_5kg, 2001)
    with pytest.raises(TorqueCertificateError, match="not certified within 40 intervals"):
        certify_torque(traj, ur5e_model_5kg, allowed, np.zeros(6), 40)


@pytest.mark.parametrize("seed", range(2))
def test_coarse_bound_holds_dense_torque_in_every_group(seed, ur5e_model_5kg):
    """Seeded random trajectories cut into seeded groups of segments: the zeroth-order bound
    of each group is at least every densely sampled |tau| in it."""
    traj = random_trajectory(seed + 30, segments=9, scale=2.0)
    rng = np.random.default_rng(RNG_SEED + 40 + seed)
    starts = np.concatenate([[0], np.sort(rng.choice(np.arange(1, 9), 3, replace=False))])
    bound = coarse_torque_bound(traj, ur5e_model_5kg, starts)
    ends = np.append(starts[1:], traj.num_segments)
    for g, (first, last) in enumerate(zip(starts, ends)):
        t = np.linspace(traj.breaks_s[first], traj.breaks_s[last], 2001)
        tau = ur5e_model_5kg.inverse_dynamics_batch(traj.position(t), traj.velocity(t),
                                                    traj.acceleration(t))
        assert np.all(np.abs(tau) <= bound[g]), g
