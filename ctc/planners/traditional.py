"""The traditional Critical Test Curve planner: Sec. 2.1 of the paper, as written.

Each segment between consecutive waypoints is one cubic in normalized time tau in [0, 1]
(Eq. 5), t = T*tau, with the boundary positions and velocities of Eq. 7 at both ends, so its
coefficients are functions of the segment duration T:

    a0 = q0,  a1 = T*v0,  a2 = 3*dq - T*(2*v0 + v1),  a3 = -2*dq + T*(v0 + v1).

The critical function g_i(tau) = |qdd_i(tau)| / qdd_i,max - 1 (Eq. 8) and its velocity
counterpart |qd_i(tau)| / qd_i,max - 1 touch zero at the critical T: qdd is linear in tau
(its extremes are the segment ends) and qd quadratic (one interior extremum), so max g(T)
is evaluated in closed form and the critical T is the one-dimensional root where it first
reaches zero. The intermediate waypoint velocities come from the classical heuristic (the
mean of the neighbouring segment slopes, zero where the slope changes sign), iterated with
the durations to a fixed point. Limits are static: where the spec derates acceleration with
speed (Eq. 9), this planner uses the derated value at the largest joint speed the velocity
limits allow. This is the "unoptimized" baseline of the paper's figures: C1, with
acceleration jumps at the waypoints.

Torque is not part of Sec. 2.1; a finished plan whose torque exceeds the limits is slowed
uniformly to the torque critical scale (the same touching-zero principle) and checked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ctc.core.problem import PlanningProblem
from ctc.core.trajectory import JointTrajectory
from ctc.core.validate import Rule, check_fields
from ctc.errors import PlanningError
from ctc.planners.base import Planner, PlannerKind, PlanOutput, PlanStatus
from ctc.planners.certified_torque import certified_torque_scale
from ctc.planners.heuristics import SegmentLimits, heuristic_velocities, static_limits
from ctc.topp.critical import critical_time_scales
from ctc.topp.feasibility import check_trajectory
from ur5e.model import ModelCache, UR5eModel

SCAN_POINTS = 200
SCAN_SPAN = 1e3
REFINE_POINTS = 33
REFINE_ROUNDS = 8


@dataclass(frozen=True)
class TraditionalCtcConfig:
    """Fixed-point iterations between durations and waypoint velocities, and checks."""

    max_velocity_iterations: int = 20
    patience_iterations: int = 5
    duration_tolerance_s: float = 1e-9
    torque_check_rate_hz: float = 2000.0

    def __post_init__(self) -> None:
        check_fields(self, Rule.INTEGER_AT_LEAST, "max_velocity_iterations", minimum=1)


def cubic_coefficients(q0: np.ndarray, dq: np.ndarray, v0: np.ndarray, v1: np.ndarray,
                       T: np.ndarray) -> tuple[np.ndarray, ...]:
    """Eq. 5 coefficients a0..a3 in tau for durations T (K,) and joints (n,): each (K, n)."""
    T = np.asarray(T, dtype=float)[:, None]
    a0 = np.broadcast_to(q0, (T.shape[0], q0.size))
    a1 = T * v0
    a2 = 3.0 * dq - T * (2.0 * v0 + v1)
    a3 = -2.0 * dq + T * (v0 + v1)
    return a0, a1, a2, a3


def max_critical_function(q0: np.ndarray, dq: np.ndarray, v0: np.ndarray, v1: np.ndarray,
                          T: np.ndarray, limits: SegmentLimits) -> np.ndarray:
    """max over tau and joints of every critical function, for each duration in T (K,).

    Acceleration (Eq. 8) at the segment ends, velocity at the ends and its interior
    extremum, and the position range at the cubic's interior extrema (as a fraction of the
    range past the limit); a value <= 0 means the segment keeps every limit.
    """
    a0, a1, a2, a3 = cubic_coefficients(q0, dq, v0, v1, T)
    Tc = np.asarray(T, dtype=float)[:, None]
    acc0 = 2.0 * a2 / Tc**2
    acc1 = (2.0 * a2 + 6.0 * a3) / Tc**2
    g_acc = np.maximum(np.abs(acc0), np.abs(acc1)) / limits.acceleration_rad_s2 - 1.0

    with np.errstate(divide="ignore", invalid="ignore"):
        tau_v = np.where(a3 != 0.0, -a2 / (3.0 * a3), 0.0)
    tau_v = np.clip(np.nan_to_num(tau_v), 0.0, 1.0)
    vel_mid = (a1 + 2.0 * a2 * tau_v + 3.0 * a3 * tau_v**2) / Tc
    vel_end = np.maximum(np.abs(v0), np.abs(v1))
    g_vel = np.maximum(np.abs(vel_mid), vel_end) / limits.velocity_rad_s - 1.0

    g_pos = _position_excess(a0, a1, a2, a3, limits)
    return np.max(np.maximum(np.maximum(g_acc, g_vel), g_pos), axis=1)


def _position_excess(a0, a1, a2, a3, limits: SegmentLimits) -> np.ndarray:
    """How far (fraction of the range) the cubic leaves [q_min, q_max] at its extrema."""
    span = limits.position_max_rad - limits.position_min_rad
    # roots of a1 + 2 a2 tau + 3 a3 tau^2 in (0, 1)
    A, B, C = 3.0 * a3, 2.0 * a2, a1
    disc = B**2 - 4.0 * A * C
    excess = np.full(a0.shape, -1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.maximum(disc, 0.0))
        roots = [np.where(np.abs(A) > 1e-14, (-B + sq) / (2.0 * A), -C / B),
                 np.where(np.abs(A) > 1e-14, (-B - sq) / (2.0 * A), -C / B)]
    for tau in roots:
        valid = (disc >= 0.0) & np.isfinite(tau) & (tau > 0.0) & (tau < 1.0)
        tau = np.where(valid, tau, 0.0)
        q = a0 + a1 * tau + a2 * tau**2 + a3 * tau**3
        past = np.maximum(limits.position_min_rad - q, q - limits.position_max_rad) / span
        excess = np.maximum(excess, np.where(valid, past, -1.0))
    return excess


def critical_duration(q0: np.ndarray, dq: np.ndarray, v0: np.ndarray, v1: np.ndarray,
                      limits: SegmentLimits) -> float:
    """The smallest T at which every critical function of the segment first reaches zero.

    Scans T geometrically up from the average-speed bound max|dq|/v_max, then bisects the
    first infeasible-to-feasible crossing. Raises PlanningError when no T keeps the limits.
    """
    t_lo = max(float(np.max(np.abs(dq) / limits.velocity_rad_s)), 1e-6)
    grid = t_lo * np.geomspace(1.0, SCAN_SPAN, SCAN_POINTS)
    g = max_critical_function(q0, dq, v0, v1, grid, limits)
    feasible = np.flatnonzero(g <= 0.0)
    if feasible.size == 0:
        raise PlanningError(
            f"no segment duration in [{grid[0]:.4g}, {grid[-1]:.4g}] s keeps the limits from "
            f"{np.round(q0, 4).tolist()} to {np.round(q0 + dq, 4).tolist()} with boundary "
            f"velocities {np.round(v0, 4).tolist()} -> {np.round(v1, 4).tolist()} "
            f"(min critical function {g.min():.4g})",
            planner=PlannerKind.TRADITIONAL.value, status=PlanStatus.INFEASIBLE,
            details={"min_critical_function": float(g.min())})
    first = int(feasible[0])
    if first == 0:
        return float(grid[0])
    lo, hi = float(grid[first - 1]), float(grid[first])
    # Refine the crossing on ever finer sub-grids (vectorised instead of scalar bisection).
    for _ in range(REFINE_ROUNDS):
        sub = np.linspace(lo, hi, REFINE_POINTS)
        ok = np.flatnonzero(max_critical_function(q0, dq, v0, v1, sub, limits) <= 0.0)
        k = int(ok[0]) if ok.size else REFINE_POINTS - 1
        lo, hi = float(sub[max(k - 1, 0)]), float(sub[k])
        if hi - lo <= 1e-12 * hi:
            break
    return hi


def plan_durations(q: np.ndarray, v_start: np.ndarray, v_end: np.ndarray,
                   limits: SegmentLimits, config: TraditionalCtcConfig,
                   ) -> tuple[np.ndarray, np.ndarray, dict]:
    """Fixed point of (durations -> heuristic velocities -> critical durations).

    Every iterate is feasible (each T is critical for its velocities); the shortest total
    is kept. The first iterate stops at every waypoint; when the heuristic's velocities
    make some segment infeasible (its cubic leaves the position range for every T), the
    iteration ends there with the best feasible iterate, and the figures say so. Returns
    durations (N-1,), velocities (N, n) and figures of the iteration.
    """
    zero = np.zeros_like(q)
    velocities = np.vstack([v_start, zero[1:-1], v_end])
    best: tuple[float, np.ndarray, np.ndarray] | None = None
    history = []
    previous = None
    stopped = None
    for iteration in range(config.max_velocity_iterations):
        try:
            durations = np.array([
                critical_duration(q[k], q[k + 1] - q[k], velocities[k], velocities[k + 1],
                                  limits)
                for k in range(q.shape[0] - 1)])
        except PlanningError as exc:
            if best is None:
                raise
            stopped = f"iteration {iteration + 1}: {exc}"
            break
        total = float(durations.sum())
        history.append(total)
        if best is None or total < best[0]:
            best = (total, durations, velocities)
        elif len(history) - 1 - history.index(best[0]) >= config.patience_iterations:
            break  # the heuristic oscillates; no better iterate for a while
        if previous is not None and np.max(np.abs(durations - previous)) \
                <= config.duration_tolerance_s:
            break
        previous = durations
        velocities = heuristic_velocities(q, durations, v_start, v_end)
    assert best is not None  # the loop runs at least once
    return best[1], best[2], {"iterations": iteration + 1, "duration_history_s": history,
                              "heuristic_stopped": stopped}


class TraditionalCtcPlanner(Planner):
    """The traditional CTC (Sec. 2.1 of the paper): cubic segments at their critical durations."""

    kind = PlannerKind.TRADITIONAL

    def __init__(self, config: TraditionalCtcConfig | None = None) -> None:
        self.config = config or TraditionalCtcConfig()
        self._models = ModelCache()

    def _solve(self, problem: PlanningProblem) -> PlanOutput:
        q, merged = problem.distinct_waypoints()
        notes = [f"merged duplicate waypoint rows {list(merged)}"] if merged else []
        if not (np.allclose(problem.start_acceleration_rad_s2, 0.0)
                and np.allclose(problem.end_acceleration_rad_s2, 0.0)):
            notes.append("cubic segments cannot set boundary accelerations; they are ignored")
        limits = static_limits(problem.spec)
        durations, velocities, figures = plan_durations(
            q, problem.start_velocity_rad_s, problem.end_velocity_rad_s, limits, self.config)
        times = np.concatenate([[0.0], np.cumsum(durations)])
        trajectory = JointTrajectory.from_cubic_hermite(times, q, velocities,
                                                        problem.spec.joint_names)
        trajectory, torque_scale, torque_after = self._slow_for_torque(trajectory, problem)
        report = check_trajectory(trajectory, problem.spec)  # kinematic limits, exactly
        if not report.ok or (torque_after is not None and torque_after > 1.0 + 1e-9):
            worst = report.worst()
            name, ratio = (worst.name, worst.ratio) if not report.ok else ("torque", torque_after)
            raise PlanningError(
                f"the planned trajectory breaks the {name} limit (ratio {ratio:.6f})",
                planner=self.name, status=PlanStatus.LIMITS_VIOLATED,
                details={"worst_limit": name, "ratio": ratio})
        utilisation = {r.name: r.ratio for r in report.ratios}
        if torque_after is not None:
            utilisation["torque_critical_scale"] = torque_after
        details = {
            "segment_durations_s": durations.tolist(),
            "waypoint_velocities_rad_s": velocities.tolist(),
            "static_acceleration_rad_s2": limits.acceleration_rad_s2.tolist(),
            "torque_time_scale": torque_scale,
            "utilisation": utilisation,
            **figures,
        }
        return PlanOutput(trajectory, details, tuple(notes))

    def _model(self, problem: PlanningProblem) -> UR5eModel | None:
        """The arm with the spec's payload, built once per payload (None without torque)."""
        if problem.spec.torque_max_Nm is None:
            return None
        return self._models.get(problem.spec.payload_kg)

    def _slow_for_torque(self, trajectory: JointTrajectory, problem: PlanningProblem,
                         ) -> tuple[JointTrajectory, float, float | None]:
        """Slow uniformly to the torque critical scale when the kinematic plan exceeds it, or
        further until the torque is certified at every instant
        (:func:`ctc.planners.certified_torque.certified_torque_scale`).

        Returns the trajectory, the slow-down applied and the sampled torque critical scale
        after it (a uniform time scale divides the critical scale exactly; None without
        torque).
        """
        model, limits = self._model(problem), problem.spec.torque_max_Nm
        if model is None or limits is None:
            return trajectory, 1.0, None
        scale = critical_time_scales(trajectory, problem.spec, model,
                                     self.config.torque_check_rate_hz)["torque"]
        if not np.isfinite(scale):
            raise PlanningError("gravity alone exceeds a torque limit on the path",
                                planner=self.name, status=PlanStatus.INFEASIBLE)
        # the sampled scale may miss a spike between samples: certify every instant
        proposed = max(1.0, scale * (1.0 + 1e-9))
        applied = certified_torque_scale(trajectory, model, limits, proposed,
                                         self.name).scale
        if applied == 1.0:
            return trajectory, 1.0, scale
        return trajectory.time_scaled(applied), applied, scale / applied

