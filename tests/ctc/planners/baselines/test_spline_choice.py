"""The fair baseline path: the shortest of the four user splines inside the range."""

from __future__ import annotations

import numpy as np

from ctc.core.path import USER_SPLINES, SplineKnots, knot_positions
from ctc.core.problem import PlanningProblem
from ctc.core.spec import builtin_spec
from ctc.core.waypoints import TABLE1, Waypoints
from ctc.planners.baselines.spline_choice import (
    SplineCandidate,
    fastest_in_range,
    user_spline_candidates,
)

TABLE2 = builtin_spec("table2")


def test_four_splines_through_the_waypoints_with_their_knots():
    """Clamped and not-a-knot, uniform and chord knots: each passes every waypoint at its
    knot, chord knots are proportional to the cumulative joint-space distance."""
    candidates = user_spline_candidates(PlanningProblem(TABLE1, TABLE2))
    assert [c.label for c in candidates] == ["clamped/uniform", "clamped/chord",
                                             "not-a-knot/uniform", "not-a-knot/chord"]
    q = TABLE1.positions_rad
    for c in candidates:
        path = c.problem.path
        np.testing.assert_allclose(path.evaluate(path.waypoint_s), q, atol=1e-12)
    chord = knot_positions(q, SplineKnots.CHORD)
    steps = np.linalg.norm(np.diff(q, axis=0), axis=1)
    np.testing.assert_allclose(np.diff(chord), steps / steps.sum(), rtol=1e-12)


def test_range_excess_is_exact_on_a_spline_that_overshoots():
    """Waypoints at a range end with a turn: the excess is the spline's exact maximum past
    the end (dense sampling never exceeds it and comes within 1e-6 rad of it)."""
    q = np.zeros((3, 6))
    q[:, 0] = [0.0, TABLE2.position_max_rad[0], 1.0]
    q[:, 1] = [0.0, 0.2, 1.0]
    q[:, 2] = -0.5
    candidates = user_spline_candidates(PlanningProblem(Waypoints(q), TABLE2))
    assert not any(c.in_range for c in candidates)
    for c in candidates:
        s = np.linspace(0.0, 1.0, 200001)
        sampled = np.max(c.problem.path.evaluate(s)[:, 0] - TABLE2.position_max_rad[0])
        assert sampled <= c.range_excess_rad + 1e-12
        assert c.range_excess_rad - sampled < 1e-6


def _fake(candidates, durations):
    """The candidates with stated range excesses and a plan function of stated durations."""
    out = [SplineCandidate(c.spline, c.problem, excess)
           for c, excess in zip(candidates, durations["excess"])]
    return out, (lambda c: durations["duration"][c.label])


def test_choice_is_the_shortest_inside_the_range_else_the_shortest_said_so():
    """Shortest in-range wins over a shorter out-of-range one; failed plans are skipped;
    with none inside the shortest of all is kept with in_range False."""
    base = user_spline_candidates(PlanningProblem(TABLE1, TABLE2))
    labels = [s.label for s in USER_SPLINES]
    planned = []
    cands, plan = _fake(base, {"excess": [0.1, -1.0, -1.0, -1.0],
                               "duration": dict(zip(labels, [1.0, None, 3.0, 2.0]))})
    choice = fastest_in_range(cands, lambda c: planned.append(c.label) or plan(c),
                              lambda d: d)
    assert choice.candidate.label == "not-a-knot/chord" and choice.in_range
    assert "clamped/uniform" not in planned  # out of range: not even planned
    cands, plan = _fake(base, {"excess": [0.1, 0.2, 0.3, 0.4],
                               "duration": dict(zip(labels, [3.0, 1.0, 2.0, None]))})
    choice = fastest_in_range(cands, plan, lambda d: d)
    assert choice.candidate.label == "clamped/chord" and not choice.in_range
    assert "no user spline stays inside" in choice.describe()
