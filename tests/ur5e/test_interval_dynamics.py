"""The Newton-Euler torque jets against Drake's inverse dynamics and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from ur5e.interval_dynamics import torque_jets
from ur5e.intervals import Interval, Jet, Value
from ur5e.model import load_model

RNG_SEED = 20261222


def _point_jets(q: np.ndarray, derivatives: list[np.ndarray]) -> tuple[list, list, list]:
    """Degenerate jets at one instant per row: ``derivatives`` = [qd, qdd, jerk, snap]."""
    d = [q, *derivatives]
    P = Interval.point

    def jets(first: int) -> list[Jet]:
        return [Jet(P(d[first][:, i]), P(d[first + 1][:, i]), P(d[first + 2][:, i]))
                for i in range(6)]

    return jets(0), jets(1), jets(2)


@pytest.mark.parametrize("payload_kg, offset_m", [(0.0, (0.0, 0.0, 0.0)),
                                                  (5.0, (0.0, 0.0, 0.0)),
                                                  (2.0, (0.03, -0.02, 0.1))])
def test_torque_equals_drake_inverse_dynamics(payload_kg, offset_m):
    """At seeded random states the jets' value part equals Drake's inverse dynamics
    (1e-9 N m) with the same payload, wherever it sits on the flange."""
    rng = np.random.default_rng(RNG_SEED)
    K = 50
    q, qd, qdd = (rng.uniform(-lim, lim, (K, 6)) for lim in (3.0, 3.0, 20.0))
    zero = np.zeros((K, 6))
    tau = torque_jets(*_point_jets(q, [qd, qdd, zero, zero]), payload_kg, offset_m)
    model = load_model(payload_kg, offset_m)
    expected = model.inverse_dynamics_batch(q, qd, qdd)
    for i, t in enumerate(tau):
        np.testing.assert_allclose(t.f.lo, expected[:, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(t.f.hi, expected[:, i], rtol=0, atol=1e-9)


def test_time_derivatives_match_finite_differences(ur5e_model_5kg):
    """Along q(t) = q0 + qd t + qdd t^2/2 + jerk t^3/6 + snap t^4/24 the jets' first and
    second parts at t = 0 equal central differences of Drake's torque (5 kg payload)."""
    rng = np.random.default_rng(RNG_SEED + 1)
    K, h = 20, 1e-4
    q0, v, a, j, s = (rng.uniform(-lim, lim, (K, 6)) for lim in (3, 2, 10, 100, 1000))
    tau = torque_jets(*_point_jets(q0, [v, a, j, s]), 5.0)

    def torque(t: float) -> np.ndarray:
        q = q0 + v * t + a * t**2 / 2 + j * t**3 / 6 + s * t**4 / 24
        qd = v + a * t + j * t**2 / 2 + s * t**3 / 6
        qdd = a + j * t + s * t**2 / 2
        return ur5e_model_5kg.inverse_dynamics_batch(q, qd, qdd)

    before, now, after = torque(-h), torque(0.0), torque(h)
    first = (after - before) / (2 * h)
    second = (after - 2 * now + before) / h**2
    for i, t in enumerate(tau):
        scale1 = 1e-5 * (1.0 + np.abs(first[:, i]))
        scale2 = 1e-3 * (1.0 + np.abs(second[:, i]))
        assert np.all(np.abs(t.d1.lo - first[:, i]) <= scale1), i
        assert np.all(np.abs(t.d2.lo - second[:, i]) <= scale2), i


def test_value_jets_enclose_the_same_torque_as_full_jets():
    """Seeded random boxes of (q, qd, qdd): value-only jets give the very enclosure of the
    torque that full jets give as their value part; a full jet mixed in yields a value."""
    rng = np.random.default_rng(RNG_SEED + 7)
    K = 20
    centre = [rng.uniform(-2.0, 2.0, (K, 6)) for _ in range(3)]
    width = [rng.uniform(0.0, 0.2, (K, 6)) for _ in range(3)]
    box = [Interval(c - w, c + w) for c, w in zip(centre, width)]
    zero = Interval.point(np.zeros(K))

    def column(x: Interval, i: int) -> Interval:
        return Interval(x.lo[:, i], x.hi[:, i])

    full = [[Jet(column(b, i), zero, zero) for i in range(6)] for b in box]
    values = [[Value(column(b, i)) for i in range(6)] for b in box]
    tau_full = torque_jets(*full, 5.0, (0.0, 0.0, 0.05))
    tau_value = torque_jets(*values, 5.0, (0.0, 0.0, 0.05))
    for f, v in zip(tau_full, tau_value):
        assert isinstance(f, Jet) and isinstance(v, Value)
        np.testing.assert_array_equal(f.f.lo, v.f.lo)
        np.testing.assert_array_equal(f.f.hi, v.f.hi)
    mixed = full[0][0] * values[0][1] + full[1][0]
    assert isinstance(mixed, Value)
    expected = column(box[0], 0) * column(box[0], 1) + column(box[1], 0)
    np.testing.assert_array_equal(mixed.f.lo, expected.lo)
