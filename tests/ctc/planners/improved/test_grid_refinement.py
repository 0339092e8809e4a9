"""Local grid refinement where the composed law overshoots: only there, and never slower."""

from __future__ import annotations

import numpy as np

from ctc.planners.improved.config import ImprovedCtcConfig
from ctc.planners.improved.grid_refinement import _interior_points, refined_grid
from ctc.planners.improved.grid_retiming import GridRetimer
from ctc.planners.improved.local_repair import segment_slowdowns
from ctc.planners.improved.piece import _attempt, plan_piece
from ctc.planners.improved.search import REST_BOUNDARY
from tests.helpers.curved_piece import curved_piece
from verification.suite import verify

REFINE_TO = 5e-3


def test_interior_points_split_each_interval_evenly():
    """Seeded grids and piece counts: each interval gets pieces-1 points at equal steps."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        s = np.cumsum(rng.uniform(0.01, 1.0, rng.integers(2, 30)))
        pieces = rng.integers(1, 6, s.size - 1)
        points = _interior_points(s, pieces)
        expected = [s[k] + (s[k + 1] - s[k]) * j / pieces[k]
                    for k in range(pieces.size) for j in range(1, pieces[k])]
        np.testing.assert_allclose(points, expected, rtol=0.0, atol=1e-12)


def test_grid_is_refined_only_where_the_composition_overshoots():
    """The refined grid keeps every old point; each new point lies in an interval that an
    overshooting segment's stretch (widened by the window) covers in arc length."""
    spec, path, retimer = curved_piece()
    first = _attempt(retimer, path, dict(REST_BOUNDARY), spec, spec, None)
    sigma = refined_grid(first.trajectory, first.retimed, spec, refine_to=REFINE_TO)
    assert sigma is not None, "the case must overshoot"
    old = first.retimed.rows.s
    assert np.all(np.isin(old, sigma)) and np.all(np.diff(sigma) > 0.0)
    new = np.setdiff1d(sigma, old)
    assert 0 < new.size < old.size
    velocity, acceleration = segment_slowdowns(first.trajectory, spec)
    bad = np.flatnonzero(np.maximum(velocity, acceleration) > 1.0 + REFINE_TO)
    t, w, law = first.trajectory.breaks_s, first.retimed.window_s, first.retimed.law
    lo, hi = law.evaluate(t[bad] - w), law.evaluate(t[bad + 1] + w)
    k = np.searchsorted(old, new) - 1
    for a, b in zip(old[k], old[k + 1]):
        assert np.any((b >= lo) & (a <= hi))


def test_no_refinement_when_nothing_overshoots():
    """A composition played slower than its critical scale gets no new grid points."""
    spec, path, retimer = curved_piece()
    first = _attempt(retimer, path, dict(REST_BOUNDARY), spec, spec, None)
    slower = first.trajectory.time_scaled(first.factor * 1.01)
    assert refined_grid(slower, first.retimed, spec, refine_to=REFINE_TO) is None


def test_refinement_shortens_the_piece_and_keeps_every_limit():
    """With the refinement round the piece is no longer than without it (the round is kept
    only when it helps) and passes exact verification."""
    spec, path, _ = curved_piece()
    plain = plan_piece(GridRetimer(ImprovedCtcConfig(grid_refinement_rounds=0), "improved"),
                       path, dict(REST_BOUNDARY), spec, None)
    refined = plan_piece(GridRetimer(ImprovedCtcConfig(), "improved"), path,
                         dict(REST_BOUNDARY), spec, None)
    assert refined.trajectory.duration_s <= plain.trajectory.duration_s
    report = verify(refined.trajectory, spec, require_rest=True)
    assert report.passed, report.violations
