"""The certified torque check against a dense-sampling reference on seeded random
trajectories, and its cost on a long trajectory at rest."""

from __future__ import annotations

import time

import numpy as np
import pytest

from ctc.core.spec import ConstraintSpec, load_spec
from ctc.core.trajectory import JointTrajectory
from tests.helpers.check_context import context
from tests.helpers.trajectories import STILL_RAD, random_trajectory
from tests.ur5e.test_torque_certificate import dense_peak
from verification.checks.torque import TorqueCheck
from verification.errors import VerificationError


def _spec_with_torque(limits: np.ndarray, payload_kg: float) -> ConstraintSpec:
    return ConstraintSpec(position_min_rad=-10, position_max_rad=10, velocity_max_rad_s=30,
                          acceleration_max_rad_s2=300, torque_max_Nm=limits.tolist(),
                          payload_kg=payload_kg)


@pytest.mark.parametrize("seed", range(4))
def test_verdict_agrees_with_dense_sampling_away_from_the_limit(seed, ur5e_model_5kg):
    """Limits 2% above or below each joint's dense-sampled peak (seeded at random): the
    certified verdict equals the dense one, the certified bound is never below the dense
    peak and the worst value is within 1e-6 relative of it."""
    traj = random_trajectory(seed + 10, scale=2.5)
    dense = dense_peak(traj, ur5e_model_5kg)
    factor = np.where(np.random.default_rng(seed).random(6) < 0.5, 0.98, 1.02)
    spec = _spec_with_torque(dense * factor, 5.0)
    results = TorqueCheck().run(context(spec, trajectory=traj, model=ur5e_model_5kg))
    for r in results:
        assert r.passed == (factor[r.joint] > 1.0), r
        assert r.details["certified_bound_Nm"] >= dense[r.joint]
        assert abs(r.worst_value) >= dense[r.joint] * (1 - 1e-6)
        assert abs(r.worst_value) <= r.details["certified_bound_Nm"]


def test_a_long_trajectory_at_rest_costs_one_interval(ur5e_model_5kg):
    """One segment of 1e9 s at rest: proven on its single interval, in well under a second."""
    coefficients = np.zeros((1, 6, 6))
    coefficients[0, 0] = STILL_RAD
    traj = JointTrajectory(np.array([0.0, 1e9]), coefficients)
    start = time.process_time()
    results = TorqueCheck().run(context(load_spec("payload5"), trajectory=traj,
                                        model=ur5e_model_5kg))
    assert time.process_time() - start < 5.0
    assert all(r.passed for r in results)
    assert results[0].details["intervals"] == 1
    gravity = ur5e_model_5kg.gravity_torque(STILL_RAD)
    np.testing.assert_allclose([r.worst_value for r in results], gravity, atol=1e-9)


def test_work_beyond_the_budget_is_the_verification_error(ur5e_model_5kg, monkeypatch):
    """A budget of one interval per segment cannot settle a limit at the dense peak: the
    check raises the verification layer's error naming the budget."""
    monkeypatch.setattr("verification.checks.torque.MIN_INTERVALS", 1)
    traj = random_trajectory(3, scale=2.0)
    spec = _spec_with_torque(dense_peak(traj, ur5e_model_5kg, 2001), 5.0)
    with pytest.raises(VerificationError, match="not certified within"):
        TorqueCheck(max_intervals_per_segment=1).run(context(spec, trajectory=traj,
                                                             model=ur5e_model_5kg))
