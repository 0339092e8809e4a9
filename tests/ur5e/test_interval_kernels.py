"""The compiled value-only interval Newton-Euler bound against its numpy reference and Drake."""

from __future__ import annotations

import numpy as np
import pytest

from ur5e.interval_kernels import torque_magnitude_bound, torque_magnitude_bound_reference
from ur5e.intervals import Interval
from ur5e.model import load_model

RNG_SEED = 20261224
PAYLOADS = [(0.0, (0.0, 0.0, 0.0)), (5.0, (0.0, 0.0, 0.0)), (2.0, (0.03, -0.02, 0.1))]


def _random_boxes(rng: np.random.Generator, count: int, q_width_rad: float
                  ) -> tuple[Interval, Interval, Interval]:
    """Seeded boxes (count, 6) of q [rad], qd [rad/s], qdd [rad/s^2]; some degenerate."""
    boxes = []
    for centre_lim, width_lim in ((3.0, q_width_rad), (3.0, 1.0), (20.0, 5.0)):
        centre = rng.uniform(-centre_lim, centre_lim, (count, 6))
        width = rng.uniform(0.0, width_lim, (count, 6))
        width[rng.random((count, 6)) < 0.1] = 0.0
        boxes.append(Interval(centre - width, centre + width))
    return boxes[0], boxes[1], boxes[2]


@pytest.mark.parametrize("payload_kg, offset_m", PAYLOADS)
@pytest.mark.parametrize("q_width_rad", [0.05, 1.0, 4.0])
def test_kernel_bound_equals_numpy_reference_bit_for_bit(payload_kg, offset_m, q_width_rad):
    """Seeded random boxes (narrow, wide, wider than a turn), with and without a payload:
    the compiled bound has exactly the bits of the numpy reference's."""
    rng = np.random.default_rng(RNG_SEED + int(10 * q_width_rad) + int(payload_kg))
    q, qd, qdd = _random_boxes(rng, 200, q_width_rad)
    compiled = torque_magnitude_bound(q, qd, qdd, payload_kg, offset_m)
    reference = torque_magnitude_bound_reference(q, qd, qdd, payload_kg, offset_m)
    assert compiled.shape == (200, 6)
    np.testing.assert_array_equal(compiled.view(np.int64), reference.view(np.int64))


@pytest.mark.parametrize("payload_kg, offset_m", PAYLOADS)
def test_kernel_bound_holds_drake_torque_at_dense_samples(payload_kg, offset_m):
    """Seeded boxes: |tau| of Drake's inverse dynamics at 500 random points of each box and
    at its corners' extremes is within the compiled bound, which is not vacuous (finite)."""
    rng = np.random.default_rng(RNG_SEED + 100 + int(payload_kg))
    q, qd, qdd = _random_boxes(rng, 20, 0.3)
    bound = torque_magnitude_bound(q, qd, qdd, payload_kg, offset_m)
    assert np.all(np.isfinite(bound))
    model = load_model(payload_kg, offset_m)
    for g in range(20):
        u = rng.random((3, 500, 6))
        u[:, :2] = np.round(u[:, :2])  # the first two points at box corners
        points = [x.lo[g] + u[k] * (x.hi[g] - x.lo[g]) for k, x in enumerate((q, qd, qdd))]
        tau = model.inverse_dynamics_batch(*points)
        assert np.all(np.abs(tau) <= bound[g]), g


def test_point_boxes_bound_drake_torque_tightly(ur5e_model_5kg):
    """Degenerate boxes (points): the bound is |Drake's torque| up to rounding (1e-9 N m)."""
    rng = np.random.default_rng(RNG_SEED + 200)
    q, qd, qdd = (rng.uniform(-lim, lim, (50, 6)) for lim in (3.0, 3.0, 20.0))
    P = Interval.point
    bound = torque_magnitude_bound(P(q), P(qd), P(qdd), 5.0)
    tau = np.abs(ur5e_model_5kg.inverse_dynamics_batch(q, qd, qdd))
    np.testing.assert_allclose(bound, tau, rtol=0, atol=1e-9)
