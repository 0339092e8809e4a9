"""Straight joint-space lines with a jerk limit: the improved CTC against ruckig's optimum."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.problem import PlanningProblem
from ctc.core.spec import ConstraintSpec, builtin_spec
from ctc.core.waypoints import TABLE1, Waypoints
from ctc.planners.improved.planner import ImprovedCtcPlanner
from ctc.planners.improved.straight import chord_fractions, straight_reference
from verification.suite import verify

JERK_LIMITS_RAD_S3 = (1.0, 5.0, 20.0, 200.0, 2000.0)


@pytest.fixture(scope="module")
def planner() -> ImprovedCtcPlanner:
    return ImprovedCtcPlanner()


def ruckig_phase_synchronised_s(q: np.ndarray, spec: ConstraintSpec) -> float:
    """ruckig's phase-synchronised rest-to-rest duration first -> last waypoint of q."""
    ruckig = pytest.importorskip("ruckig")
    n = q.shape[1]
    inp = ruckig.InputParameter(n)
    inp.current_position, inp.target_position = q[0].tolist(), q[-1].tolist()
    inp.max_velocity = spec.velocity_max_rad_s.tolist()
    inp.max_acceleration = spec.acceleration_max_rad_s2.tolist()
    inp.max_jerk = spec.jerk_max_rad_s3.tolist()
    inp.synchronization = ruckig.Synchronization.Phase
    trajectory = ruckig.Trajectory(n)
    ruckig.Ruckig(n).calculate(inp, trajectory)
    return float(trajectory.duration)


def random_move(seed: int, spec: ConstraintSpec) -> Waypoints:
    """Two random configurations inside the middle 80% of the spec's range."""
    rng = np.random.default_rng(seed)
    lo, hi = spec.position_min_rad, spec.position_max_rad
    return Waypoints(lo + (hi - lo) * rng.uniform(0.1, 0.9, (2, lo.size)), name=f"move{seed}")


def _check_against_ruckig(planner: ImprovedCtcPlanner, waypoints: Waypoints,
                          jerk: float) -> None:
    spec = builtin_spec("table2").with_overrides(jerk_max_rad_s3=jerk)
    result = planner.plan(PlanningProblem(waypoints, spec))
    optimum = ruckig_phase_synchronised_s(waypoints.positions_rad, spec)
    duration = result.trajectory.duration_s
    assert optimum * (1 - 1e-9) <= duration <= 1.01 * optimum, (waypoints.name, jerk)
    report = verify(result.trajectory, spec, waypoints=waypoints, require_rest=True)
    assert report.passed, report.violations
    assert result.details["path"] == "reference (straight line)"


@pytest.mark.parametrize("jerk", JERK_LIMITS_RAD_S3)
def test_table1_within_one_percent_of_ruckig_at_every_jerk_limit(planner, jerk):
    """Table 1 (collinear waypoints): within 1% of ruckig's phase-synchronised optimum,
    never below it, and exactly verified (every waypoint passed, every limit kept)."""
    _check_against_ruckig(planner, TABLE1, jerk)


@pytest.mark.parametrize("seed,jerk", [(1, 1.0), (2, 2000.0)])
def test_random_single_move_within_one_percent_of_ruckig(planner, seed, jerk):
    """A seeded random move at the lowest and the highest jerk limit, against ruckig."""
    _check_against_ruckig(planner, random_move(seed, builtin_spec("table2")), jerk)


@pytest.mark.slow
@pytest.mark.parametrize("jerk", JERK_LIMITS_RAD_S3)
def test_ten_random_single_moves_within_one_percent_of_ruckig(planner, jerk):
    """Ten seeded random moves at each jerk limit, against ruckig."""
    for seed in range(100, 110):
        _check_against_ruckig(planner, random_move(seed, builtin_spec("table2")), jerk)


def test_derated_straight_line_keeps_eq9_and_is_not_faster_than_ruckig(planner):
    """Under Eq. 9 (table2-derated) the profile takes the derated limit at its peak speed:
    the plan passes exact verification and takes at least ruckig's underated optimum."""
    spec = builtin_spec("table2-derated").with_overrides(jerk_max_rad_s3=20.0)
    result = planner.plan(PlanningProblem(TABLE1, spec))
    report = verify(result.trajectory, spec, waypoints=TABLE1, require_rest=True)
    assert report.passed, report.violations
    assert result.trajectory.duration_s >= ruckig_phase_synchronised_s(
        TABLE1.positions_rad, spec)


def test_straight_reference_only_for_ordered_collinear_waypoints():
    """Waypoints off the line by more than the tolerance, or out of order, get none."""
    q = np.array([[0.0, 0.0], [0.5, 0.5], [1.0, 1.0]])
    durations, interior = straight_reference(q)
    np.testing.assert_allclose(durations, [np.sqrt(0.5)] * 2)
    np.testing.assert_allclose(interior, [[np.sqrt(0.5)] * 2])
    assert chord_fractions(q + np.array([[0, 0], [0, 1e-3], [0, 0]])) is None
    assert chord_fractions(q[[0, 2, 1]]) is None


def test_joint_jerk_bound_equals_ruckigs_unsynchronised_duration():
    """Independent method: ruckig without synchronisation ends when the slowest joint's own
    jerk-limited optimum does, which is the bound (seeded moves and limits)."""
    ruckig = pytest.importorskip("ruckig")
    from ctc.planners.improved.straight import joint_jerk_bound_s

    rng = np.random.default_rng(17)
    base = builtin_spec("table2")
    for _ in range(20):
        q = rng.uniform(-2.0, 2.0, (2, 6))
        jerk = rng.uniform(1.0, 2000.0, 6)
        inp = ruckig.InputParameter(6)
        inp.current_position, inp.target_position = q[0].tolist(), q[1].tolist()
        inp.max_velocity = base.velocity_max_rad_s.tolist()
        inp.max_acceleration = base.acceleration_max_rad_s2.tolist()
        inp.max_jerk = jerk.tolist()
        inp.synchronization = ruckig.Synchronization.No
        trajectory = ruckig.Trajectory(6)
        ruckig.Ruckig(6).calculate(inp, trajectory)
        assert joint_jerk_bound_s(q, base, jerk) == pytest.approx(trajectory.duration,
                                                                  rel=1e-9)


def test_under_eq9_the_straight_piece_is_no_slower_than_the_windowed_law():
    """With derating the profile is conservative (Eq. 9 at its peak speed), so the windowed
    law is tried too: the piece is never longer than the windowed one played at its scale."""
    from ctc.planners.improved.config import ImprovedCtcConfig
    from ctc.planners.improved.grid_retiming import GridRetimer
    from ctc.planners.improved.piece import _attempt, plan_piece
    from ctc.planners.improved.reference import ReferenceTask, reference_path

    spec = builtin_spec("table2-derated").with_overrides(jerk_max_rad_s3=50.0)
    q = random_move(3, spec).positions_rad
    zero = np.zeros(6)
    path, boundary = reference_path(ReferenceTask(q, zero, zero, zero, zero),
                                    np.ones(1), np.empty((0, 6)))
    retimer = GridRetimer(ImprovedCtcConfig(), "improved")
    windowed = _attempt(retimer, path, boundary, spec, spec, None, exact_straight=False)
    piece = plan_piece(retimer, path, boundary, spec, None)
    assert piece.trajectory.duration_s <= windowed.factor * windowed.trajectory.duration_s \
        * (1 + 1e-9)
    assert verify(piece.trajectory, spec, require_rest=True).passed
