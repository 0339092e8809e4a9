"""Straight joint-space lines: the reference along the chord, and its jerk-limited optimum.

When the waypoints lie in order on the segment from the first to the last, the straight
line through them is a path (the reference with every waypoint velocity along the chord is
straight: positions, velocities and the central-difference accelerations are all multiples
of the chord, so each quintic stays on it). Along a straight line in arc length sigma,
q = q0 + sigma u with constant unit u, the joint velocity, acceleration and jerk are u_i
times sigma's, and ||qd|| = sigma_dot; the time-optimal jerk-limited rest-to-rest law is
then the closed-form profile of :mod:`ctc.topp.jerk_profile` with the per-joint limits
divided by |u_i| (the exact analogue of ruckig's phase-synchronised optimum).

The derated limit of Eq. 9, a_i,0 - k_i ||qd||, falls with speed; the profile takes the
acceleration limit at its own peak speed v, A(v) = min_i (a_i,0 - k_i v) / |u_i|, the
largest A with A <= A(v(A)) (found by bisection, v(A) rises with A), which keeps Eq. 9 at
every instant. Torque is not part of the profile: the finished piece is measured and
time-scaled to its critical scale like every other piece.
"""

from __future__ import annotations

import numpy as np

from ctc.core.spec import ConstraintSpec
from ctc.planners.improved.grid_retiming import Prepared
from ctc.topp.jerk_profile import LineLimits, peak_speed, rest_to_rest_law
from ctc.topp.smoothing import PolynomialTimeLaw

# Table 1's 4-decimal waypoints lie up to 3.3e-5 rad off their line; 1e-4 rad accepts them.
COLLINEAR_TOLERANCE_RAD = 1e-4
# Largest deviation of the unit tangent from the chord for the profile to be used; what
# the small remaining curvature adds is caught by the piece's critical scales.
STRAIGHT_TANGENT_TOLERANCE = 1e-2


def chord_fractions(waypoints_rad: np.ndarray) -> np.ndarray | None:
    """Where (N,) the waypoints (N, n) lie along the chord first -> last, in [0, 1], when
    every interior one is within COLLINEAR_TOLERANCE_RAD of it and they come in strict
    order; None otherwise."""
    q = np.asarray(waypoints_rad, dtype=float)
    chord = q[-1] - q[0]
    length_sq = float(chord @ chord)
    if length_sq == 0.0:
        return None
    fractions = (q - q[0]) @ chord / length_sq
    fractions[0], fractions[-1] = 0.0, 1.0
    off = q - q[0] - fractions[:, None] * chord[None, :]
    if np.max(np.abs(off)) > COLLINEAR_TOLERANCE_RAD or np.any(np.diff(fractions) <= 0.0):
        return None
    return fractions


def straight_reference(waypoints_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Durations (M,) [s] and interior velocities (M-1, n) [rad/s] of the straight reference
    (unit speed along the chord) through collinear waypoints; None when they are not."""
    fractions = chord_fractions(waypoints_rad)
    if fractions is None:
        return None
    q = np.asarray(waypoints_rad, dtype=float)
    chord = q[-1] - q[0]
    length = float(np.linalg.norm(chord))
    durations = np.diff(fractions) * length
    interior = np.tile(chord / length, (q.shape[0] - 2, 1))
    return durations, interior


def straight_direction(prepared: Prepared) -> np.ndarray | None:
    """The unit direction (n,) of a path that is straight on its grid, else None."""
    _, tangent, _ = prepared.arc.geometry(prepared.rows.s)
    chord = np.mean(tangent, axis=0)
    norm = float(np.linalg.norm(chord))
    if norm == 0.0:
        return None
    u = chord / norm
    if float(np.max(np.linalg.norm(tangent - u[None, :], axis=1))) > STRAIGHT_TANGENT_TOLERANCE:
        return None
    return np.max(np.abs(tangent), axis=0)  # conservative per-joint share of the speed


def line_limits(share: np.ndarray, spec: ConstraintSpec, distance: float,
                jerk_max_rad_s3: np.ndarray) -> LineLimits | None:
    """Speed, acceleration and jerk limits along a straight line whose joints move by
    ``share`` (n,) [rad per rad of arc length], with Eq. 9 taken at the profile's peak;
    None when the derated limit leaves no acceleration."""
    moving = share > 1e-12

    def along(limit: np.ndarray) -> float:
        return float(np.min(limit[moving] / share[moving]))

    speed, jerk = along(spec.velocity_max_rad_s), along(jerk_max_rad_s3)
    a0, k = spec.acceleration_max_rad_s2, spec.velocity_derating_per_s

    def derated(v: float) -> float:
        return along(a0 - k * v)

    if not spec.has_derating:
        return LineLimits(speed, along(a0), jerk)
    # Largest A with A <= derated(peak speed under A): bisection (the peak rises with A).
    lo, hi = 0.0, along(a0)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if mid > 0.0 and mid <= derated(peak_speed(distance, LineLimits(speed, mid, jerk))):
            lo = mid
        else:
            hi = mid
    return LineLimits(speed, lo, jerk) if lo > 0.0 else None


def straight_jerk_law(prepared: Prepared, spec: ConstraintSpec,
                      jerk_max_rad_s3: np.ndarray) -> PolynomialTimeLaw | None:
    """The time-optimal jerk-limited rest-to-rest law in arc length along a straight
    path, or None when the path is not straight or a derated limit leaves no acceleration."""
    share = straight_direction(prepared)
    if share is None:
        return None
    distance = prepared.arc.total
    limits = line_limits(share, spec, distance, jerk_max_rad_s3)
    if limits is None:
        return None
    return rest_to_rest_law(distance, limits)


def joint_jerk_bound_s(waypoints_rad: np.ndarray, spec: ConstraintSpec,
                       jerk_max_rad_s3: np.ndarray) -> float:
    """A lower bound [s] on any rest-to-rest motion from the first waypoint to the last:
    the slowest joint's own jerk-limited optimum over its net displacement (its rated
    speed, acceleration and jerk limits; each joint must cover at least that)."""
    q = np.asarray(waypoints_rad, dtype=float)
    distance = np.abs(q[-1] - q[0])
    times = [rest_to_rest_law(float(d), LineLimits(float(v), float(a), float(j))).duration_s
             for d, v, a, j in zip(distance, spec.velocity_max_rad_s,
                                   spec.acceleration_max_rad_s2, jerk_max_rad_s3) if d > 0.0]
    return max(times, default=0.0)
