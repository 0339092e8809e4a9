"""The configuration-independent torque bounds hold against Drake's dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from ur5e.model import ModelCache


@pytest.mark.parametrize("payload_kg", (0.0, 5.0))
def test_torque_bounds_hold_on_random_states(model_cache: ModelCache, payload_kg: float,
                                             ) -> None:
    """|M_ij|, |g_i|, |C qd|_i and |tau_i| never exceed their bounds (seeded random states)."""
    model = model_cache.get(payload_kg)
    bounds = model.torque_bounds
    rng = np.random.default_rng(11)
    K = 300
    q = rng.uniform(-np.pi, np.pi, (K, 6))
    qd = rng.uniform(-3.2, 3.2, (K, 6)) * rng.uniform(0.0, 1.0, (K, 1))
    qdd = rng.uniform(-10.0, 10.0, (K, 6))
    M, bias, g = model.path_dynamics_terms_batch(q, qd)
    assert np.all(np.abs(M) <= bounds.mass_matrix_abs[None])
    assert np.all(np.abs(g) <= bounds.gravity_abs_Nm[None])
    W = np.sum(np.abs(qd), axis=1)
    assert np.all(np.abs(bias) <= W[:, None] ** 2 * bounds.velocity_product[None])
    tau = model.inverse_dynamics_batch(q, qd, qdd)
    assert np.all(np.abs(tau) <= bounds.torque_abs_Nm(W, np.abs(qdd)))
    # the bounds are not vacuous: some entries come within a factor 3 of them
    assert np.max(np.abs(g) / bounds.gravity_abs_Nm[None]) > 0.3


def test_batch_torque_coefficients_reassemble_inverse_dynamics(ur5e_model) -> None:
    """m sdd + c sd^2 + g from the one-loop batch equals Drake's inverse dynamics at K points."""
    rng = np.random.default_rng(4)
    q, dq, ddq = (rng.standard_normal((20, 6)) for _ in range(3))
    sd, sdd = rng.uniform(0.1, 2.0, (20, 1)), rng.uniform(-3.0, 3.0, (20, 1))
    m, c, g = ur5e_model.path_torque_coefficients_batch(q, dq, ddq)
    tau = ur5e_model.inverse_dynamics_batch(q, dq * sd, dq * sdd + ddq * sd**2)
    np.testing.assert_allclose(m * sdd + c * sd**2 + g, tau, rtol=1e-10, atol=1e-9)
    g_terms = ur5e_model.path_dynamics_terms_batch(q, dq)[2]
    np.testing.assert_array_equal(g, g_terms)
