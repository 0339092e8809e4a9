"""Keeping the improved CTC's path inside the position range (exact per-segment checks)."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.path import path_from_hermite, path_range_excess
from ctc.core.spec import builtin_spec
from ctc.errors import PlanningError
from ctc.planners.improved.path_range import keep_inside_range, memo_leaves_range
from ctc.topp.feasibility import polynomial_range

REST = {"start_speed": 0.0, "start_acceleration": 0.0, "end_speed": 0.0,
        "end_acceleration": 0.0}


@pytest.mark.parametrize("alpha", np.linspace(0.0, 2.0, 21))
def test_quintic_with_bounded_end_slopes_is_monotone(alpha):
    """A quintic Hermite from 0 to 1 with zero end accelerations and end slopes alpha,
    beta in [0, 2] stays in [0, 1] (exact extrema): the repair's termination argument."""
    beta = np.linspace(0.0, 2.0, 21)
    s = np.array([0.0, 1.0])
    for b in beta:
        path = path_from_hermite(s, np.array([[0.0], [1.0]]), np.array([[alpha], [b]]),
                                 np.zeros((2, 1)))
        lo, hi = polynomial_range(path.breaks, path.coefficients)
        assert lo.min() >= -1e-12 and hi.max() <= 1.0 + 1e-12, (alpha, b)


def _overshooting_path():
    """Three segments; joint 1 rests near its upper end at waypoint 1 but arrives fast."""
    spec = builtin_spec("table2")
    top = spec.position_max_rad
    q = np.array([top - 1.0, top - 0.01, top - 0.5, top - 0.8])
    s = np.array([0.0, 1.0, 2.0, 3.0])
    v = np.tile(np.array([0.3, 0.4, -0.2, 0.0])[:, None], (1, 6))
    v[1] = 0.8  # carries every joint past its upper end after waypoint 1
    a = np.tile(np.array([0.0, 1.0, 0.5, 0.0])[:, None], (1, 6))
    return spec, s, q, path_from_hermite(s, q, v, a)


def test_repair_puts_an_overshooting_path_inside_and_keeps_it_c2():
    """A path leaving the range between waypoints comes back inside (exact), still passes
    every waypoint at its breaks and is C2 at the breaks."""
    spec, _, q, path = _overshooting_path()
    assert path_range_excess(path, spec) > 1e-3
    pieces = keep_inside_range(path, REST, spec, "improved")
    for piece, _ in pieces:
        assert path_range_excess(piece, spec) <= 0.0
    joined = np.vstack([p.evaluate(p.breaks) for p, _ in pieces])
    for row in q:
        assert np.min(np.max(np.abs(joined - row), axis=1)) < 1e-12
    for piece, _ in pieces:
        inner = piece.breaks[1:-1]
        for order in (0, 1, 2):
            left = piece.evaluate(inner - 1e-9, order)
            right = piece.evaluate(inner + 1e-9, order)
            np.testing.assert_allclose(left, right, atol=1e-6 * (1 + 1e3 * order))


def test_a_path_inside_is_returned_unchanged():
    """A path already inside the range is the same object afterwards."""
    spec = builtin_spec("table2")
    s = np.array([0.0, 1.0])
    mid = 0.5 * (spec.position_min_rad + spec.position_max_rad)
    q = np.array([mid - 0.1, mid + 0.1])
    path = path_from_hermite(s, q, np.zeros((2, 6)) + 0.2, np.zeros((2, 6)))
    assert keep_inside_range(path, REST, spec, "improved")[0][0] is path


def test_a_fixed_moving_start_that_must_leave_the_range_is_refused():
    """When the stated boundary motion forces the overshoot, PlanningError names it."""
    spec, s, q, _ = _overshooting_path()
    v = np.zeros((4, 6))
    v[0] = 40.0  # a stated start slope that shoots joint 1 past its upper end
    path = path_from_hermite(s, q, v, np.zeros((4, 6)))
    moving = {**REST, "start_speed": 1.0}
    with pytest.raises(PlanningError, match="position range"):
        keep_inside_range(path, moving, spec, "improved")


def test_a_forced_stop_splits_the_path_into_rest_to_rest_pieces():
    """Every joint turns at a waypoint by its upper end but the path runs through it
    moving: the repair stops the arm there, so two pieces, each inside, regular at ends."""
    spec = builtin_spec("table2")
    top = spec.position_max_rad
    q = np.array([top - 0.5, top - 0.01, top - 0.5])
    s = np.array([0.0, 1.0, 2.0])
    v = np.zeros((3, 6))
    v[1] = 0.5
    path = path_from_hermite(s, q, v, np.zeros((3, 6)))
    assert path_range_excess(path, spec) > 1e-3
    pieces = keep_inside_range(path, REST, spec, "improved")
    assert len(pieces) == 2
    for piece, boundary in pieces:
        assert path_range_excess(piece, spec) <= 0.0
        assert boundary == REST
        ends = piece.evaluate(piece.breaks[[0, -1]], 1)
        assert np.all(np.linalg.norm(ends, axis=1) > 1e-3)


def test_leaving_the_range_is_decided_as_by_the_exact_extrema():
    """On seeded random quintic paths near the range ends (inside, grazing and outside),
    the hull-first decision equals the exact one (excess beyond the tolerance)."""
    spec = builtin_spec("table2")
    rng = np.random.default_rng(2026)
    lo, hi = spec.position_min_rad, spec.position_max_rad
    decisions = set()
    for _ in range(60):
        s = np.cumsum(np.r_[0.0, rng.uniform(0.2, 1.0, 3)])
        q = hi - rng.uniform(0.0, 0.3, (4, 6)) * (hi - lo)
        v = rng.normal(0.0, 0.5, (4, 6))
        a = rng.normal(0.0, 1.0, (4, 6))
        path = path_from_hermite(s, q, v, a)
        exact = path_range_excess(path, spec) > spec.tolerance.position_rad
        assert memo_leaves_range(path, spec) == exact
        decisions.add(exact)
    assert decisions == {True, False}
