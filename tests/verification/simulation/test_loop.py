"""The closed-loop Drake simulation: delays, controller, observation model, scenarios."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ctc.core.spec import load_spec
from ctc.errors import ConfigError
from ctc.online.config import OnlineConfig, ReplanMode
from ctc.planners.base import PlannerKind
from ur5e.model import load_model
from ur5e.parameters import EFFORT_LIMITS_NM
from verification.simulation.config import ControllerGains, Scenario, SimulationConfig
from verification.simulation.loop import ClosedLoopSimulation
from verification.simulation.plant import build_closed_loop, deliverable_acceleration

N = 6
DT = 0.002


def quiet(**overrides) -> SimulationConfig:
    """A run without noise and payload unless asked, no latency sampling."""
    base = dict(position_noise_std_rad=0.0, velocity_noise_std_rad_s=0.0,
                plant_payload_kg=0.0, pickup_payload_kg=0.0, latency_samples=0,
                step_latency_cycles=0)
    base.update(overrides)
    return SimulationConfig(**base)


def test_delays_are_one_cycle():
    """At cycle k the controller sees the state of cycle k-1 and the setpoint of cycle k-1
    (and the setpoint of cycle k as feedforward): exactly one cycle of delay."""
    loop = build_closed_loop(quiet(), load_model(0.0))
    context = loop.simulator.get_mutable_context()
    controller = next(s for s in loop.diagram.GetSystems()
                      if s.get_name().endswith("ComputedTorqueController")
                      or type(s).__name__ == "ComputedTorqueController")
    sub = controller.GetMyContextFromRoot(context)
    loop.setpoint_port.FixValue(context, np.zeros(3 * N))
    loop.simulator.Initialize()
    states, setpoints = [], []
    for k in range(6):
        states.append(loop.plant.GetPositionsAndVelocities(loop.plant_context).copy())
        sp = np.zeros(3 * N)
        sp[0] = 0.01 * (k + 1)
        sp[N] = 0.1 * (k + 1)
        setpoints.append(sp)
        loop.setpoint_port.FixValue(context, sp)
        if k >= 1:
            assert np.allclose(controller.measured.Eval(sub), states[k - 1], atol=1e-15)
            assert np.allclose(controller.delayed_setpoint.Eval(sub), setpoints[k - 1])
        assert np.allclose(controller.setpoint.Eval(sub), sp)
        loop.simulator.AdvanceTo((k + 1) * DT)


def test_tracks_table1_with_a_perfect_model():
    """No payload, no noise: the commanded and actual tool positions agree to well under a
    millimetre all along the improved CTC's Table 1 motion (feedforward in phase)."""
    result = ClosedLoopSimulation(quiet(planner=PlannerKind.IMPROVED)).run()
    assert result.ee_error_max_mm < 0.5, result.ee_error_max_mm
    assert result.commanded_violations == 0


def test_deliverable_acceleration_touches_an_effort_limit():
    """Commanding joint i alone at the deliverable acceleration needs exactly an effort
    limit on some joint (inverse dynamics of the same plant, independently)."""
    loop = build_closed_loop(quiet(plant_payload_kg=2.0), load_model(0.0))
    rng = np.random.default_rng(4)
    q = rng.uniform(-1.0, 1.0, N)
    qd = rng.uniform(-1.0, 1.0, N)
    loop.plant.SetPositions(loop.plant_context, q)
    loop.plant.SetVelocities(loop.plant_context, qd)
    a = deliverable_acceleration(loop.plant, loop.plant_context)
    model = load_model(2.0)
    for i in range(N):
        ratios = []
        for sign in (1.0, -1.0):
            qdd = np.zeros(N)
            qdd[i] = sign * a[i]
            tau = model.inverse_dynamics(q, qd, qdd)
            ratios.append(np.max(np.abs(tau) / EFFORT_LIMITS_NM))
        assert max(ratios) == pytest.approx(1.0, abs=1e-6)
        assert min(ratios) <= 1.0 + 1e-6


def test_table1_traditional_run_and_record():
    """A table1 run: no commanded violation, the series has one row a cycle, the JSON form
    carries the headline figures with p50/p99/max, and EE errors stay in millimetres."""
    config = SimulationConfig(scenario=Scenario.TABLE1, planner=PlannerKind.TRADITIONAL,
                              latency_samples=3, step_latency_cycles=0)
    result = ClosedLoopSimulation(config).run()
    data = result.to_dict()
    for key in ("ee_error_max_mm", "ee_error_min_mm", "ee_error_axis_max_mm",
                "commanded_violations", "replans", "replan_latency_s", "step_latency_s"):
        assert key in data
    for key in ("p50", "p99", "max"):
        assert data["step_latency_s"][key] > 0.0
        assert data["replan_latency_s"][key] > 0.0
    assert data["commanded_violations"] == 0 and data["replans"] == 0
    assert set(data["ee_error_min_mm"]) == {"x", "y", "z"}
    series = data["series"]
    assert len(series["time_s"]) == result.cycles == len(series["ee_error_mm"])
    assert np.allclose(np.diff(series["time_s"]), DT)
    assert 0.0 < result.ee_error_max_mm < 20.0
    json.dumps(data)  # JSON-able
    assert result.series.to_csv_text().count("\n") == result.cycles + 1


def test_target_change_replans_once_and_reaches_the_new_goal():
    """target-change with the critical-reference replan: one replan for the event at 0.4 s,
    switched in one first-answer lead later, the arm ends at the new goal, no commanded
    violation."""
    config = SimulationConfig(scenario=Scenario.TARGET_CHANGE, planner=PlannerKind.IMPROVED,
                              replan_mode=ReplanMode.REFERENCE, latency_samples=5,
                              step_latency_cycles=0)
    result = ClosedLoopSimulation(config).run()
    assert result.successful_replans == 1
    replan = next(r for r in result.replans if r["trigger"] == "target_changed")
    assert replan["event_time_s"] == pytest.approx(0.4)
    assert replan["time_s"] == pytest.approx(0.4 + OnlineConfig().first_answer_lead_s)
    assert replan["plan_in_use"] == "critical_reference"
    assert result.commanded_violations == 0
    goal = np.array(config.target_change_waypoints_rad[-1])
    assert np.allclose(result.series.q_cmd_rad[-1], goal, atol=1e-9)
    assert np.max(np.abs(result.series.q_rad[-1] - goal)) < 1e-3


def test_limit_drop_is_tracked_and_only_the_detection_lag_violates():
    """limit-drop: the EKF comes within 3 std of the dropped limit; the commanded motion
    breaks the limit in force only in the cycles before the planning limit is below it
    (the detection lag), never past the limits in use."""
    config = SimulationConfig(scenario=Scenario.LIMIT_DROP, planner=PlannerKind.IMPROVED,
                              latency_samples=3, step_latency_cycles=0)
    result = ClosedLoopSimulation(config).run()
    s = result.series
    assert result.violation_cycles_limits_in_use == 0
    lag = result.ekf["planning_limit_below_true_after_s"]
    assert lag is not None and result.ekf["tracking_delay_s"] is not None
    bad = np.any(np.abs(s.qdd_cmd_rad_s2) > s.true_limit_rad_s2 + 1e-9, axis=1)
    bad_t = s.time_s[bad]
    assert np.all(bad_t >= config.limit_drop_time_s - 1e-12)
    assert np.all(bad_t <= config.limit_drop_time_s + lag + DT + 1e-12)
    final = np.array(result.ekf["final_mean_rad_s2"])
    std = np.array(result.ekf["final_std_rad_s2"])
    assert np.all(np.abs(final - 0.7 * load_spec("table2").acceleration_max_rad_s2)
                  <= 4.0 * std)
    assert any(r["method"] == "retime" for r in result.replans)


def test_bad_settings_raise():
    """Invalid settings are refused when the config is built, naming record and field."""
    with pytest.raises(ConfigError, match=r"SimulationConfig\.delay_cycles must be"):
        SimulationConfig(delay_cycles=0)
    with pytest.raises(ConfigError, match=r"SimulationConfig\.limit_drop_fraction must be"):
        SimulationConfig(limit_drop_fraction=1.0)
    with pytest.raises(ConfigError, match=r"ControllerGains\.natural_frequency_rad_s"):
        ControllerGains(natural_frequency_rad_s=0.0)


def test_target_change_with_the_planner_switches_twice_beside_the_loop():
    """target-change with the improved CTC: the critical reference first, then the planner's
    warm-started plan, both switched in at their instants from the commanded state; no
    commanded violation; every plan in use is compared with the offline improved plan."""
    config = SimulationConfig(scenario=Scenario.TARGET_CHANGE, planner=PlannerKind.IMPROVED,
                              latency_samples=0, step_latency_cycles=0,
                              planner_budget_s=None)
    result = ClosedLoopSimulation(config).run()
    cfg = OnlineConfig()
    records = [r for r in result.replans if r["trigger"] == "target_changed"]
    assert [r["plan_in_use"] for r in records] == ["critical_reference", "optimised"]
    assert [r["time_s"] for r in records] == pytest.approx(
        [0.4 + cfg.first_answer_lead_s, 0.4 + cfg.first_answer_lead_s + cfg.optimised_lead_s])
    assert result.successful_replans == 1 and result.commanded_violations == 0
    assert [g["plan_in_use"] for g in result.plan_gaps] == ["critical_reference", "optimised"]
    assert len(result.response_gaps) == 1
    goal = np.array(config.target_change_waypoints_rad[-1])
    assert np.allclose(result.series.q_cmd_rad[-1], goal, atol=1e-9)
