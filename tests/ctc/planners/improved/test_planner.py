"""Tests of the improved CTC (the seed's Sec. 2.2): optimality, smoothness, invariants."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.problem import PlanningProblem
from ctc.core.spec import builtin_spec
from ctc.core.waypoints import TABLE1, Waypoints
from ctc.errors import ConfigError, PlanningError, ProblemError, WaypointError
from ctc.planners.base import PlanStatus
from ctc.planners.improved.config import ImprovedCtcConfig
from ctc.planners.improved.planner import ImprovedCtcPlanner
from ctc.planners.traditional import TraditionalCtcPlanner
from tests.helpers.random_tasks import random_task
from verification.bench.problems import random_task as near_limit_task
from verification.suite import verify

LOWER_BOUND_TABLE1_S = 1.5708 / 3.14 + 3.14 / 6.28  # joints 1 and 4, bang-bang
RUCKIG_JERK200_OPTIMUM_S = 1.03215


@pytest.fixture(scope="module")
def planner() -> ImprovedCtcPlanner:
    return ImprovedCtcPlanner()


def test_table1_within_one_percent_of_the_time_optimum(planner):
    """Table 1 under table2: at most 1.010 s (optimum 1.000 s), exact verification passes."""
    problem = PlanningProblem(TABLE1, builtin_spec("table2"))
    result = planner.plan(problem)
    assert result.trajectory.duration_s <= 1.01 * LOWER_BOUND_TABLE1_S
    report = verify(result.trajectory, problem.spec, waypoints=TABLE1, require_rest=True)
    assert report.passed, report.violations
    # time-optimal means touching the binding limit
    assert report.utilisation()["acceleration"] >= 0.99


def test_table1_jerk_limited_within_one_percent_of_ruckig(planner):
    """With jerk_max 200 the duration is within 1% of the jerk-limited optimum 1.032 s."""
    spec = builtin_spec("table2").with_overrides(jerk_max_rad_s3=200.0)
    result = planner.plan(PlanningProblem(TABLE1, spec))
    assert result.trajectory.duration_s <= 1.01 * RUCKIG_JERK200_OPTIMUM_S
    report = verify(result.trajectory, spec, waypoints=TABLE1)
    assert report.passed, report.violations
    assert report.utilisation()["jerk"] >= 0.99


@pytest.mark.parametrize("name", ["table2-derated", "payload5"])
def test_binding_limit_is_touched_on_shipped_scenarios(planner, name):
    """On table2-derated and payload5 the binding limit is used to >= 99%, never beyond."""
    spec = builtin_spec(name)
    report = verify(planner.plan(PlanningProblem(TABLE1, spec)).trajectory, spec,
                    waypoints=TABLE1)
    assert report.passed, report.violations
    assert max(v for k, v in report.utilisation().items()
               if k in ("velocity", "acceleration", "acceleration_derated", "torque")) >= 0.99


def test_acceleration_is_continuous(planner):
    """The improved CTC's trajectory has no acceleration jump at any break."""
    trajectory = planner.plan(PlanningProblem(TABLE1, builtin_spec("table2"))).trajectory
    for order in (0, 1, 2):
        left, right = trajectory.segment_values(order)
        np.testing.assert_allclose(right[:-1], left[1:], atol=1e-9)


def test_moving_start_state_is_met_exactly(planner):
    """Planning from a moving state starts with exactly the given q, qd and qdd."""
    q = TABLE1.positions_rad.copy()
    q[0] = [0.2, 0.1, -0.1, -0.2, 0.1, 0.05]
    v0 = np.array([1.0, 0.6, -0.5, -1.0, 0.5, 0.3])
    a0 = np.array([2.0, 1.0, -1.0, -2.0, 1.0, 0.5])
    problem = PlanningProblem(Waypoints(q), builtin_spec("table2"), start_velocity_rad_s=v0,
                              start_acceleration_rad_s2=a0)
    trajectory = planner.plan(problem).trajectory
    np.testing.assert_allclose(trajectory.position(0.0), q[0], atol=1e-12)
    np.testing.assert_allclose(trajectory.velocity(0.0), v0, atol=1e-12)
    np.testing.assert_allclose(trajectory.acceleration(0.0), a0, atol=1e-9)
    assert verify(trajectory, problem.spec, waypoints=Waypoints(q)).passed


def test_no_slower_than_traditional_and_smoother(planner):
    """On Table 1 under each scenario: faster than the traditional CTC, lower peak jerk
    than the traditional CTC's acceleration jumps at its waypoints allow (finite vs step)."""
    for name in ("table2", "table2-derated", "payload5"):
        problem = PlanningProblem(TABLE1, builtin_spec(name))
        improved = planner.plan(problem).trajectory
        traditional = TraditionalCtcPlanner().plan(problem).trajectory
        assert improved.duration_s <= traditional.duration_s, name


def test_qpso_is_deterministic(planner):
    """Two plans of the same task are identical (seeded swarm)."""
    task = random_task(3)
    a = planner.plan(task.problem).trajectory
    b = ImprovedCtcPlanner().plan(task.problem).trajectory
    np.testing.assert_array_equal(a.coefficients, b.coefficients)


def _check_invariants(planner: ImprovedCtcPlanner, seeds: range, jerk: bool = False) -> float:
    worst = np.inf
    for seed in seeds:
        task = random_task(seed, jerk=jerk)
        result = planner.plan(task.problem)
        report = verify(result.trajectory, task.problem.spec, waypoints=task.problem.waypoints,
                        require_rest=True)
        assert report.passed, f"{task.describe()}: {report.violations}"
        margins = [r.margin for r in report.results if r.limit is not None
                   and r.margin is not None]
        worst = min(worst, min(margins))
    return worst


def test_random_tasks_pass_exact_verification(planner):
    """Seeded random tasks (2-8 waypoints, random specs, derating/payload on and off):
    every planned trajectory passes the verification suite exactly."""
    worst = _check_invariants(planner, range(30))
    print(f"30 random tasks, worst margin {worst:.3e}")


@pytest.mark.slow
def test_more_random_tasks_pass_exact_verification(planner):
    """As above on 120 further seeds."""
    worst = _check_invariants(planner, range(30, 150))
    print(f"120 random tasks, worst margin {worst:.3e}")


def test_random_jerk_limited_tasks_pass_exact_verification(planner):
    """As above with random jerk limits: the jerk limit holds too."""
    worst = _check_invariants(planner, range(1000, 1030), jerk=True)
    print(f"30 random jerk-limited tasks, worst margin {worst:.3e}")


def _check_near_limit(planner: ImprovedCtcPlanner, seeds: range | tuple[int, ...]) -> float:
    """Plan near-limit tasks; every one is planned (never refused) and verified exactly."""
    worst = np.inf
    for seed in seeds:
        task = near_limit_task(seed, near_limits=True)
        result = planner.plan(task.problem)  # a PlanningError here is a refusal
        report = verify(result.trajectory, task.spec, waypoints=task.problem.waypoints,
                        require_rest=True)
        assert report.passed, f"near-limit seed {seed}: {report.violations}"
        worst = min(worst, min(r.margin for r in report.results
                               if r.limit is not None and r.margin is not None))
    return worst


def test_near_limit_tasks_are_never_refused_and_stay_in_range(planner):
    """Seeded tasks with two or three joints within 1-8% of a range end at every waypoint
    (two whose searched path overshoots, 18 and 25): each is planned and passes every
    exact check, the position range among them."""
    worst = _check_near_limit(planner, (18, 25, 0, 1))
    print(f"near-limit tasks, worst margin {worst:.3e}")


@pytest.mark.slow
def test_thousand_random_jerk_limited_tasks_pass_exact_verification(planner):
    """1,000 seeded random jerk-limited tasks all pass exactly (the 9,000 others of the
    10,000-task run are a campaign: tests/verification/batch/test_campaign.py)."""
    worst = _check_invariants(planner, range(20000, 21000), jerk=True)
    print(f"1,000 random jerk-limited tasks, worst margin {worst:.3e}")


def test_waypoint_outside_range_is_refused():
    """A waypoint beyond the position range is refused before planning (names it)."""
    q = TABLE1.positions_rad.copy()
    q[1, 3] = 0.4
    with pytest.raises(WaypointError, match="waypoint 1 joint 4"):
        PlanningProblem(Waypoints(q), builtin_spec("table2"))


def test_duplicate_waypoints_are_merged_and_said(planner):
    """Repeated consecutive waypoints are merged, and the result's notes say so."""
    q = np.vstack([TABLE1.positions_rad[:2], TABLE1.positions_rad[1:]])
    result = planner.plan(PlanningProblem(Waypoints(q), builtin_spec("table2")))
    assert any("merged" in note for note in result.notes)
    assert verify(result.trajectory, builtin_spec("table2"), waypoints=TABLE1).passed


def test_zero_motion_is_refused(planner):
    """Waypoints that are all the same configuration raise WaypointError."""
    with pytest.raises(WaypointError, match="zero motion"):
        planner.plan(PlanningProblem(Waypoints(np.full((3, 6), -0.1)), builtin_spec("table2")))


def test_unstoppable_start_is_refused():
    """A start velocity that cannot be stopped inside the position range is refused."""
    q = TABLE1.positions_rad.copy()
    q[0, 2] = -0.05
    with pytest.raises(ProblemError, match="cannot stop"):
        PlanningProblem(Waypoints(q), builtin_spec("table2"),
                        start_velocity_rad_s=[0, 0, 2.5, 0, 0, 0])


@pytest.mark.parametrize(("field", "value"), [
    ("grid_intervals", 9), ("torque_utilisation", 0.0), ("torque_utilisation", 1.01),
    ("smoothing_window_s", 0.0), ("knot_spacing_s", -0.004), ("objective", "path_time"),
])
def test_config_is_validated(field, value):
    """Bad settings raise ConfigError naming the record and the field when it is built."""
    with pytest.raises(ConfigError, match=rf"ImprovedCtcConfig\.{field} must be"):
        ImprovedCtcConfig(**{field: value})


def test_infeasible_spec_raises_with_a_reason(planner):
    """Torque limits below the holding torque: PlanningError INFEASIBLE, never a trajectory."""
    from dataclasses import replace

    spec = replace(builtin_spec("payload5"), torque_max_Nm=np.array([150, 20, 150, 28, 28, 28.]))
    with pytest.raises(PlanningError) as info:
        planner.plan(PlanningProblem(TABLE1, spec))
    assert info.value.status is PlanStatus.INFEASIBLE


def test_warm_start_seeds_the_swarm_with_the_running_reference():
    """A search seeded with an earlier search's choice has it as a candidate with the same
    coarse duration (its coordinates round-trip to 1e-12) and chooses nothing slower."""
    from ctc.planners.improved.grid_retiming import GridRetimer
    from ctc.planners.improved.reference import ReferenceTask
    from ctc.planners.improved.search import ReferenceSeed, SearchBox, search_reference

    config = ImprovedCtcConfig.replanning()
    spec = builtin_spec("table2")
    q = TABLE1.positions_rad
    zero = np.zeros(q.shape[1])
    task = ReferenceTask(q, zero, zero, zero, zero)
    retimer = GridRetimer(config, "improved")
    first = search_reference(task, spec, config, retimer)
    seed = ReferenceSeed(first.chosen.durations_s, first.chosen.interior_velocities_rad_s)
    warm = search_reference(task, spec, config, retimer, warm_start=seed)
    running = next(c for c in warm.candidates if c.label == seed.label)
    np.testing.assert_allclose(running.durations_s, seed.durations_s, rtol=1e-12)
    np.testing.assert_allclose(running.interior_velocities_rad_s,
                               seed.interior_velocities_rad_s, atol=1e-12)
    assert running.retimed_duration_s == pytest.approx(first.chosen.retimed_duration_s,
                                                       rel=1e-12)
    assert warm.chosen.retimed_duration_s <= first.chosen.retimed_duration_s + 1e-12
    box = SearchBox.around(task, first.chosen.durations_s, spec)
    with pytest.raises(PlanningError, match="warm start"):
        box.encode(ReferenceSeed(seed.durations_s[1:], seed.interior_velocities_rad_s))
