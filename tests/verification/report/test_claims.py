"""The seed's claims checked in the report: figures against dense sampling and the lower
bound, verdicts on too-fast and synthetic runs."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.problem import PlanningProblem
from ctc.core.spec import BuiltinSpec, load_spec
from ctc.core.trajectory import JointTrajectory
from ctc.core.waypoints import TABLE1
from ctc.planners.base import Planner, PlannerKind, PlanOutput
from tests.helpers.tracking import synthetic_tracking
from verification.analysis.compare import compare
from verification.report.claims import (
    Verdict,
    check_claims,
    peak_velocity_claim,
    tracking_axes_claim,
    tracking_z_claim,
)
from verification.report.equal_pace import EQUAL_DURATION, EQUAL_JERK
from verification.report.scenarios import ScenarioRun


def test_peak_velocity_claim_matches_dense_sampling(report):
    """The claimed peak velocity of the improved CTC agrees with 20 kHz sampling of it."""
    outcome, _, _ = report
    run = outcome.content.runs[0]
    trajectory = run.primary_row(PlannerKind.IMPROVED).result.trajectory
    t = np.linspace(trajectory.start_time_s, trajectory.end_time_s,
                    int(trajectory.duration_s * 20_000) + 1)
    sampled = float(np.max(np.abs(trajectory.velocity(t))))
    claim = next(c for c in outcome.content.claims if c.key == "peak_velocity")
    measured = claim.figures["peak_velocity_rad_s"]
    assert sampled <= measured + 1e-12
    assert measured - sampled < 1e-4, (measured, sampled)


def test_time_optimality_claim_uses_the_lower_bound(report):
    """time_optimal's ratio is the improved duration over the rest-to-rest lower bound."""
    outcome, _, _ = report
    run = outcome.content.runs[0]
    claim = next(c for c in outcome.content.claims if c.key == "time_optimal")
    improved = run.primary_row(PlannerKind.IMPROVED)
    assert claim.figures["lower_bound_s"] == pytest.approx(run.bound.duration_s)
    assert claim.figures["ratio"] == pytest.approx(improved.duration_s / run.bound.duration_s)
    # Table 1 under Table 2: 1.5708 rad at 3.14 rad/s and 6.28 rad/s^2 (a trapezoid).
    assert run.bound.duration_s == pytest.approx(1.5708 / 3.14 + 3.14 / 6.28, abs=1e-12)


class _Fixed(Planner):
    """Returns a given trajectory, whatever the problem."""

    def __init__(self, kind: PlannerKind, trajectory: JointTrajectory) -> None:
        self.kind = kind
        self._trajectory = trajectory

    def _solve(self, problem: PlanningProblem) -> PlanOutput:
        return PlanOutput(self._trajectory)


def test_peak_velocity_claim_fails_for_a_too_fast_trajectory():
    """A trajectory 3% faster than the improved CTC's breaks 3.14 rad/s: 'does not hold'."""
    problem = PlanningProblem(TABLE1, load_spec("table2"))
    from ctc.planners.registry import make_planner

    fast = make_planner(PlannerKind.IMPROVED).plan(problem).trajectory.time_scaled(1 / 1.03)
    comparison = compare(problem, (PlannerKind.IMPROVED,),
                         planners={PlannerKind.IMPROVED: _Fixed(PlannerKind.IMPROVED, fast)})
    run = ScenarioRun(BuiltinSpec.TABLE2, problem, comparison, None, (), 0.0)
    claim = peak_velocity_claim(run)
    assert claim.verdict is Verdict.DOES_NOT_HOLD, claim
    assert claim.figures["peak_velocity_rad_s"] > 3.14
    # and without table2 in the run every claim says why it cannot compare
    assert all(c.verdict is Verdict.NOT_COMPARABLE for c in check_claims({}))


def test_tracking_claims_follow_the_ordering():
    """Smaller errors for the improved CTC make both Fig. 5 claims hold; larger, fail."""
    better = [synthetic_tracking("improved", 1.0, 1.0), synthetic_tracking("traditional",
                                                                             2.0, 1.6)]
    worse = [synthetic_tracking("improved", 2.0, 1.0), synthetic_tracking("traditional",
                                                                            1.0, 1.6)]
    assert tracking_z_claim(better, "").verdict is Verdict.HOLDS
    assert tracking_axes_claim(better, "").verdict is Verdict.HOLDS
    assert tracking_z_claim(worse, "").verdict is Verdict.DOES_NOT_HOLD
    assert tracking_axes_claim(worse, "").verdict is Verdict.DOES_NOT_HOLD
    claim = tracking_z_claim(better, "")
    assert claim.figures["improved_min_z_mm"] == pytest.approx(-1.0, abs=1e-4)  # sin(2t) = 1
    missing = tracking_z_claim(better[:1], "no traditional run")
    assert missing.verdict is Verdict.NOT_COMPARABLE and missing.why == "no traditional run"


def test_equal_pace_claims_use_the_equal_pace_runs_and_say_so():
    """The Fig. 5 claims at equal duration and equal peak jerk read the improved CTC's
    equal-pace runs (not its own-pace run), under their own keys, either verdict."""
    tracking = [synthetic_tracking("improved", 1.0, 1.0),
                synthetic_tracking("traditional", 2.0, 1.6),
                synthetic_tracking(EQUAL_DURATION, 2.5, 1.6),
                synthetic_tracking(EQUAL_JERK, 1.5, 1.2)]
    by_key = {c.key: c for c in check_claims({}, tracking)}
    assert by_key["ee_error_z"].verdict is Verdict.HOLDS
    assert by_key["ee_error_z_equal_duration"].verdict is Verdict.DOES_NOT_HOLD
    assert by_key["ee_error_axes_equal_duration"].verdict is Verdict.DOES_NOT_HOLD
    assert by_key["ee_error_z_equal_jerk"].verdict is Verdict.HOLDS
    assert "equal duration" in by_key["ee_error_z_equal_duration"].topic
    assert EQUAL_DURATION in by_key["ee_error_z_equal_duration"].measured
    missing = check_claims({}, tracking[:2], "no equal-pace runs")
    assert {c.key: c for c in missing}["ee_error_z_equal_jerk"].verdict \
        is Verdict.NOT_COMPARABLE
