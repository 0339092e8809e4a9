"""Local tightening: where the smoothed law overshoots, tighten the limits there only.

Averaging the time-optimal law over a window keeps the velocity and acceleration limits
on a straight line, but on a curved path it can overshoot them where the path bends at
speed (:mod:`ctc.topp.smoothing`). Slowing the whole piece by the worst overshoot (its
critical scale) fixes that everywhere at the cost of everywhere. Instead, the rows of the
retiming problem (Eq. 14) are tightened by the overshoot on the stretch of arc length
that the overshooting stretch of time covers, widened by one window on both sides (the
filter's reach), and the piece is retimed: the rest of the path keeps its full limits.

For a segment whose worst joint needs the slow-down lam (velocity by lam, the Eq. 9
acceleration by lam^2), the velocity rows (b_max) there are divided by lam^2 and the
acceleration rows (a_i,0 and k_i ||q'|| alike) by lam^2, with a small margin.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.planners.improved.retimed import Retimed
from ctc.topp.critical import derated_acceleration_scale
from ctc.topp.feasibility import segment_abs_max
from ctc.topp.retiming import PathRows

MARGIN = 1e-3


def segment_slowdowns(trajectory: JointTrajectory, spec: ConstraintSpec
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Per trajectory segment (M,), the velocity and the acceleration slow-down (>= 1 means
    the segment breaks that limit by that time factor; Eq. 9 with the segment's speed)."""
    vmax, _ = segment_abs_max(trajectory, 1)
    amax, _ = segment_abs_max(trajectory, 2)
    speed = np.linalg.norm(vmax, axis=1)[:, None]
    velocity = np.max(vmax / spec.velocity_max_rad_s, axis=1)
    acceleration = np.max(derated_acceleration_scale(
        speed if spec.has_derating else np.zeros_like(speed), amax,
        spec.acceleration_max_rad_s2, spec.velocity_derating_per_s), axis=1)
    return velocity, acceleration


def _grid_factors(trajectory: JointTrajectory, retimed: Retimed, slowdown: np.ndarray
                  ) -> np.ndarray:
    """Per grid point (N+1,), the largest slow-down of the segments whose time stretch,
    widened by one window, covers it in arc length (1 elsewhere)."""
    s = retimed.rows.s
    out = np.ones(s.size)
    bad = np.flatnonzero(slowdown > 1.0)
    if bad.size == 0:
        return out
    t = trajectory.breaks_s
    w = retimed.window_s
    lo = retimed.law.evaluate(t[bad] - w)
    hi = retimed.law.evaluate(t[bad + 1] + w)
    for a, b, f in zip(lo, hi, slowdown[bad]):
        inside = (s >= a) & (s <= b)
        out[inside] = np.maximum(out[inside], f)
    return out


def locally_tightened(trajectory: JointTrajectory, retimed: Retimed,
                      spec: ConstraintSpec,
                      slowdowns: tuple[np.ndarray, np.ndarray] | None = None
                      ) -> PathRows | None:
    """The retimed piece's rows tightened where ``trajectory`` (its composition, not time
    scaled) overshoots velocity or acceleration; None when nothing overshoots.
    ``slowdowns`` are the trajectory's :func:`segment_slowdowns` when already known."""
    velocity, acceleration = slowdowns or segment_slowdowns(trajectory, spec)
    if max(float(np.max(velocity)), float(np.max(acceleration))) <= 1.0:
        return None
    n = spec.num_joints
    rows = retimed.rows
    v_factor = _grid_factors(trajectory, retimed, velocity) ** 2 * (1.0 + MARGIN)
    a_factor = _grid_factors(trajectory, retimed, acceleration) ** 2 * (1.0 + MARGIN)
    v_factor[v_factor <= 1.0 + MARGIN] = 1.0
    a_factor[a_factor <= 1.0 + MARGIN] = 1.0
    lo, hi, kappa = rows.lo.copy(), rows.hi.copy(), rows.kappa.copy()
    for array in (lo, hi, kappa):
        array[:, :n] = array[:, :n] / a_factor[:, None]
    return replace(rows, lo=lo, hi=hi, kappa=kappa, b_max=rows.b_max / v_factor)
