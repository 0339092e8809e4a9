"""Velocity-derated acceleration, the seed's Eq. 9: ``|qdd_i| <= a_i,0 - k_i * ||qd||``.

Equivalently the demand ``g_i(t) = |qdd_i(t)| + k_i ||qd(t)||`` stays within the rated
``a_i,0``. On a polynomial segment g_i is continuous and smooth except where qdd_i or qd
vanish (where it has kinks that are minima, never maxima). Where it is smooth,
``g_i' = 0`` means ``sign(qdd_i) jerk_i = -k_i (d/dt ||qd||^2) / (2 ||qd||)``; squared, a
polynomial condition ``R_i = 4 jerk_i^2 ||qd||^2 - k_i^2 (d/dt ||qd||^2)^2 = 0``. The real
roots of R_i (a superset: squaring adds the other sign's branch) with the roots of qdd_i
and the segment ends hold every maximum of g_i. Computed roots of R_i can be inaccurate
where it has a multiple root (qdd_i and the speed stationary together), so the worst point
found is then certified (:mod:`verification.checks.derated_certificate`): a second-order
bound over sub-intervals proves every instant within a_i,0 or finds the violation.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ctc.core.trajectory import JointTrajectory
from verification.checks.base import (
    Check,
    CheckContext,
    CheckMethod,
    CheckResult,
    relative_margin,
)
from verification.checks.derated_certificate import DemandRecord, certify_demand
from verification.checks.extrema import (
    as_rows,
    derivative_rows,
    horner,
    multiply_rows,
    root_candidates,
    scaled_coefficients,
    segment_peak_abs,
    subtract_rows,
)
from verification.checks.sampled import sampled_method
from verification.inputs.derivatives import SampledKinematics

UNIT = "rad/s^2"
# where the demand is evaluated first, for a lower bound on its maximum
PROBE_POINTS = np.linspace(0.0, 1.0, 9)
# how close the certified bound must come to the worst demand found, relative to a_i,0,
# once a violation is found; and the subdivision work allowed before an error
DEMAND_GAP_REL = 1e-6
MAX_INTERVALS_PER_SEGMENT = 2000
MIN_INTERVALS = 200_000


class DeratedAccelerationCheck(Check):
    """Each joint's |qdd| within the Eq. 9 limit ``a_i,0 - k_i ||qd||`` at every instant.

    ``worst_value`` is qdd_i at the instant of least slack and ``limit`` the derated limit
    there; ``margin`` is that slack over the rated ``a_i,0`` (so ``1 - margin`` is the
    demand ``(|qdd_i| + k_i ||qd||) / a_i,0``).
    """

    name = "acceleration_derated"

    def skip_reason(self, context: CheckContext) -> str | None:
        if not context.spec.has_derating:
            return "spec sets no velocity_derating (Eq. 9 limit equals the rated one)"
        return None

    def check_exact(self, trajectory: JointTrajectory,
                    context: CheckContext) -> list[CheckResult]:
        spec = context.spec
        k = spec.velocity_derating_per_s
        times, acc, speed = exact_worst_points(trajectory, k)
        record = DemandRecord(np.abs(acc) + k * speed, times, acc, speed)
        a0 = spec.acceleration_max_rad_s2
        allowed = np.array([lim + spec.tolerance.slack(spec.tolerance.acceleration_rad_s2, lim)
                            for lim in a0])
        budget = max(MIN_INTERVALS, MAX_INTERVALS_PER_SEGMENT * trajectory.num_segments)
        used = certify_demand(trajectory, k, allowed, DEMAND_GAP_REL * a0, record, budget)
        return _results(context, record.acceleration, record.speed, record.time_s,
                        CheckMethod.CERTIFIED, {"intervals": used})

    def check_sampled(self, samples: SampledKinematics,
                      context: CheckContext) -> list[CheckResult]:
        k = context.spec.velocity_derating_per_s
        speed = np.linalg.norm(samples.velocity_rad_s, axis=1)
        demand = np.abs(samples.acceleration_rad_s2) + speed[:, None] * k[None, :]
        idx = np.argmax(demand, axis=0)
        joints = np.arange(demand.shape[1])
        method, details = sampled_method(samples, "velocity", "acceleration")
        return _results(context, samples.acceleration_rad_s2[idx, joints], speed[idx],
                        samples.time_s[idx], method, details)


def exact_worst_points(trajectory: JointTrajectory, k_per_s: np.ndarray,
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per joint the instant (n,) [s] of largest ``|qdd_i| + k_i ||qd||``, with qdd_i there
    (n,) [rad/s^2] and ``||qd||`` there (n,) [rad/s]."""
    breaks = trajectory.breaks_s
    h = np.diff(breaks)
    M, n = trajectory.num_segments, trajectory.num_joints
    vel = scaled_coefficients(trajectory.derivative_coefficients(1), breaks)  # (M, Kv+1, n)
    acc_rows = as_rows(scaled_coefficients(trajectory.derivative_coefficients(2), breaks))
    jerk_rows = as_rows(scaled_coefficients(trajectory.derivative_coefficients(3), breaks))
    speed_sq = np.zeros((M, 2 * vel.shape[1] - 1))
    for j in range(n):
        speed_sq += multiply_rows(vel[:, :, j], vel[:, :, j])
    speed_sq_du = derivative_rows(speed_sq)
    # rows are segment-major (m * n + i), as as_rows lays them out
    speed_sq_rows = np.repeat(speed_sq, n, axis=0)
    speed_sq_du_rows = np.repeat(speed_sq_du, n, axis=0)
    k_rows = np.tile(np.asarray(k_per_s, dtype=float), M)
    # d/dt = (1/h) d/du: the condition in u uses (k / h)^2 on the squared speed slope
    kh = (k_rows / np.repeat(h, n))[:, None]
    stationary = subtract_rows(
        4.0 * multiply_rows(multiply_rows(jerk_rows, jerk_rows), speed_sq_rows),
        multiply_rows(kh * speed_sq_du_rows, kh * speed_sq_du_rows))
    keep = _segments_that_may_hold_the_maximum(trajectory, k_rows, acc_rows, speed_sq_rows)
    width = 2 + (stationary.shape[1] - 1) + (acc_rows.shape[1] - 1)
    u = np.zeros((M * n, width))
    u[:, 1] = 1.0
    u[keep, 2:] = np.hstack([root_candidates(stationary[keep]),
                             root_candidates(acc_rows[keep])])[:, :width - 2]
    acc_at = horner(acc_rows, u)
    speed_at = np.sqrt(np.maximum(horner(speed_sq_rows, u), 0.0))
    demand = np.abs(acc_at) + k_rows[:, None] * speed_at
    C = u.shape[1]

    def flat(x: np.ndarray) -> np.ndarray:  # (M*n, C) rows to (n, M*C) per joint
        return np.transpose(x.reshape(M, n, C), (1, 0, 2)).reshape(n, M * C)

    pick = np.argmax(flat(demand), axis=1)
    joints = np.arange(n)
    t = flat(breaks[:-1, None, None] + u.reshape(M, n, C) * h[:, None, None])
    return t[joints, pick], flat(acc_at)[joints, pick], flat(speed_at)[joints, pick]


def _segments_that_may_hold_the_maximum(trajectory: JointTrajectory, k_rows: np.ndarray,
                                        acc_rows: np.ndarray, speed_sq_rows: np.ndarray,
                                        ) -> np.ndarray:
    """Rows (segment, joint) whose bound on the demand reaches the best end-point demand.

    On a segment the demand is at most max|qdd_i| + k_i sqrt(sum_j max|qd_j|^2) (exact
    per-joint maxima); a segment whose bound is below the demand already attained at some
    probe point cannot hold the maximum, so its roots need not be found.
    """
    breaks = trajectory.breaks_s
    M, n = trajectory.num_segments, trajectory.num_joints
    peak_acc = segment_peak_abs(trajectory.derivative_coefficients(2), breaks).reshape(-1)
    peak_vel = segment_peak_abs(trajectory.derivative_coefficients(1), breaks)
    speed_bound = np.repeat(np.sqrt(np.sum(peak_vel**2, axis=1)), n)
    upper = peak_acc + k_rows * speed_bound
    probes = np.broadcast_to(PROBE_POINTS, (M * n, PROBE_POINTS.size))
    attained = (np.abs(horner(acc_rows, probes))
                + k_rows[:, None] * np.sqrt(np.maximum(horner(speed_sq_rows, probes), 0.0)))
    best = attained.max(axis=1).reshape(M, n).max(axis=0)  # (n,) per joint
    return np.flatnonzero(upper >= np.tile(best, M) * (1.0 - 1e-12) - 1e-12)


def _results(context: CheckContext, acc: np.ndarray, speed: np.ndarray, times: np.ndarray,
             method: CheckMethod, details: Mapping[str, object]) -> list[CheckResult]:
    spec = context.spec
    a0, k = spec.acceleration_max_rad_s2, spec.velocity_derating_per_s
    out = []
    for i, name in enumerate(context.joint_names):
        # the relative slack is of the rated a_i,0, the basis of this check's margin
        tol = spec.tolerance.slack(spec.tolerance.acceleration_rad_s2, a0[i])
        derated = float(a0[i] - k[i] * speed[i])
        demand = abs(float(acc[i])) + float(k[i] * speed[i])
        out.append(CheckResult(
            check="acceleration_derated", joint=i, joint_name=name,
            passed=abs(float(acc[i])) <= derated + tol,
            worst_value=float(acc[i]), limit=derated,
            margin=relative_margin(demand, float(a0[i])), time_s=float(times[i]),
            method=method, unit=UNIT,
            details={**details, "rated_limit_rad_s2": float(a0[i]),
                     "derating_per_s": float(k[i]), "speed_norm_rad_s": float(speed[i]),
                     "demand_rad_s2": demand,
                     "margin_basis": "(a_i0 - |qdd_i| - k_i ||qd||) / a_i0"}))
    return out
