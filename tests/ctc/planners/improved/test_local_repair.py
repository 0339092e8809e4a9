"""Local tightening where the smoothed law overshoots: only there, and never slower."""

from __future__ import annotations

import numpy as np

from ctc.planners.improved.local_repair import locally_tightened, segment_slowdowns
from ctc.planners.improved.piece import _attempt, plan_piece
from ctc.planners.improved.search import REST_BOUNDARY
from tests.helpers.curved_piece import curved_piece
from verification.suite import verify


def test_rows_are_tightened_only_where_the_composition_overshoots():
    """Rows outside the overshooting stretches are untouched, the others only tightened."""
    spec, path, retimer = curved_piece()
    first = _attempt(retimer, path, dict(REST_BOUNDARY), spec, spec, None)
    velocity, acceleration = segment_slowdowns(first.trajectory, spec)
    assert max(velocity.max(), acceleration.max()) > 1.0, "the case must overshoot"
    rows = locally_tightened(first.trajectory, first.retimed, spec)
    assert rows is not None
    n = spec.num_joints
    old = first.retimed.rows
    changed = np.any(rows.hi[:, :n] != old.hi[:, :n], axis=1) | (rows.b_max != old.b_max)
    assert 0 < np.count_nonzero(changed) < changed.size
    assert np.all(np.abs(rows.hi[:, :n]) <= np.abs(old.hi[:, :n]))
    assert np.all(rows.b_max <= old.b_max)


def test_local_repair_never_lengthens_the_piece_and_keeps_every_limit():
    """The repaired piece is no longer than the first retiming played at its critical scale,
    and passes exact verification."""
    spec, path, retimer = curved_piece()
    first = _attempt(retimer, path, dict(REST_BOUNDARY), spec, spec, None)
    piece = plan_piece(retimer, path, dict(REST_BOUNDARY), spec, None)
    assert piece.trajectory.duration_s <= first.factor * first.trajectory.duration_s
    report = verify(piece.trajectory, spec, require_rest=True)
    assert report.passed, report.violations
