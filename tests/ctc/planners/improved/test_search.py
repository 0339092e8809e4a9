"""The reference search's choice among its candidates: branch and bound on torque."""

from __future__ import annotations

import numpy as np

from ctc.core.problem import PlanningProblem
from ctc.core.spec import builtin_spec
from ctc.core.waypoints import Waypoints
from ctc.planners.improved.planner import ImprovedCtcPlanner
from ctc.planners.improved.search import ReferenceCandidate, _with_torque


def _candidate(label: str, kinematic_s: float) -> ReferenceCandidate:
    return ReferenceCandidate(label, np.ones(1), np.empty((0, 6)), float("nan"), kinematic_s)


def test_branch_and_bound_finds_the_same_best_as_judging_every_candidate():
    """Seeded property: with full durations >= kinematic ones, the bound's best equals the
    minimum over all full durations, and every candidate left out could not have won."""
    rng = np.random.default_rng(9)
    model = object()  # any model: only its presence matters to the bound
    for _ in range(200):
        kinematic = rng.uniform(1.0, 2.0, int(rng.integers(1, 9)))
        full = kinematic * (1.0 + rng.exponential(0.05, kinematic.size))
        by_label = {f"c{i}": float(f) for i, f in enumerate(full)}
        judged = _with_torque([_candidate(n, k) for n, k in zip(by_label, kinematic)], model,
                              lambda c, table=by_label: table[c.label])
        best = min(c.retimed_duration_s for c in judged if c.torque_judged)
        assert best == min(full)
        for c in judged:
            if not c.torque_judged:
                assert c.retimed_duration_s >= best


def test_without_a_model_the_kinematic_durations_stand():
    """No torque limits: the candidates are returned as judged kinematically."""
    candidates = [_candidate("a", 1.0), _candidate("b", 0.5)]
    assert _with_torque(candidates, None, lambda c: float("inf")) == candidates


def test_plan_names_its_path_and_reports_every_candidate():
    """A 4-waypoint task between rests: the details list the spline candidates and the path
    used is one of the candidates."""
    spec = builtin_spec("table2")
    rng = np.random.default_rng(21)
    lo, hi = spec.position_min_rad, spec.position_max_rad
    q = lo + (hi - lo) * rng.uniform(0.2, 0.8, (4, 6))
    result = ImprovedCtcPlanner().plan(PlanningProblem(Waypoints(q), spec))
    candidates = result.details["reference_candidates"]
    assert "clamped spline, chord knots" in candidates
    assert "not-a-knot spline, uniform knots" in candidates
    used = result.details["path"]
    assert used in candidates or used.removeprefix("reference (").removesuffix(")") \
        in candidates


def test_finalists_are_judged_again_and_the_fastest_on_the_planning_grid_wins():
    """Seeded property: candidates within the slack of the best coarse duration (and only
    they) get a planning-grid duration, the chosen one has the least of those, and a slack
    of 0 leaves the coarse choice."""
    from ctc.planners.improved.search import _finalists_judged, _rank

    rng = np.random.default_rng(5)
    for _ in range(100):
        coarse = rng.uniform(1.0, 1.1, int(rng.integers(1, 8)))
        fine = {f"c{i}": float(c * rng.uniform(0.97, 1.0)) for i, c in enumerate(coarse)}
        # distinct references (equal ones are judged once)
        candidates = [ReferenceCandidate(n, np.full(1, k), np.empty((0, 6)), float("nan"), k)
                      for n, k in zip(fine, coarse)]
        judged = _finalists_judged(candidates, 0.02, lambda c, table=fine: table[c.label])
        best = coarse.min()
        finalists = {c.label for c, k in zip(judged, coarse) if k <= best * 1.02}
        chosen = min(judged, key=_rank)
        if len(finalists) == 1:  # the only finalist needs no second look
            assert all(c.fine_duration_s is None for c in judged)
            assert chosen.retimed_duration_s == best
            continue
        assert {c.label for c in judged if c.fine_duration_s is not None} == finalists
        assert chosen.fine_duration_s == min(fine[n] for n in finalists)
        plain = _finalists_judged(candidates, 0.0, lambda c: 0.0)
        assert min(plain, key=_rank).retimed_duration_s == best
