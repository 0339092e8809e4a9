"""The compiled Newton-Euler path coefficients against Drake and the numpy reference."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.topp.newton_euler_kernels import newton_euler_path_coefficients
from ur5e.model import load_model
from ur5e.newton_euler import inverse_dynamics_points

RNG_SEED = 20261221


def random_points(seed: int, count: int = 60) -> tuple[np.ndarray, ...]:
    """Seeded (q, q', q'') rows with |q| <= 3, |q'| <= 3, |q''| <= 20."""
    rng = np.random.default_rng(seed)
    return tuple(rng.uniform(-lim, lim, (count, 6)) for lim in (3.0, 3.0, 20.0))


@pytest.mark.parametrize("payload_kg, offset_m", [(0.0, (0.0, 0.0, 0.0)),
                                                  (5.0, (0.0, 0.0, 0.0)),
                                                  (2.0, (0.03, -0.02, 0.1))])
def test_path_coefficients_equal_drake(payload_kg, offset_m) -> None:
    """m, c, g equal Drake's M q', M q'' + C q' q' and gravity torque to 1e-9 (relative to
    the largest entry) at seeded random points, with and without payload."""
    q, dq, ddq = random_points(RNG_SEED)
    model = load_model(payload_kg, offset_m)
    expected = model.path_torque_coefficients_batch(q, dq, ddq)
    got = newton_euler_path_coefficients(q, dq, ddq, payload_kg, offset_m)
    for name, e, x in zip("mcg", expected, got):
        scale = max(1.0, float(np.max(np.abs(e))))
        np.testing.assert_allclose(x, e, rtol=0.0, atol=1e-9 * scale, err_msg=name)


def test_path_coefficients_reassemble_reference_inverse_dynamics() -> None:
    """m sdd + c sd^2 + g equals the numpy Newton-Euler reference's torque at the motion
    q, qd = q' sd, qdd = q' sdd + q'' sd^2 (an independent use of the same recursion)."""
    q, dq, ddq = random_points(RNG_SEED + 1)
    rng = np.random.default_rng(RNG_SEED + 2)
    sd, sdd = rng.uniform(0.0, 2.0, (60, 1)), rng.uniform(-3.0, 3.0, (60, 1))
    m, c, g = newton_euler_path_coefficients(q, dq, ddq, 1.5, (0.0, 0.01, 0.05))
    tau = inverse_dynamics_points(q, dq * sd, dq * sdd + ddq * sd**2, 1.5, (0.0, 0.01, 0.05))
    np.testing.assert_allclose(m * sdd + c * sd**2 + g, tau, rtol=1e-10, atol=1e-9)
