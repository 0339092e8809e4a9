"""Closed-loop simulation of the online planner with Drake, at the UR5e's 500 Hz.

The settings are a :class:`verification.simulation.config.SimulationConfig`, the Drake
diagram (plant, computed-torque controller, encoder noise and delay) is built by
:func:`verification.simulation.plant.build_closed_loop`, the figures are a
:class:`verification.simulation.results.SimulationResult`.

**The loop**: each cycle the outer loop reads the measured state, feeds the EKF, asks
:meth:`ctc.online.planner.OnlinePlanner.step` for the setpoint (its wall time is the step
latency), fixes it on the diagram's setpoint input and advances the Simulator one period.

**EKF observations** (:class:`ctc.online.ekf.AccelerationLimitEstimator`, Eqs. 10-11 of
the paper): every cycle, for each joint i, the acceleration the true arm can deliver now,

    z_i = min(a_i,0_true(t) - k_i ||qd||,  a_i,torque(q, qd)) + v,   v ~ N(0, sigma_z^2),

where a_i,0_true is the rated acceleration in force (the spec's; 30% less after the drop in
``limit-drop``), k_i the derating of Eq. 9 and a_i,torque the largest |qdd_i| the true
plant (its payload included) reaches alone (the other joints not accelerating) within the
effort limits at the current state, from its mass matrix and bias torques. With Table 2
the rated term binds (the torque term is several times larger). Only ``limit-drop`` plans
with the estimate (mean minus ``sigma_margin`` standard deviations); the other scenarios
record it and plan with the spec's limits.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ctc.core.problem import PlanningProblem
from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.core.waypoints import TABLE1
from ctc.online.config import OnlineConfig, OnlineStatus, PlanInUse, ReplanMode, WorkerMode
from ctc.online.ekf import AccelerationLimitEstimator
from ctc.online.planner import OnlinePlanner
from ctc.online.records import MeasuredState
from ctc.planners.base import Planner, PlannerKind
from ctc.planners.registry import make_planner
from ur5e.model import load_model
from ur5e.parameters import NUM_JOINTS
from verification.simulation.config import Scenario, SimulationConfig
from verification.simulation.latency import LatencyStats
from verification.simulation.offline_gap import plan_gaps, response_gaps, retime_paths
from verification.simulation.plant import (
    MIN_PAYLOAD_BODY_KG,
    ClosedLoop,
    build_closed_loop,
    deliverable_acceleration,
    prime_delays,
)
from verification.simulation.record import (
    CycleRecord,
    garbage_collection_paused,
    gil_switch_interval,
)
from verification.simulation.replay import (
    exact_set_latency,
    shadow_replan_latency,
    step_latencies,
)
from verification.simulation.results import (
    CpuLatency,
    SimulationResult,
    SimulationSeries,
    ekf_figures,
    saturated_cycles,
    status_counts,
    verify_commanded,
    violation_cycles,
)

if TYPE_CHECKING:
    from ctc.online.ekf import LimitEstimate
    from ctc.online.records import Setpoint

N = NUM_JOINTS
# the planner's replan stage is timed from this many states at most (each ~10-100 ms)
OPTIMISED_SAMPLES = 200


def replan_planner(kind: PlannerKind) -> Planner:
    """The planner the online loop replans with for ``kind``: the improved CTC with its
    replanning configuration (:meth:`ImprovedCtcConfig.replanning`), the others with their
    defaults."""
    if kind is PlannerKind.IMPROVED:
        from ctc.planners.improved.config import ImprovedCtcConfig

        return make_planner(kind, ImprovedCtcConfig.replanning())
    return make_planner(kind)


@dataclass
class _Run:
    """One run's diagram, estimator, online planner and record, and where it stands."""

    loop: ClosedLoop
    estimator: AccelerationLimitEstimator
    online: OnlinePlanner
    record: CycleRecord
    picked_up: bool = False
    finished_at: float | None = None


class ClosedLoopSimulation:
    """One scenario, one planner, one seed: build, run, measure."""

    def __init__(self, config: SimulationConfig, planner: Planner | None = None,
                 online_config: OnlineConfig | None = None,
                 offline_planner: Planner | None = None) -> None:
        self.config = config
        # the planner of the motion installed at the start (default: config.planner's)
        self.offline_planner = offline_planner or make_planner(config.planner)
        self.planner = planner or replan_planner(config.planner)
        self.online_config = online_config or OnlineConfig(
            period_s=config.period_s, replan_mode=config.replan_mode,
            sigma_margin=config.ekf.sigma_margin, worker=config.worker,
            planner_budget_s=config.planner_budget_s)
        spec = config.spec
        self.planning_model = load_model(spec.payload_kg) if spec.torque_max_Nm is not None \
            else None
        self.controller_model = load_model(spec.payload_kg)
        self.observation_rng = np.random.default_rng(config.seed + 1)

    # -- scenario definitions -----------------------------------------------------------------
    @property
    def plans_with_estimate(self) -> bool:
        """Whether the online planner plans with the EKF's estimate (limit-drop only)."""
        return self.config.scenario is Scenario.LIMIT_DROP

    def target_at(self, t_s: float) -> np.ndarray:
        """The target waypoints (after the start) in force at ``t_s``."""
        cfg = self.config
        if cfg.scenario is Scenario.TARGET_CHANGE and t_s >= cfg.target_change_time_s - 1e-12:
            return np.array(cfg.target_change_waypoints_rad, dtype=float)
        return TABLE1.positions_rad[1:]

    def dropped(self, t_s: float) -> bool:
        cfg = self.config
        return cfg.scenario is Scenario.LIMIT_DROP and t_s >= cfg.limit_drop_time_s - 1e-12

    def true_rated_acceleration(self, t_s: float) -> np.ndarray:
        """The rated acceleration in force at ``t_s`` (n,) [rad/s^2]."""
        a0 = np.array(self.config.spec.acceleration_max_rad_s2, dtype=float)
        return a0 * (1.0 - self.config.limit_drop_fraction) if self.dropped(t_s) else a0

    def true_payload(self, t_s: float) -> float:
        cfg = self.config
        return cfg.plant_payload_kg + (cfg.pickup_payload_kg if self.dropped(t_s) else 0.0)

    def spec_in_force(self, t_s: float) -> ConstraintSpec:
        """The spec the commanded motion is held to at ``t_s``: rated accelerations in force
        and the payload the arm carries then."""
        spec = self.config.spec
        return replace(spec, acceleration_max_rad_s2=self.true_rated_acceleration(t_s),
                       payload_kg=self.true_payload(t_s),
                       name=f"{spec.name} in force at {t_s:.3f} s")

    # -- the run ------------------------------------------------------------------------------
    def online_planner(self) -> OnlinePlanner:
        """A fresh online planner with this simulation's spec, planner, settings and model."""
        return OnlinePlanner(self.config.spec, self.planner, self.online_config,
                             self.planning_model)

    def offline_plan(self) -> JointTrajectory:
        """The planner's offline plan of Table 1 under the spec (the planning limits of the
        first cycle in limit-drop, where the planner plans with the EKF's estimate)."""
        spec = self.config.spec
        if self.config.scenario is Scenario.LIMIT_DROP:
            estimator = AccelerationLimitEstimator(spec, self.config.ekf)
            spec = replace(spec, acceleration_max_rad_s2=estimator.estimate().planning_limits(
                self.config.ekf.sigma_margin))
        return self.offline_planner.plan(PlanningProblem(TABLE1, spec)).trajectory

    def run(self) -> SimulationResult:
        cfg = self.config
        loop = build_closed_loop(cfg, self.controller_model)
        estimator = AccelerationLimitEstimator(cfg.spec, cfg.ekf)
        online = self.online_planner()
        offline = self.offline_plan()
        online.install(offline, self.target_at(0.0),
                       estimator.estimate() if self.plans_with_estimate else None)
        self._start_at_rest(loop)
        run = _Run(loop, estimator, online, CycleRecord())
        try:
            with garbage_collection_paused(collect_first=True), \
                    gil_switch_interval(cfg.gil_switch_interval_s
                                        if cfg.worker is WorkerMode.THREAD else None):
                self._cycles(run)
        finally:
            online.close()
        return self._result(run, offline)

    def _start_at_rest(self, loop: ClosedLoop) -> None:
        """The arm at Table 1's first waypoint, standing still, and the simulator ready."""
        context = loop.simulator.get_mutable_context()
        q0 = TABLE1.positions_rad[0]
        loop.plant.SetPositions(loop.plant_context, q0)
        loop.plant.SetVelocities(loop.plant_context, np.zeros(N))
        # the delays start full of the resting state (the arm has been standing still)
        rest = np.concatenate([q0, np.zeros(N)])
        loop.setpoint_port.FixValue(context, np.concatenate([rest, np.zeros(N)]))
        prime_delays(loop, rest)
        loop.simulator.Initialize()

    def _cycles(self, run: _Run) -> None:
        """Every control cycle, until the motion has settled or the time is up."""
        cfg = self.config
        paced = cfg.worker is WorkerMode.THREAD
        started = time.perf_counter()
        k = 0
        while True:
            t = k * cfg.period_s
            if paced:  # a worker thread works in wall time: the loop keeps the 500 Hz pace
                _sleep_until(started + t)
            setpoint = self._cycle(run, t)
            if setpoint.status is not OnlineStatus.FINISHED or run.online.replan_pending:
                run.finished_at = None  # a new plan took over, or one is on its way
            elif run.finished_at is None:
                run.finished_at = t
            if run.finished_at is not None and t >= run.finished_at + cfg.settle_s - 1e-12:
                break
            if t >= cfg.max_time_s - 1e-12:
                break
            k += 1
            run.loop.simulator.AdvanceTo(k * cfg.period_s)

    def _cycle(self, run: _Run, t: float) -> Setpoint:
        """One cycle at ``t``: measure, estimate, step the online planner, command, record."""
        loop, rec = run.loop, run.record
        self._pick_up(run, t)
        context = loop.simulator.get_mutable_context()
        x = loop.plant.GetPositionsAndVelocities(loop.plant_context).copy()
        y = loop.measured_port.Eval(context).copy()
        start = time.perf_counter()
        estimate = run.estimator.observe(self._observation(loop, x, t), y[N:])
        rec.ekf_s.append(time.perf_counter() - start)
        measured = MeasuredState(y[:N], y[N:])
        limits_arg = estimate if self.plans_with_estimate else None
        start, cpu = time.perf_counter(), time.thread_time()
        setpoint = run.online.step(t, measured, self.target_at(t), limits_arg)
        rec.step_s.append(time.perf_counter() - start)
        rec.step_cpu_s.append(time.thread_time() - cpu)
        run.online.work()  # the worker's share of the cycle, outside step()
        rec.measured.append(measured)
        rec.limits_arg.append(limits_arg)
        rec.replanned.append(setpoint.replan is not None)
        self._note_reference(run)
        loop.setpoint_port.FixValue(context, np.concatenate([
            setpoint.position_rad, setpoint.velocity_rad_s, setpoint.acceleration_rad_s2]))
        torque = loop.torque_port.Eval(context).copy()
        self._record(rec, t, x, setpoint, torque, estimate)
        return setpoint

    def _pick_up(self, run: _Run, t: float) -> None:
        """At the drop, the picked-up mass joins the plant's payload (once)."""
        loop = run.loop
        if self.dropped(t) and not run.picked_up and loop.payload_body is not None:
            loop.payload_body.SetMass(loop.plant_context, max(self.true_payload(t),
                                                              MIN_PAYLOAD_BODY_KG))
            run.picked_up = True

    @staticmethod
    def _note_reference(run: _Run) -> None:
        """Keep each new reference of the online planner with the limits it was planned to."""
        reference = run.online.reference
        references = run.record.references
        if reference is not None and (not references or references[-1][0] is not reference):
            references.append((reference,
                               run.online.planning_spec().acceleration_max_rad_s2.copy()))

    def _observation(self, loop: ClosedLoop, x: np.ndarray, t: float) -> np.ndarray:
        """z (n,) [rad/s^2]: the deliverable acceleration of the true arm, with noise."""
        spec = self.config.spec
        rated = self.true_rated_acceleration(t) \
            - spec.velocity_derating_per_s * float(np.linalg.norm(x[N:]))
        torque_bound = deliverable_acceleration(loop.plant, loop.plant_context)
        noise = self.observation_rng.normal(0.0, self.config.observation_noise_std_rad_s2, N)
        return np.minimum(rated, torque_bound) + noise

    def _record(self, rec: CycleRecord, t: float, x: np.ndarray, setpoint: Setpoint,
                torque: np.ndarray, estimate: LimitEstimate) -> None:
        model = self.controller_model
        rec.t.append(t)
        rec.q_cmd.append(setpoint.position_rad.copy())
        rec.qd_cmd.append(setpoint.velocity_rad_s.copy())
        rec.qdd_cmd.append(setpoint.acceleration_rad_s2.copy())
        rec.q.append(x[:N])
        rec.ee_cmd.append(model.pose(setpoint.position_rad).translation().copy())
        rec.ee.append(model.pose(x[:N]).translation().copy())
        rec.torque.append(torque)
        rec.ekf_mean.append(estimate.mean_rad_s2.copy())
        rec.ekf_std.append(estimate.std_rad_s2.copy())
        rec.true_limit.append(self.true_rated_acceleration(t))
        rec.limits_in_use.append(setpoint.acceleration_limits_rad_s2.copy())
        f = setpoint.filter
        rec.rate.append(f.rate if f is not None else 0.0)
        rec.sigma.append(f.sigma_s if f is not None else 0.0)
        rec.filter_status.append(f.status.value if f is not None else "none")
        rec.online_status.append(setpoint.status.value)
        rec.payload.append(self.true_payload(t))
        rec.reference_index.append(len(rec.references) - 1)
        rec.targets.append(self.target_at(t))

    # -- figures ------------------------------------------------------------------------------
    def _result(self, run: _Run, offline: JointTrajectory) -> SimulationResult:
        cfg, rec = self.config, run.record
        s = SimulationSeries.of_record(rec)
        drop_time_s = cfg.limit_drop_time_s if cfg.scenario is Scenario.LIMIT_DROP else None
        violations, details = verify_commanded(s, drop_time_s, self.spec_in_force)
        ee_norm = np.linalg.norm(s.ee_error_mm, axis=1)
        actual = [r.latency_s for r in run.online.replans if r.succeeded]
        shadow, shadow_cpu = shadow_replan_latency(self, rec)
        optimised = None
        if cfg.replan_mode is ReplanMode.PLANNER and cfg.scenario is not Scenario.LIMIT_DROP:
            optimised, _ = shadow_replan_latency(self, rec, PlanInUse.OPTIMISED,
                                                 min(cfg.latency_samples, OPTIMISED_SAMPLES))
        records = tuple(r.to_dict() for r in run.online.replans)
        paths = retime_paths(records, rec)  # a retime's offline plan keeps its path
        gaps = tuple(g.to_dict() for g in plan_gaps(records, cfg.spec, run.finished_at, paths))
        responses = response_gaps(records, cfg.spec, s.time_s, s.q_cmd_rad, s.qd_cmd_rad_s,
                                  s.qdd_cmd_rad_s2, run.finished_at, paths)
        steps = step_latencies(self, rec, offline)
        return SimulationResult(
            cfg, run.finished_at, float(s.time_s[-1]), int(s.time_s.size),
            float(np.max(ee_norm)), s.ee_error_mm.min(axis=0), s.ee_error_mm.max(axis=0),
            violations, tuple(details),
            violation_cycles(cfg.spec, s.qd_cmd_rad_s, s.qdd_cmd_rad_s2, s.true_limit_rad_s2),
            violation_cycles(cfg.spec, s.qd_cmd_rad_s, s.qdd_cmd_rad_s2,
                             s.limits_in_use_rad_s2),
            records, shadow,
            LatencyStats.of(actual, "the replan stages the run made (wall time of each, "
                                    "computed beside the loop)"),
            steps[0], steps[1],
            LatencyStats.of(rec.ekf_s, "AccelerationLimitEstimator.observe, every cycle"),
            status_counts(s.filter_status), ekf_figures(s, drop_time_s),
            saturated_cycles(s.torque_Nm), s if cfg.record_series else None, optimised, gaps,
            responses, dict(run.online.warm_up_s), exact_set_latency(self, rec),
            CpuLatency(shadow_cpu, steps[2]))


def _sleep_until(wall_s: float) -> None:
    """Wait until ``time.perf_counter()`` reaches ``wall_s`` (no wait when it is past)."""
    left = wall_s - time.perf_counter()
    if left > 0.0:
        time.sleep(left)


def simulate(config: SimulationConfig) -> SimulationResult:
    """Run one closed-loop simulation."""
    return ClosedLoopSimulation(config).run()


__all__ = ["ClosedLoopSimulation", "replan_planner", "simulate"]
