"""The critical scales of a finished piece: per limit, the slow-down that just touches it.

A scale of 1 means the limit is touched, above 1 that it is broken by that time factor
(velocity by f, acceleration and torque by f^2, jerk by f^3).
"""

from __future__ import annotations

import numpy as np

from ctc.core import polynomial
from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.planners.improved.config import ImprovedCtcConfig
from ctc.planners.improved.retimed import Retimed
from ctc.planners.improved.torque import torque_critical_scale
from ctc.topp.critical import derated_acceleration_scale
from ctc.topp.feasibility import coefficient_abs_max, segment_abs_max
from ur5e.model import UR5eModel


def critical_scales(trajectory: JointTrajectory, retimed: Retimed, spec: ConstraintSpec,
                    model: UR5eModel | None, config: ImprovedCtcConfig) -> dict[str, float]:
    """Critical scale of every limit of ``spec`` for this trajectory (1 = touching).

    Kinematic limits exactly; torque (with ``model``) as :func:`torque_critical_scale`.
    """
    scales = kinematic_scales(trajectory, spec)
    # Torque rows exist only when the rows were built with the model and torque limits.
    if spec.torque_max_Nm is not None and retimed.rows.torque_gravity is not None \
            and model is not None:
        scales["torque"] = torque_critical_scale(trajectory, retimed, spec, model,
                                                 config.torque_utilisation,
                                                 config.torque_dense_from)
    return scales


def kinematic_scales(trajectory: JointTrajectory, spec: ConstraintSpec) -> dict[str, float]:
    """Exact critical scales of velocity, (derated) acceleration and jerk.

    Each is the largest over the segments of a figure that depends on that segment alone;
    segments whose rigorous bound (:func:`ctc.core.polynomial.bernstein_hull`, wider than
    any value evaluated in floating point) stays below a value another segment attains at
    its start cannot hold the largest, so only the others are solved exactly
    (:func:`candidate_segments`). The result is the one over all segments.
    """
    h = np.diff(trajectory.breaks_s)
    c_v, c_a = trajectory.derivative_coefficients(1), trajectory.derivative_coefficients(2)
    k = spec.velocity_derating_per_s if spec.has_derating else np.zeros(spec.num_joints)

    def derated(v: np.ndarray, a: np.ndarray) -> np.ndarray:
        speed = np.linalg.norm(v, axis=1)[:, None]  # >= ||qd|| on each segment
        return derated_acceleration_scale(speed, a, spec.acceleration_max_rad_s2, k)

    v_hull, a_hull = _abs_hull(trajectory.breaks_s, c_v), _abs_hull(trajectory.breaks_s, c_a)
    v_start, a_start = np.abs(c_v[:, 0, :]), np.abs(c_a[:, 0, :])
    velocity = candidate_segments(v_hull / spec.velocity_max_rad_s,
                                  v_start / spec.velocity_max_rad_s)
    acceleration = candidate_segments(derated(v_hull, a_hull), derated(v_start, a_start))
    either = velocity | acceleration
    vmax, _ = coefficient_abs_max(c_v[either], h[either])
    amax, _ = coefficient_abs_max(c_a[acceleration], h[acceleration])
    scales = {
        "velocity": float(np.max(vmax[velocity[either]] / spec.velocity_max_rad_s)),
        "acceleration": float(np.max(derated(vmax[acceleration[either]], amax))),
    }
    if spec.jerk_max_rad_s3 is not None:
        jmax, _ = segment_abs_max(trajectory, 3)
        scales["jerk"] = float(np.cbrt(np.max(jmax / spec.jerk_max_rad_s3)))
    return scales


def _abs_hull(breaks: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(M, n) bound on |p| over each segment of the polynomials c (M, K+1, n)."""
    lo, hi = polynomial.bernstein_hull(breaks, c)
    return np.maximum(np.abs(lo), np.abs(hi))


def candidate_segments(upper: np.ndarray, attained: np.ndarray) -> np.ndarray:
    """(M,) mask of the segments that may hold the largest figure: those whose bound
    ``upper`` (M, n) reaches the largest value ``attained`` (M, n) anywhere (a value the
    exact figure of its segment is at least, e.g. its start)."""
    return np.max(upper, axis=1) >= np.max(attained)


def kinematic_scales_reference(trajectory: JointTrajectory, spec: ConstraintSpec,
                               ) -> dict[str, float]:
    """:func:`kinematic_scales` with every segment solved exactly (the plain form)."""
    vmax, _ = segment_abs_max(trajectory, 1)
    amax, _ = segment_abs_max(trajectory, 2)
    speed = np.linalg.norm(vmax, axis=1)[:, None]  # >= ||qd|| on each segment
    scales = {
        "velocity": float(np.max(vmax / spec.velocity_max_rad_s)),
        "acceleration": float(np.max(derated_acceleration_scale(
            speed if spec.has_derating else np.zeros_like(speed), amax,
            spec.acceleration_max_rad_s2, spec.velocity_derating_per_s))),
    }
    if spec.jerk_max_rad_s3 is not None:
        jmax, _ = segment_abs_max(trajectory, 3)
        scales["jerk"] = float(np.cbrt(np.max(jmax / spec.jerk_max_rad_s3)))
    return scales
