"""The vectorised Newton-Euler torques against Drake's inverse dynamics, one state per call."""

from __future__ import annotations

import numpy as np
import pytest

from ur5e.model import load_model
from ur5e.newton_euler import inverse_dynamics_points

RNG_SEED = 20261221


@pytest.mark.parametrize("payload_kg, offset_m", [(0.0, (0.0, 0.0, 0.0)),
                                                  (5.0, (0.0, 0.0, 0.0)),
                                                  (2.0, (0.03, -0.02, 0.1))])
def test_torques_equal_drake_inverse_dynamics(payload_kg, offset_m):
    """At seeded random states (|q|, |qd| <= 3, |qdd| <= 20) the torques equal Drake's to
    1e-9 N m, with the payload wherever it sits on the flange."""
    rng = np.random.default_rng(RNG_SEED)
    q, qd, qdd = (rng.uniform(-lim, lim, (200, 6)) for lim in (3.0, 3.0, 20.0))
    expected = load_model(payload_kg, offset_m).inverse_dynamics_batch(q, qd, qdd)
    got = inverse_dynamics_points(q, qd, qdd, payload_kg, offset_m)
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-9)


def test_still_arm_needs_its_gravity_torque_only():
    """At rest the torques are the gravity torques Drake gives, and none on the first
    joint, whose axis is vertical."""
    rng = np.random.default_rng(RNG_SEED + 1)
    q = rng.uniform(-3.0, 3.0, (20, 6))
    zero = np.zeros_like(q)
    model = load_model(1.0)
    gravity = np.array([model.gravity_torque(row) for row in q])
    still = inverse_dynamics_points(q, zero, zero, 1.0)
    np.testing.assert_allclose(still, gravity, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(still[:, 0], 0.0, rtol=0.0, atol=1e-9)
