"""The spline candidates of the improved CTC, and its choice among its candidate paths."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.path import SplineBoundary, SplineKnots, knot_positions, spline_path
from ctc.core.problem import PlanningProblem
from ctc.core.spec import builtin_spec
from ctc.core.waypoints import Waypoints
from ctc.planners.improved.candidates import (
    regular_ended,
    spline_candidates,
)
from ctc.planners.improved.planner import ImprovedCtcPlanner
from verification.suite import verify


def _waypoints(seed: int, count: int) -> np.ndarray:
    """Seeded waypoints inside the middle 80% of table2's range."""
    spec = builtin_spec("table2")
    rng = np.random.default_rng(seed)
    lo, hi = spec.position_min_rad, spec.position_max_rad
    return lo + (hi - lo) * rng.uniform(0.1, 0.9, (count, 6))


def test_chord_knots_follow_the_chord_lengths():
    """Chord knots are the cumulative distances between waypoints, normalised."""
    q = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 5.0]])
    np.testing.assert_allclose(knot_positions(q, SplineKnots.CHORD), [0.0, 5 / 6, 1.0])
    np.testing.assert_allclose(knot_positions(q, SplineKnots.UNIFORM), [0.0, 0.5, 1.0])


def test_regular_ends_keep_the_inner_spline_and_every_waypoint():
    """A clamped spline's regular-ended path equals the spline on the inner segments, passes
    every waypoint, is C2 at every knot and has a nonzero tangent at both ends."""
    q = _waypoints(7, 5)
    spline = spline_path(q, SplineBoundary.CLAMPED, knot_positions(q, SplineKnots.CHORD))
    path = regular_ended(spline)
    s = spline.breaks
    inner = np.linspace(s[1], s[-2], 50)
    np.testing.assert_allclose(path.evaluate(inner), spline.evaluate(inner), atol=1e-12)
    np.testing.assert_allclose(path.evaluate(s), q, atol=1e-12)
    for order in (0, 1, 2):
        left = path.evaluate(s[1:-1] - 1e-9, order)
        right = path.evaluate(s[1:-1] + 1e-9, order)
        np.testing.assert_allclose(left, right, atol=1e-5)
    assert np.all(np.linalg.norm(path.evaluate(s[[0, -1]], 1), axis=1) > 1e-3)
    assert np.linalg.norm(spline.evaluate(s[:1], 1)) < 1e-12


def test_not_a_knot_splines_are_kept_exactly_and_two_waypoints_give_none():
    """A spline whose ends already move is its own candidate path; 2 waypoints give none."""
    spec = builtin_spec("table2")
    q = _waypoints(3, 4)
    labels = {c.label: c for c in spline_candidates(q, spec)}
    assert set(labels) == {f"{b} spline, {k} knots" for b in ("clamped", "not-a-knot")
                           for k in ("uniform", "chord")}
    nak = labels["not-a-knot spline, uniform knots"]
    assert nak.path is nak.spline
    assert spline_candidates(q[:2], spec) == ()


def test_improved_within_one_percent_of_toppra_on_the_clamped_chord_spline():
    """Independent method: toppra (1000 intervals, every limit) on the clamped spline with
    chord knots (the user's usual pick); the improved CTC is within 1% of it."""
    _check_against_toppra(2, ("clamped spline, chord knots",))


@pytest.mark.slow
@pytest.mark.parametrize("seed", [2, 8, 13])
def test_improved_within_one_percent_of_toppra_on_the_best_in_range_spline(seed):
    """Independent method: toppra on each of the four splines that stays in range; the
    improved CTC is within 1% of the fastest of them."""
    _check_against_toppra(seed, None)


def _check_against_toppra(seed: int, labels: tuple[str, ...] | None) -> None:
    """The improved CTC, verified exactly, within 1% of toppra's fastest in-range plan on
    the splines named by ``labels`` (all four when None), and naming the path it chose."""
    from ctc.core.path import path_range_excess
    from ctc.planners.baselines.toppra import ToppraConfig, ToppraPlanner

    spec = builtin_spec("table2")
    q = _waypoints(seed, 5)
    waypoints = Waypoints(q, name=f"w{seed}")
    toppra = ToppraPlanner(ToppraConfig(grid_intervals=1000))
    best = np.inf
    for c in spline_candidates(q, spec):
        if (labels is None or c.label in labels) and path_range_excess(c.spline, spec) <= 0.0:
            plan = toppra.plan(PlanningProblem(waypoints, spec, path=c.spline))
            best = min(best, plan.trajectory.duration_s)
    assert np.isfinite(best)
    result = ImprovedCtcPlanner().plan(PlanningProblem(waypoints, spec))
    assert result.trajectory.duration_s <= 1.01 * best
    assert isinstance(result.details["path"], str) and result.details["path"]
    report = verify(result.trajectory, spec, waypoints=waypoints, require_rest=True)
    assert report.passed, report.violations
