"""The online planner loop: plays plans, replans on new targets and limits, keeps limits."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ctc.core.problem import PlanningProblem
from ctc.core.spec import load_spec
from ctc.core.waypoints import TABLE1
from ctc.errors import ConfigError, PlanningError
from ctc.online.config import (
    LimitReplan,
    OnlineConfig,
    OnlineStatus,
    PlanInUse,
    ReplanMethod,
    ReplanMode,
    ReplanTrigger,
)
from ctc.online.ekf import LimitEstimate
from ctc.online.planner import OnlinePlanner
from ctc.online.records import MeasuredState
from ctc.online.replanning import critical_reference, waypoint_pass_times
from ctc.online.scaling_filter.config import FilterStatus
from ctc.planners.base import Planner, PlannerKind, PlanOutput, PlanStatus
from ctc.planners.improved.planner import ImprovedCtcPlanner
from ctc.planners.traditional import TraditionalCtcPlanner
from tests.helpers.random_tasks import random_task

DT = 0.002
TABLE2 = load_spec("table2")
KINEMATIC = replace(TABLE2, torque_max_Nm=None)
NEW_TARGET = np.array([[1.2, 0.4, -1.0, -1.8, 0.3, -0.2], [0.4, -0.3, -1.3, -2.4, -0.5, 0.2]])
REST = MeasuredState(np.zeros(6), np.zeros(6))


def run(online: OnlinePlanner, target_at, limits_at=lambda t: None, max_time_s: float = 5.0):
    out, t = [], 0.0
    while t < max_time_s:
        setpoint = online.step(t, REST, target_at(t), limits_at(t))
        out.append(setpoint)
        if setpoint.status is OnlineStatus.FINISHED:
            break
        t += DT
    return out


def worst_excess(setpoints, spec) -> float:
    """Worst normalised excess of velocity and acceleration over the limits in use."""
    worst = 0.0
    for s in setpoints:
        a = s.acceleration_limits_rad_s2
        worst = max(worst, float(np.max((np.abs(s.acceleration_rad_s2) - a) / a)),
                    float(np.max(np.abs(s.velocity_rad_s) / spec.velocity_max_rad_s - 1.0)))
    return worst


def test_installed_plan_is_played_as_planned(improved_table1):
    """With the limits it was planned for, the online loop commands the offline plan itself:
    every setpoint equals the plan at that instant; no replan."""
    online = OnlinePlanner(TABLE2, ImprovedCtcPlanner())
    online.install(improved_table1, TABLE1.positions_rad[1:])
    setpoints = run(online, lambda t: TABLE1.positions_rad[1:])
    moving = [s for s in setpoints if s.status is not OnlineStatus.FINISHED]
    t = np.array([s.time_s for s in moving])
    assert np.allclose([s.position_rad for s in moving], improved_table1.position(t),
                       atol=1e-9)
    assert np.allclose([s.acceleration_rad_s2 for s in moving],
                       improved_table1.acceleration(t), atol=1e-7)
    assert online.replans == []
    assert setpoints[-1].status is OnlineStatus.FINISHED


@pytest.mark.parametrize("mode", [ReplanMode.REFERENCE, ReplanMode.PLANNER])
def test_target_change_replans_from_the_commanded_state(improved_table1, mode):
    """At 0.4 s the goal moves: one replan, started from the commanded state (the stream
    stays continuous in q and qd), ending at rest at the new goal, within the limits."""
    online = OnlinePlanner(KINEMATIC, TraditionalCtcPlanner(), OnlineConfig(replan_mode=mode))
    online.install(improved_table1, TABLE1.positions_rad[1:])
    setpoints = run(online, lambda t: NEW_TARGET if t >= 0.4 - 1e-12 else
                    TABLE1.positions_rad[1:])
    replans = [r for r in online.replans if r.succeeded]
    plans = [PlanInUse.CRITICAL_REFERENCE] + ([PlanInUse.OPTIMISED]
                                              if mode is ReplanMode.PLANNER else [])
    assert [r.plan_in_use for r in replans] == plans
    assert all(r.trigger is ReplanTrigger.TARGET_CHANGED for r in replans)
    assert all(r.event_time_s == pytest.approx(0.4) for r in replans)
    assert replans[-1].method is ReplanMethod(mode.value)
    for k in (i for i, s in enumerate(setpoints) if s.replan is not None):
        before, at = setpoints[k - 1], setpoints[k]
        assert np.allclose(at.position_rad, before.position_rad + DT * before.velocity_rad_s,
                           atol=DT * DT * 10.0)
        assert np.allclose(at.velocity_rad_s, before.velocity_rad_s, atol=DT * 2 * 6.28)
    assert np.allclose(setpoints[-1].position_rad, NEW_TARGET[-1], atol=1e-9)
    assert np.allclose(setpoints[-1].velocity_rad_s, 0.0)
    assert worst_excess(setpoints, KINEMATIC) <= 1e-9


def test_limit_drop_retimes_and_keeps_the_new_limit(improved_table1):
    """A 30% drop of the rated accelerations at 0.3 s: the limits in use follow at once,
    the reference is retimed (a RETIME replan), and no setpoint passes the limits in use."""
    online = OnlinePlanner(TABLE2, ImprovedCtcPlanner())
    online.install(improved_table1, TABLE1.positions_rad[1:])
    a0 = TABLE2.acceleration_max_rad_s2
    setpoints = run(online, lambda t: TABLE1.positions_rad[1:],
                    lambda t: a0 * (0.7 if t >= 0.3 else 1.0))
    assert worst_excess(setpoints, TABLE2) <= 1e-9
    drop = next(s for s in setpoints if s.time_s >= 0.3)
    assert np.allclose(drop.acceleration_limits_rad_s2, 0.7 * a0)
    assert [r.method for r in online.replans] == [ReplanMethod.RETIME]
    assert np.allclose(setpoints[-1].position_rad, TABLE1.positions_rad[-1], atol=1e-9)


def test_limit_drop_computes_no_controllable_set_inside_step(improved_table1, monkeypatch):
    """With the loop's idle time given to the worker (``work()``), a 30% drop and its retime
    run the backward pass only outside ``step()``; the limits in use are kept and the
    retime's record says it was made (its latency is the in-step share only)."""
    from ctc.online.scaling_filter.capacity import BackwardPass

    online = OnlinePlanner(TABLE2, ImprovedCtcPlanner())
    online.install(improved_table1, TABLE1.positions_rad[1:])
    a0 = TABLE2.acceleration_max_rad_s2
    original = BackwardPass.bounds
    state = {"in_step": False, "outside": 0}

    def counted(self, *args, **kwargs):
        assert not state["in_step"], "a controllable set was computed inside step()"
        state["outside"] += 1
        return original(self, *args, **kwargs)

    monkeypatch.setattr(BackwardPass, "bounds", counted)
    setpoints, t = [], 0.0
    while t < 5.0:
        state["in_step"] = True
        setpoint = online.step(t, REST, TABLE1.positions_rad[1:],
                               a0 * (0.7 if t >= 0.3 else 1.0))
        state["in_step"] = False
        online.work()
        setpoints.append(setpoint)
        if setpoint.status is OnlineStatus.FINISHED:
            break
        t += DT
    assert setpoints[-1].status is OnlineStatus.FINISHED
    assert worst_excess(setpoints, TABLE2) <= 1e-9
    assert state["outside"] >= 2
    assert [r.method for r in online.replans] == [ReplanMethod.RETIME]
    assert online.warm_up_s and all(v >= 0.0 for v in online.warm_up_s.values())


def test_limits_in_use_ignore_noise_and_take_drops():
    """Estimator noise inside the hysteresis band leaves the limits in use alone; a 30% drop
    is taken in the same cycle; a slow rise goes through the low-pass once past the band."""
    online = OnlinePlanner(KINEMATIC, TraditionalCtcPlanner(),
                           OnlineConfig(sigma_margin=0.0))
    rng = np.random.default_rng(0)
    a0 = KINEMATIC.acceleration_max_rad_s2
    for _ in range(200):
        noisy = LimitEstimate(a0 * (1.0 + 0.01 * rng.standard_normal(6)), np.zeros(6))
        used = online.limits_in_use.update(noisy)
    assert np.array_equal(used, a0)
    used = online.limits_in_use.update(LimitEstimate(0.7 * a0, np.zeros(6)))
    assert np.allclose(used, 0.7 * a0)
    for _ in range(200):
        used = online.limits_in_use.update(LimitEstimate(0.8 * a0, np.zeros(6)))
    assert np.allclose(used, 0.8 * a0, rtol=0.05)


class FailingPlanner(Planner):
    """A planner that can never plan (for the fallback test)."""

    kind = PlannerKind.TRADITIONAL

    def _solve(self, problem: PlanningProblem) -> PlanOutput:
        raise PlanningError("no plan", planner=self.name, status=PlanStatus.INFEASIBLE)


def test_failed_replan_keeps_the_running_reference(improved_table1):
    """When the planner raises, the record says so and the first answer (the critical
    reference to the new goal) stays in use and takes the arm there."""
    online = OnlinePlanner(KINEMATIC, FailingPlanner())
    online.install(improved_table1, TABLE1.positions_rad[1:])
    setpoints = run(online, lambda t: NEW_TARGET if t >= 0.2 else TABLE1.positions_rad[1:])
    failed = [r for r in online.replans if not r.succeeded]
    assert failed and failed[0].error is not None and "no plan" in failed[0].error
    assert failed[0].plan_in_use is PlanInUse.CRITICAL_REFERENCE
    assert np.allclose(setpoints[-1].position_rad, NEW_TARGET[-1], atol=1e-9)


def test_first_plan_from_rest_without_an_installed_plan():
    """Without an installed plan the first step plans from the measured position at rest."""
    online = OnlinePlanner(KINEMATIC, TraditionalCtcPlanner(),
                           OnlineConfig(replan_mode=ReplanMode.REFERENCE))
    setpoints = run(online, lambda t: TABLE1.positions_rad[1:])
    assert online.replans[0].trigger is ReplanTrigger.INITIAL and online.replans[0].succeeded
    assert np.allclose(setpoints[-1].position_rad, TABLE1.positions_rad[-1], atol=1e-9)
    assert worst_excess(setpoints, KINEMATIC) <= 1e-9


@pytest.mark.parametrize("seed", range(12))
def test_critical_reference_keeps_limits_at_rate_1(seed):
    """Seeded random waypoints and specs: the critical reference starts and ends as asked,
    passes every waypoint, stays in the position range and, at rate 1, keeps velocity and
    (derated) acceleration to within a sampling margin of 1%."""
    task = random_task(seed)
    spec = replace(task.problem.spec, torque_max_Nm=None)
    q = task.problem.waypoints.positions_rad
    try:
        ref = critical_reference(q, spec, np.zeros(6), np.zeros(6))
    except PlanningError as exc:
        pytest.skip(f"{exc} ({task.describe()})")
    t = np.linspace(0.0, ref.duration_s, 4001)
    qd, qdd = ref.velocity(t), ref.acceleration(t)
    assert np.allclose(ref.position(ref.breaks_s), q, atol=1e-9), task.describe()
    assert np.allclose(qd[[0, -1]], 0.0, atol=1e-9)
    derated = spec.acceleration_limit(qd)
    assert np.max(np.abs(qdd) / derated) <= 1.01, task.describe()
    assert np.max(np.abs(qd) / spec.velocity_max_rad_s) <= 1.01, task.describe()
    assert np.all(ref.position(t) >= spec.position_min_rad - 1e-9)
    assert np.all(ref.position(t) <= spec.position_max_rad + 1e-9)


def test_critical_reference_from_a_moving_state(improved_table1):
    """From Table 1's state at 0.4 s the critical reference starts exactly at q, qd, qdd."""
    q, qd, qdd = (improved_table1.position(0.4), improved_table1.velocity(0.4),
                  improved_table1.acceleration(0.4))
    ref = critical_reference(np.vstack([q, NEW_TARGET]), KINEMATIC, qd, qdd)
    assert np.allclose(ref.position(0.0), q) and np.allclose(ref.velocity(0.0), qd)
    assert np.allclose(ref.acceleration(0.0), qdd)


def test_waypoint_pass_times_of_table1(improved_table1):
    """The closest-approach times of Table 1's waypoints on its plan are increasing and
    the plan is within a step's travel of each waypoint there."""
    times = waypoint_pass_times(improved_table1, TABLE1.positions_rad[1:], DT)
    assert np.all(np.diff(times) > 0.0)
    gap = np.max(np.abs(improved_table1.position(times) - TABLE1.positions_rad[1:]), axis=1)
    assert np.all(gap <= DT * 3.14)


def test_config_rejects_bad_values():
    """Invalid settings raise when the config is built."""
    with pytest.raises(ConfigError):
        OnlineConfig(period_s=0.0)
    with pytest.raises(ConfigError):
        OnlineConfig(limit_replan="retime")  # type: ignore[arg-type]
    with pytest.raises(ConfigError):
        OnlineConfig(period_s=0.004)  # the filter's period differs


def test_filter_statuses_report_the_scaling(improved_table1):
    """Setpoints carry the filter's record; FINISHED at the end."""
    online = OnlinePlanner(TABLE2, ImprovedCtcPlanner(),
                           OnlineConfig(limit_replan=LimitReplan.RETIME))
    online.install(improved_table1, TABLE1.positions_rad[1:])
    setpoints = run(online, lambda t: TABLE1.positions_rad[1:])
    assert setpoints[-1].filter is not None
    assert setpoints[-1].filter.status is FilterStatus.FINISHED
    assert setpoints[0].to_dict()["status"] == "following"
