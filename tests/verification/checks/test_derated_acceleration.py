"""The velocity-derated acceleration check (Eq. 9): exact demand against dense sampling."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.spec import load_spec
from ctc.core.trajectory import JointTrajectory
from tests.helpers.check_context import context
from tests.helpers.trajectories import (
    BUMP_CENTRE_CURVATURE,
    STILL_RAD,
    bump_trajectory,
    dense,
    random_trajectory,
)
from verification.checks.base import CheckMethod
from verification.checks.derated_acceleration import DeratedAccelerationCheck

SEEDS = range(12)


@pytest.mark.parametrize("seed", SEEDS)
def test_exact_derated_acceleration_matches_dense_sampling(seed):
    """Exact max of |qdd_i| + k ||qd|| (Eq. 9 demand) >= its dense-sampled max, within the
    grid error, and its worst instant reproduces the reported figures."""
    traj = random_trajectory(seed)
    spec = load_spec("table2-derated")
    k = spec.velocity_derating_per_s
    results = DeratedAccelerationCheck().run(context(spec, trajectory=traj))
    _, qd = dense(traj, 1)
    _, qdd = dense(traj, 2)
    demand = np.abs(qdd) + np.linalg.norm(qd, axis=1)[:, None] * k[None, :]
    for r in results:
        exact_demand = r.details["demand_rad_s2"]
        peak = demand[:, r.joint].max()
        assert exact_demand >= peak - 1e-10, f"seed {seed} joint {r.joint}"
        assert exact_demand - peak < 1e-5 * max(peak, 1.0), f"seed {seed} joint {r.joint}"
        speed = np.linalg.norm(traj.velocity(r.time_s))
        assert r.limit == pytest.approx(6.28 - k[r.joint] * speed, abs=1e-9)
        assert abs(traj.acceleration(r.time_s)[r.joint] - r.worst_value) < 1e-8 or \
            r.time_s in traj.breaks_s
        assert r.margin == pytest.approx((6.28 - exact_demand) / 6.28)


def test_derated_limit_fails_where_the_static_one_passes():
    """At top speed Eq. 9 binds: 6.0 rad/s^2 at 3 rad/s on one joint passes the static 6.28
    but fails the derated 6.28 - 0.2 * ||qd|| limit."""
    breaks = np.array([0.0, 0.5])
    c = np.zeros((1, 3, 6))
    c[0, 0, :] = STILL_RAD
    c[0, 1, 0] = 3.0
    c[0, 2, 0] = 3.0  # qdd = 6.0 rad/s^2 throughout, qd from 3.0 to 6.0 would be too fast
    traj = JointTrajectory(breaks, c * np.array([1.0, 1.0, 1.0])[None, :, None])
    spec = load_spec("table2-derated")
    r = DeratedAccelerationCheck().run(context(spec, trajectory=traj))[0]
    assert not r.passed
    assert r.time_s == pytest.approx(0.5)
    assert r.limit == pytest.approx(6.28 - 0.2 * 6.0)


@pytest.mark.parametrize("excess", [1.01, 1.000005])
def test_a_violation_inside_a_segment_between_samples_is_found(excess):
    """Eq. 9 on a move that lives only inside a 0.35 ms segment between two 2 kHz samples,
    turning at rest at its peak of 1.01 (and 1.000005) a_i,0, where the stationarity
    condition has a fourfold root: the check fails there and reports the peak."""
    spec = load_spec("table2-derated")
    joint, width = 2, 0.35e-3
    peak = excess * spec.acceleration_max_rad_s2[joint]
    amplitude = peak * width**2 / abs(BUMP_CENTRE_CURVATURE)
    traj = bump_trajectory(STILL_RAD, [(0.0101, width, joint, amplitude)], 0.02)
    result = DeratedAccelerationCheck().run(context(spec, trajectory=traj))[joint]
    assert not result.passed
    assert 0.0101 < result.time_s < 0.0101 + width
    assert result.method is CheckMethod.CERTIFIED
    assert result.details["demand_rad_s2"] == pytest.approx(peak, rel=1e-9)
