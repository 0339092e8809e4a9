"""The cubic-spline paths a toppra user would plan on, as candidates of the improved CTC.

Four C2 cubic splines through the waypoints: not-a-knot (toppra's ``SplineInterpolator``)
and clamped (zero path derivative at both ends, what a rest-to-rest user picks), each with
uniform and with chord-length knots. A clamped spline's tangent vanishes at its ends, and
there its curvature in arc length grows without bound (q - q0 = c2 s^2 + c3 s^3 has
sigma ~ |c2| s^2), so an arc-length retiming cannot start on it. The candidate keeps the
spline on every inner segment exactly and, on an end segment whose tangent vanishes, the
quintic through the same end points and inner-knot derivatives whose end tangent points
along the direction of travel (the spline's q'' there, then its q''', then the chord), as
the reference's ends do (:func:`ctc.planners.improved.reference.reference_path`).

Each spline is also a seed of the swarm: its knot spacing as segment durations and its
slopes at the inner knots as waypoint velocities, both timed over the heuristic's total.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ctc.core import polynomial
from ctc.core.path import (
    JointPath,
    SplineBoundary,
    SplineKnots,
    knot_positions,
    path_range_excess,
    spline_path,
)
from ctc.core.spec import ConstraintSpec

TANGENT_EPS = 1e-12


@dataclass(frozen=True, eq=False)
class SplineCandidate:
    """One spline candidate: its label, the exact spline, and the path the CTC retimes."""

    label: str
    spline: JointPath
    path: JointPath


def spline_candidates(waypoints_rad: np.ndarray, spec: ConstraintSpec
                      ) -> tuple[SplineCandidate, ...]:
    """The four splines through distinct waypoints (N, n), N >= 3, with regular ends.

    Two waypoints make every spline the straight segment, which the reference covers.
    """
    q = np.asarray(waypoints_rad, dtype=float)
    if q.shape[0] < 3:
        return ()
    out = []
    for boundary in (SplineBoundary.CLAMPED, SplineBoundary.NOT_A_KNOT):
        for spacing in SplineKnots:
            spline = spline_path(q, boundary, knot_positions(q, spacing))
            out.append(SplineCandidate(f"{boundary.value} spline, {spacing.value} knots",
                                       spline, _inside_regular_ended(spline, spec)))
    return tuple(out)


def _inside_regular_ended(spline: JointPath, spec: ConstraintSpec) -> JointPath:
    """The regular-ended spline, its end tangents shortened (down to 1/8) while the end
    segments would leave a position range the spline itself keeps."""
    path = regular_ended(spline)
    if path is spline or path_range_excess(spline, spec) > spec.tolerance.position_rad:
        return path
    for scale in (0.5, 0.25, 0.125):
        if path_range_excess(path, spec) <= spec.tolerance.position_rad:
            break
        path = regular_ended(spline, scale)
    return path


def regular_ended(spline: JointPath, tangent_scale: float = 1.0) -> JointPath:
    """The spline with each end segment whose tangent vanishes replaced by the quintic
    with a regular end tangent (along the direction of travel, at ``tangent_scale`` times
    the chord's speed: the smaller, the closer the end segment stays to the spline's)."""
    s = spline.breaks
    h = np.diff(s)
    d = [spline.evaluate(s, k) for k in range(4)]
    q, dq, ddq = d[0], d[1].copy(), d[2].copy()
    moving = np.linalg.norm(dq[[0, -1]], axis=1) > TANGENT_EPS
    if moving.all():
        return spline
    # Third derivatives on each end segment (the spline's q''' is constant on a segment).
    third = (spline.evaluate(s[:1] + 0.5 * h[0], 3)[0],
             spline.evaluate(s[-1:] - 0.5 * h[-1], 3)[0])
    for end, index, travel, chord, width in ((0, 0, 1.0, q[1] - q[0], h[0]),
                                             (1, -1, -1.0, q[-1] - q[-2], h[-1])):
        if moving[end]:
            continue
        tangent = tangent_scale * _travel_direction((travel * ddq[index], third[end]),
                                                    chord, width)
        ddq[index] = ddq[index] - tangent * float(ddq[index] @ tangent) / float(
            tangent @ tangent)
        dq[index] = tangent
    coefficients = spline.coefficients
    if coefficients.shape[1] < 6:
        coefficients = np.concatenate(
            [coefficients, np.zeros((coefficients.shape[0], 6 - coefficients.shape[1],
                                     coefficients.shape[2]))], axis=1)
    coefficients = coefficients.copy()
    for end, seg in ((0, 0), (1, h.size - 1)):
        if not moving[end]:
            coefficients[seg] = polynomial.quintic_hermite(
                h[seg:seg + 1], q[seg:seg + 1], dq[seg:seg + 1], ddq[seg:seg + 1],
                q[seg + 1:seg + 2], dq[seg + 1:seg + 2], ddq[seg + 1:seg + 2])[0]
    return JointPath(s, coefficients, spline.waypoint_s)


def _travel_direction(candidates: tuple[np.ndarray, ...], chord: np.ndarray,
                      width: float) -> np.ndarray:
    """The first nonzero candidate direction, at the chord's average speed |chord| / width."""
    for direction in (*candidates, chord):
        norm = float(np.linalg.norm(direction))
        if norm > TANGENT_EPS:
            return direction / norm * (float(np.linalg.norm(chord)) / width)
    return chord / width


def spline_seed(spline: JointPath, total_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Segment durations (M,) [s] and inner waypoint velocities (M-1, n) [rad/s] of the
    spline timed uniformly in its parameter over ``total_s``."""
    rate = (spline.s_end - spline.breaks[0]) / total_s  # path parameter per second
    durations = np.diff(spline.waypoint_s) / rate
    velocities = spline.evaluate(spline.waypoint_s[1:-1], 1) * rate
    return durations, velocities
