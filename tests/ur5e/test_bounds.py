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


def test_dynamics_terms_rebuild_torque_coefficients(ur5e_model) -> None:
    """m = M q', c = M q'' + bias from the cached terms equal the batch coefficients."""
    rng = np.random.default_rng(4)
    q, dq, ddq = (rng.standard_normal((20, 6)) for _ in range(3))
    M, bias, g = ur5e_model.path_dynamics_terms_batch(q, dq)
    m, c, g_ref = ur5e_model.path_torque_coefficients_batch(q, dq, ddq)
    np.testing.assert_allclose(np.einsum("kij,kj->ki", M, dq), m, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.einsum("kij,kj->ki", M, ddq) + bias, c, rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_array_equal(g, g_ref)
