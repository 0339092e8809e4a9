"""Replans beside the loop: switch instants, continuity, determinism, the worker thread."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest

from ctc.core.problem import PlanningProblem
from ctc.core.spec import load_spec
from ctc.core.waypoints import TABLE1
from ctc.online.config import OnlineConfig, OnlineStatus, PlanInUse, ReplanMode, WorkerMode
from ctc.online.planner import OnlinePlanner
from ctc.online.records import MeasuredState
from ctc.online.replanning import ReferenceBuilder
from ctc.planners.base import PlanOutput
from ctc.planners.improved.config import ImprovedCtcConfig
from ctc.planners.improved.planner import ImprovedCtcPlanner
from ctc.planners.traditional import TraditionalCtcPlanner

DT = 0.002
KINEMATIC = replace(load_spec("table2"), torque_max_Nm=None)
NEW_TARGET = np.array([[1.2, 0.4, -1.0, -1.8, 0.3, -0.2], [0.4, -0.3, -1.3, -2.4, -0.5, 0.2]])
REST = MeasuredState(np.zeros(6), np.zeros(6))
CHANGE_S = 0.4


@pytest.fixture(scope="module")
def offline() -> object:
    return ImprovedCtcPlanner().plan(PlanningProblem(TABLE1, KINEMATIC)).trajectory


def online_planner(offline, mode=ReplanMode.PLANNER, worker=WorkerMode.SIMULATED,
                   planner=None, **config) -> OnlinePlanner:
    planner = planner or ImprovedCtcPlanner(ImprovedCtcConfig.replanning())
    online = OnlinePlanner(KINEMATIC, planner,
                           OnlineConfig(replan_mode=mode, worker=worker,
                                        planner_budget_s=None, **config))
    online.install(offline, TABLE1.positions_rad[1:])
    return online


def target_at(change: bool):
    return lambda t: NEW_TARGET if change and t >= CHANGE_S - 1e-12 else TABLE1.positions_rad[1:]


def run(online: OnlinePlanner, change: bool = True, max_time_s: float = 4.0,
        between=None, until_s: float | None = None):
    """Setpoints of every cycle, and the reference in force after each one."""
    setpoints, references = [], []
    k = 0
    try:
        while k * DT < max_time_s and (until_s is None or k * DT <= until_s + 1e-12):
            t = k * DT
            setpoint = online.step(t, REST, target_at(change)(t))
            (between or online.work)()
            setpoints.append(setpoint)
            references.append(online.reference)
            if setpoint.status is OnlineStatus.FINISHED:
                break
            k += 1
    finally:
        online.close()
    return setpoints, references


def state(setpoint) -> np.ndarray:
    return np.concatenate([setpoint.position_rad, setpoint.velocity_rad_s,
                           setpoint.acceleration_rad_s2])


def commanded_at_start(record, setpoint) -> np.ndarray:
    """The setpoint the new plan's filter commands at its start: the plan's start state,
    qdd plus the filter's own time scaling there (qd * rate_dot, rate 1)."""
    q, qd, qdd = (np.array(x) for x in (record.start_position_rad, record.start_velocity_rad_s,
                                       record.start_acceleration_rad_s2))
    return np.concatenate([q, qd, qdd + qd * setpoint.filter.rate_dot_per_s])


def test_each_plan_starts_at_the_state_the_running_plan_commands_at_its_switch(offline):
    """The critical reference starts exactly (1e-9) at the setpoint the old plan commands at
    the switch instant (a run without the new target), the warm-started plan at the one the
    critical reference commands then (a run that stops at the first answer); each new
    reference itself starts at that state and the commanded stream takes it over there."""
    replanned, references = run(online_planner(offline))
    old, _ = run(online_planner(offline), change=False)
    first_only, _ = run(online_planner(offline, ReplanMode.REFERENCE))
    records = [s.replan for s in replanned if s.replan is not None]
    assert [r.plan_in_use for r in records] == [PlanInUse.CRITICAL_REFERENCE,
                                                 PlanInUse.OPTIMISED]
    for record, runner in zip(records, (old, first_only)):
        k = round(record.time_s / DT)
        assert record.event_time_s == pytest.approx(CHANGE_S) and k * DT > CHANGE_S
        start = np.concatenate([record.start_position_rad, record.start_velocity_rad_s,
                                record.start_acceleration_rad_s2])
        np.testing.assert_allclose(start, state(runner[k]), rtol=0.0, atol=1e-9)
        reference = references[k]
        t0 = np.array([reference.start_time_s])
        np.testing.assert_allclose(np.concatenate([reference.position(t0)[0],
                                                   reference.velocity(t0)[0],
                                                   reference.acceleration(t0)[0]]),
                                   start, rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(state(replanned[k]), commanded_at_start(record,
                                                                           replanned[k]),
                                   rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(state(replanned[k - 1]), state(runner[k - 1]), atol=0.0)
    assert np.allclose(replanned[-1].position_rad, NEW_TARGET[-1], atol=1e-9)


def test_simulated_worker_is_deterministic(offline):
    """Two runs give the same setpoints bit for bit and the same switch instants."""
    a, _ = run(online_planner(offline))
    b, _ = run(online_planner(offline))
    assert np.array_equal(np.array([state(s) for s in a]), np.array([state(s) for s in b]))
    assert [s.replan.time_s for s in a if s.replan] == [s.replan.time_s for s in b if s.replan]


def test_step_never_plans(offline, monkeypatch):
    """Every new reference is built in the worker's share of the cycle, none inside step()."""
    phase = {"now": "work"}
    seen: list[str] = []
    build = ReferenceBuilder.build_stage

    def watched(self, *args, **kwargs):
        seen.append(phase["now"])
        return build(self, *args, **kwargs)

    monkeypatch.setattr(ReferenceBuilder, "build_stage", watched)
    online = online_planner(offline)
    original_step = online.step

    def step(*args):
        phase["now"] = "step"
        try:
            return original_step(*args)
        finally:
            phase["now"] = "work"

    online.step = step  # type: ignore[method-assign]
    run(online)
    assert seen == ["work", "work"]


def test_thread_worker_gives_the_simulated_result_when_waited_for(offline):
    """On a worker thread, waited for after every cycle, a run equals the simulated one."""
    simulated, _ = run(online_planner(offline))
    threaded_online = online_planner(offline, worker=WorkerMode.THREAD)
    threaded, _ = run(threaded_online, between=threaded_online.wait_for_worker)
    assert np.array_equal(np.array([state(s) for s in simulated]),
                          np.array([state(s) for s in threaded]))


class SlowPlanner(TraditionalCtcPlanner):
    """The traditional CTC, 0.2 s slower (a planner that misses its switch instant)."""

    def _solve(self, problem: PlanningProblem) -> PlanOutput:
        time.sleep(0.2)
        return super()._solve(problem)


def test_late_plan_is_dropped_and_the_first_answer_kept(offline):
    """A plan ready after its switch instant (a thread, the loop paced at 500 Hz) is not
    switched to: the record says late, the plan in use stays, the stream stays
    continuous, and it is asked for again with twice the lead."""
    online = online_planner(offline, worker=WorkerMode.THREAD, planner=SlowPlanner(),
                            first_answer_lead_s=0.05, optimised_lead_s=0.02, late_retries=1)
    started = time.perf_counter()

    def paced() -> None:
        time.sleep(max(started + len(setpoints_seen) * DT - time.perf_counter(), 0.0))
        setpoints_seen.append(None)

    setpoints_seen: list[None] = []
    setpoints, _ = run(online, between=paced, until_s=1.6)
    failed = [r for r in online.replans if not r.succeeded]
    assert "late" in (failed[0].error or "") and failed[0].event_time_s == CHANGE_S
    assert any(r.event_time_s > CHANGE_S for r in online.replans)  # asked for again
    # (under a heavy load the first answer itself may come late: then the old plan runs on)
    assert failed[0].plan_in_use in (PlanInUse.RUNNING, PlanInUse.CRITICAL_REFERENCE)
    q = np.array([s.position_rad for s in setpoints])
    qd = np.array([s.velocity_rad_s for s in setpoints])
    assert np.max(np.abs(np.diff(q, axis=0) - DT * qd[:-1])) <= DT * DT * 10.0


def test_first_answer_kept_at_rate_one_needs_no_backward_pass(offline, monkeypatch):
    """A critical reference that keeps its limits at rate 1 gets its filter without a
    backward pass (its faster set waits for the worker, and then equals the set the filter
    computes at once without deferral); one the limits do not keep gets its set at once."""
    from ctc.online.replanning import critical_reference
    from ctc.online.scaling_filter.capacity import BackwardPass
    from ctc.online.scaling_filter.filter import AdaptiveScalingFilter

    online = online_planner(offline, ReplanMode.REFERENCE)
    computer = online._executor.computer
    kept = critical_reference(TABLE1.positions_rad, replace(
        KINEMATIC, acceleration_max_rad_s2=0.98 * KINEMATIC.acceleration_max_rad_s2),
        np.zeros(6), np.zeros(6))
    calls = {"n": 0}
    original = BackwardPass.bounds

    def counted(self, *args, **kwargs):
        calls["n"] += 1
        return original(self, *args, **kwargs)

    monkeypatch.setattr(BackwardPass, "bounds", counted)
    scaling = computer.new_filter(kept, KINEMATIC, 2.0)
    assert calls["n"] == 0 and scaling.capacity_request is not None
    scaling.capacity_request.compute()
    deferred_b = scaling.capacity_request.result[0]
    direct = AdaptiveScalingFilter(kept, KINEMATIC, replace(online.config.filter,
                                                            rate_max=2.0))
    assert np.allclose(deferred_b, direct._capacity._cap_b, rtol=0.0, atol=1e-12)
    calls["n"] = 0
    tight = replace(KINEMATIC, acceleration_max_rad_s2=0.9 * KINEMATIC.acceleration_max_rad_s2)
    scaling = computer.new_filter(kept, tight, 2.0)
    assert calls["n"] == 1 and scaling.capacity_request is None
    online.close()


def test_first_answer_past_its_limits_before_a_break_computes_its_set_there(offline,
                                                                             monkeypatch):
    """A reference that leaves its limits at rate 1 only before its first interior break
    gets its first set from one backward pass on the segments before it (a grid that ends
    there); the whole reference's set waits for the worker and then equals the set the
    filter computes at once without deferral."""
    from ctc.online.replanning import critical_reference
    from ctc.online.scaling_filter.capacity import BackwardPass
    from ctc.online.scaling_filter.filter import AdaptiveScalingFilter

    online = online_planner(offline, ReplanMode.REFERENCE)
    computer = online._executor.computer
    w = TABLE1.positions_rad
    reference = critical_reference(np.vstack([w[0], w[1], 0.5 * (w[1] + w[2])]), replace(
        KINEMATIC, acceleration_max_rad_s2=0.98 * KINEMATIC.acceleration_max_rad_s2),
        np.zeros(6), np.zeros(6))
    tight = replace(KINEMATIC, acceleration_max_rad_s2=0.9 * KINEMATIC.acceleration_max_rad_s2)
    grid_ends = []
    original = BackwardPass.bounds

    def counted(self, *args, **kwargs):
        grid_ends.append(float(self.grid.s[-1]))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(BackwardPass, "bounds", counted)
    scaling = computer.new_filter(reference, tight, 2.0)
    assert grid_ends == [pytest.approx(float(reference.breaks_s[1]))]
    assert scaling.start_viable and scaling.capacity_request is not None
    scaling.capacity_request.compute()
    direct = AdaptiveScalingFilter(reference, tight, replace(online.config.filter,
                                                             rate_max=2.0))
    assert np.allclose(scaling.capacity_request.result[0], direct._capacity._cap_b,
                       rtol=0.0, atol=1e-12)
    online.close()
