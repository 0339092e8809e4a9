"""The figures of a closed-loop run: its per-cycle series, its summary, violation counting.

**Outputs** (:class:`SimulationResult`): end-effector error (commanded tool0 position minus
the actual one, X/Y/Z in mm: the seed's Fig. 5), commanded limit violations (the commanded
setpoint stream, verified by :func:`verification.suite.verify` against the spec in force in
each interval: its payload is the one the arm carries then), replans, replan and step
latencies, EKF estimate against the true limit, and the time series of all of it.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ctc.core.samples import RECORDED, TrajectorySamples
from ctc.core.spec import ConstraintSpec
from ur5e.parameters import EFFORT_LIMITS_NM
from verification.simulation.config import SimulationConfig
from verification.simulation.latency import LatencyStats
from verification.simulation.record import CycleRecord
from verification.suite import verify


@dataclass(frozen=True)
class SimulationSeries:
    """The per-cycle record (K cycles): every array has K rows.

    ``ee_error_mm`` (K, 3) commanded minus actual tool0 position [mm]; ``q_cmd_rad``,
    ``qd_cmd_rad_s``, ``qdd_cmd_rad2`` (K, n) the commanded setpoints; ``q_rad`` (K, n) the
    actual joint angles; ``torque_Nm`` (K, n) the saturated torques applied;
    ``ekf_mean_rad_s2``, ``ekf_std_rad_s2`` (K, n) the EKF; ``true_limit_rad_s2`` (K, n)
    the rated acceleration in force; ``limits_in_use_rad_s2`` (K, n) what the planner kept;
    ``rate`` (K,) the filter's sigma_dot; ``filter_status`` and ``online_status`` (K,).
    """

    time_s: np.ndarray
    ee_error_mm: np.ndarray
    q_cmd_rad: np.ndarray
    qd_cmd_rad_s: np.ndarray
    qdd_cmd_rad_s2: np.ndarray
    q_rad: np.ndarray
    torque_Nm: np.ndarray
    ekf_mean_rad_s2: np.ndarray
    ekf_std_rad_s2: np.ndarray
    true_limit_rad_s2: np.ndarray
    limits_in_use_rad_s2: np.ndarray
    rate: np.ndarray
    filter_status: tuple[str, ...]
    online_status: tuple[str, ...]

    @classmethod
    def of_record(cls, rec: CycleRecord) -> SimulationSeries:
        """The series of a run's record; the end-effector error from tool0 positions [m]."""
        ee_error = (np.array(rec.ee_cmd) - np.array(rec.ee)) * 1e3
        return cls(np.array(rec.t), ee_error, np.array(rec.q_cmd), np.array(rec.qd_cmd),
                   np.array(rec.qdd_cmd), np.array(rec.q), np.array(rec.torque),
                   np.array(rec.ekf_mean), np.array(rec.ekf_std), np.array(rec.true_limit),
                   np.array(rec.limits_in_use), np.array(rec.rate), tuple(rec.filter_status),
                   tuple(rec.online_status))

    def to_dict(self) -> dict:
        out: dict[str, object] = {}
        for name, value in vars(self).items():
            out[name] = value.tolist() if isinstance(value, np.ndarray) else list(value)
        return out

    def to_csv_text(self) -> str:
        """One row a cycle: ``t_s, ee_err_x_mm .. z, q_cmd1..n, qd_cmd1..n, qdd_cmd1..n,
        q1..n, tau1..n, ekf_mean1..n, ekf_std1..n, true_limit1..n, limit_in_use1..n, rate,
        filter_status, online_status``."""
        n = self.q_cmd_rad.shape[1]
        blocks = [("q_cmd", self.q_cmd_rad), ("qd_cmd", self.qd_cmd_rad_s),
                  ("qdd_cmd", self.qdd_cmd_rad_s2), ("q", self.q_rad), ("tau", self.torque_Nm),
                  ("ekf_mean", self.ekf_mean_rad_s2), ("ekf_std", self.ekf_std_rad_s2),
                  ("true_limit", self.true_limit_rad_s2),
                  ("limit_in_use", self.limits_in_use_rad_s2)]
        header = ["t_s", "ee_err_x_mm", "ee_err_y_mm", "ee_err_z_mm"]
        header += [f"{name}{i + 1}" for name, _ in blocks for i in range(n)]
        header += ["rate", "filter_status", "online_status"]
        numeric = np.hstack([self.time_s[:, None], self.ee_error_mm,
                             *[values for _, values in blocks], self.rate[:, None]])
        lines = [",".join(header)]
        for row, fs, os_ in zip(numeric, self.filter_status, self.online_status):
            lines.append(",".join(repr(float(x)) for x in row) + f",{fs},{os_}")
        return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class CpuLatency:
    """The same latencies in the timed thread's CPU time (``time.thread_time``): what the
    work costs without the time the thread waited for a core, so a loaded machine's
    figures can be read beside the wall times (never instead of them)."""

    replan: LatencyStats
    step: LatencyStats

    def to_dict(self) -> dict:
        return {"replan": self.replan.to_dict(), "step": self.step.to_dict()}


@dataclass(frozen=True)
class SimulationResult:
    """The figures of one closed-loop run (see :meth:`to_dict` for the JSON form)."""

    config: SimulationConfig
    motion_end_s: float | None
    simulated_s: float
    cycles: int
    ee_error_max_mm: float
    ee_error_min_xyz_mm: np.ndarray
    ee_error_max_xyz_mm: np.ndarray
    commanded_violations: int
    commanded_violation_details: tuple[dict, ...]
    violation_cycles_true_limits: int
    violation_cycles_limits_in_use: int
    replans: tuple[dict, ...]
    replan_latency: LatencyStats
    actual_replan_latency: LatencyStats
    step_latency: LatencyStats
    step_latency_all: LatencyStats
    ekf_latency: LatencyStats
    filter_status_counts: dict
    ekf: dict
    saturated_cycles: int
    series: SimulationSeries | None
    optimised_replan_latency: LatencyStats | None = None
    plan_gaps: tuple[dict, ...] = ()
    response_gaps: tuple[dict, ...] = ()
    warm_up_s: dict[str, float] = field(default_factory=dict)
    exact_set_latency: LatencyStats | None = None
    cpu: CpuLatency | None = None

    @property
    def successful_replans(self) -> int:
        """Events (a new target, new limits) answered by at least one new plan."""
        return len({r["event_time_s"] for r in self.replans
                    if r["succeeded"] and r["trigger"] != "initial"})

    def to_dict(self, series: bool = True) -> dict:
        """JSON-able: the headline figures (``ee_error_max_mm``, ``commanded_violations``,
        ``replans``, ``replan_latency_s``, ``step_latency_s``) first, then the details and,
        with ``series``, the per-cycle record under ``series``."""
        axes = ("x", "y", "z")
        out = {
            "scenario": self.config.scenario.value,
            "planner": self.config.planner.value,
            "ee_error_max_mm": self.ee_error_max_mm,
            "ee_error_min_mm": dict(zip(axes, self.ee_error_min_xyz_mm.tolist())),
            "ee_error_axis_max_mm": dict(zip(axes, self.ee_error_max_xyz_mm.tolist())),
            "commanded_violations": self.commanded_violations,
            "replans": self.successful_replans,
            "replan_latency_s": self.replan_latency.to_dict(),
            "step_latency_s": self.step_latency.to_dict(),
            "step_latency_all_cycles_s": self.step_latency_all.to_dict(),
            "actual_replan_latency_s": self.actual_replan_latency.to_dict(),
            "optimised_replan_latency_s": None if self.optimised_replan_latency is None
            else self.optimised_replan_latency.to_dict(),
            "plan_gaps": list(self.plan_gaps),
            "response_gaps": list(self.response_gaps),
            "ekf_latency_s": self.ekf_latency.to_dict(),
            "exact_set_latency_s": None if self.exact_set_latency is None
            else self.exact_set_latency.to_dict(),
            "cpu_latency_s": None if self.cpu is None else self.cpu.to_dict(),
            "warm_up_s": {"total": sum(self.warm_up_s.values()), **self.warm_up_s},
            "motion_end_s": self.motion_end_s,
            "simulated_s": self.simulated_s,
            "cycles": self.cycles,
            "violation_cycles_true_limits": self.violation_cycles_true_limits,
            "violation_cycles_limits_in_use": self.violation_cycles_limits_in_use,
            "commanded_violation_details": list(self.commanded_violation_details),
            "replan_records": list(self.replans),
            "filter_status_counts": dict(self.filter_status_counts),
            "saturated_cycles": self.saturated_cycles,
            "ekf": self.ekf,
            "config": self.config.summary(),
        }
        if series and self.series is not None:
            out["series"] = self.series.to_dict()
        return out

    def __repr__(self) -> str:
        return (f"SimulationResult({self.config.scenario.value}, {self.config.planner.value}, "
                f"ee_error_max_mm={self.ee_error_max_mm:.3f}, "
                f"commanded_violations={self.commanded_violations}, "
                f"replans={self.successful_replans}, step p99 "
                f"{self.step_latency.p99_s * 1e3:.3f} ms)")


def violation_cycles(spec: ConstraintSpec, qd: np.ndarray, qdd: np.ndarray,
                     rated: np.ndarray) -> int:
    """Cycles whose setpoint breaks the velocity or (derated, Eq. 9 of the paper)
    acceleration limit beyond the spec's tolerance; ``qd``, ``qdd`` (K, n) [rad/s,
    rad/s^2] the setpoints, ``rated`` (K, n) [rad/s^2] the rated accelerations per cycle."""
    tol = spec.tolerance
    speed = np.linalg.norm(qd, axis=1, keepdims=True)
    accel_limit = rated - spec.velocity_derating_per_s[None, :] * speed
    bad = (np.abs(qd) > spec.velocity_max_rad_s[None, :] + tol.velocity_rad_s) \
        | (np.abs(qdd) > accel_limit + tol.acceleration_rad_s2)
    return int(np.sum(np.any(bad, axis=1)))


def saturated_cycles(torque_Nm: np.ndarray) -> int:
    """Cycles in which some joint's applied torque (K, n) [N m] sits at its effort limit."""
    return int(np.sum(np.any(np.abs(torque_Nm) >= EFFORT_LIMITS_NM * (1 - 1e-9), axis=1)))


def status_counts(statuses: tuple[str, ...]) -> dict[str, int]:
    """How many cycles each status holds, in order of first appearance."""
    counts: dict[str, int] = {}
    for s in statuses:
        counts[s] = counts.get(s, 0) + 1
    return counts


def verify_commanded(series: SimulationSeries, drop_time_s: float | None,
                     spec_in_force: Callable[[float], ConstraintSpec],
                     ) -> tuple[int, list[dict]]:
    """The commanded stream through the verification suite, one call per interval of
    constant spec in force (split at ``drop_time_s`` when the limits drop); returns the
    failed results and what they were."""
    t = series.time_s
    cuts = [0, t.size]
    if drop_time_s is not None:
        k = int(np.searchsorted(t, drop_time_s - 1e-12))
        if 0 < k < t.size:
            cuts = [0, k, t.size]
    failed = 0
    details: list[dict] = []
    for a, b in itertools.pairwise(cuts):
        if b - a < 2:
            continue
        spec = spec_in_force(float(t[a]))
        samples = TrajectorySamples(t[a:b], series.q_cmd_rad[a:b], series.qd_cmd_rad_s[a:b],
                                    series.qdd_cmd_rad_s2[a:b], spec.joint_names,
                                    {"velocity": RECORDED, "acceleration": RECORDED})
        report = verify(samples, spec)
        failed += len(report.violations)
        for r in report.violations:
            details.append({"interval_s": [float(t[a]), float(t[b - 1])],
                            "spec": spec.name, **r.to_dict()})
    return failed, details


def ekf_figures(series: SimulationSeries, drop_time_s: float | None) -> dict:
    """Final estimate, worst tracking error after the first 0.1 s and, when the limits
    drop at ``drop_time_s``, how long after the drop the estimate came within 3 std of the
    new limit on every joint and the planning limit went below it."""
    t, mean, std = series.time_s, series.ekf_mean_rad_s2, series.ekf_std_rad_s2
    true_limit = series.true_limit_rad_s2
    error = mean - true_limit
    settled = t >= 0.1
    out = {"final_mean_rad_s2": mean[-1].tolist(), "final_std_rad_s2": std[-1].tolist(),
           "final_true_rad_s2": true_limit[-1].tolist(),
           "max_abs_error_after_0.1s_rad_s2": float(np.max(np.abs(error[settled])))
           if np.any(settled) else None}
    if drop_time_s is not None:
        after = t >= drop_time_s - 1e-12
        inside = np.all(np.abs(error) <= 3.0 * std, axis=1) & after
        out["tracking_delay_s"] = _first_time_after(t, inside, drop_time_s)
        below = np.all(mean - 3.0 * std <= true_limit, axis=1) & after
        out["planning_limit_below_true_after_s"] = _first_time_after(t, below, drop_time_s)
    return out


def _first_time_after(t: np.ndarray, hit: np.ndarray, since_s: float) -> float | None:
    """Time from ``since_s`` to the first cycle where ``hit`` holds (None when none does)."""
    hits = np.flatnonzero(hit)
    return float(t[hits[0]] - since_s) if hits.size else None


__all__ = [
    "SimulationResult",
    "SimulationSeries",
    "ekf_figures",
    "saturated_cycles",
    "status_counts",
    "verify_commanded",
    "violation_cycles",
]
