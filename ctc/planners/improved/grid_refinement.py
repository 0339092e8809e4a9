"""Local grid refinement: where the composed law overshoots, add grid points there.

The time-optimal law keeps the limits at its grid points only (Eq. 14 is imposed row by
row). Between two points the path's q'(sigma) and q''(sigma) keep changing while the
law's sigma_ddot stays constant, so where the limit's coefficients change fast across a
coarse interval (a switch of the bang-bang law next to a bend, a speed dip at a waypoint)
the composed motion can overshoot the limit by far more than the smoothing does. Playing
the whole piece slower by that overshoot costs it everywhere; tightening the rows there
(:mod:`ctc.planners.improved.local_repair`) slows the stretch by the overshoot. Refining
the grid on the stretch instead lets the retiming see the limit where it binds, and the
law converges to the time-optimal one along the path (the discretisation error falls
with the interval, while the limits everywhere else are untouched).
"""

from __future__ import annotations

import numpy as np

from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.planners.improved.local_repair import segment_slowdowns
from ctc.planners.improved.retimed import Retimed

# Each interval an overshooting stretch covers is split into pieces enough to bring the
# stretch's overshoot (first order in the interval: the law's sigma_ddot is constant on
# it) down to about ``refine_to`` (the smoothing's own overshoot is a few 1e-4), at most
# this many pieces.
MAX_SPLIT = 16
# No refinement that would take the grid past this many times its points.
MAX_GROWTH = 4.0


def refined_grid(trajectory: JointTrajectory, retimed: Retimed, spec: ConstraintSpec,
                 slowdowns: tuple[np.ndarray, np.ndarray] | None = None,
                 refine_to: float = 5e-3) -> np.ndarray | None:
    """The retimed piece's grid (K,) with every interval that an overshooting stretch of
    ``trajectory`` (its composition, not time scaled) covers in arc length, widened by one
    averaging window on both sides (the filter's reach), split evenly into
    ceil(overshoot / ``refine_to``) pieces (at most :data:`MAX_SPLIT`); None when
    nothing overshoots by more than ``refine_to`` or the grid would grow past
    :data:`MAX_GROWTH` times its points. ``slowdowns`` are the trajectory's
    :func:`segment_slowdowns` when already known."""
    velocity, acceleration = slowdowns or segment_slowdowns(trajectory, spec)
    slowdown = np.maximum(velocity, acceleration)
    bad = np.flatnonzero(slowdown > 1.0 + refine_to)
    if bad.size == 0:
        return None
    s = retimed.rows.s
    t = trajectory.breaks_s
    lo = retimed.law.evaluate(t[bad] - retimed.window_s)
    hi = retimed.law.evaluate(t[bad + 1] + retimed.window_s)
    pieces = np.ones(s.size - 1, dtype=int)
    for a, b, f in zip(lo, hi, slowdown[bad]):
        covered = (s[1:] >= a) & (s[:-1] <= b)
        split = min(MAX_SPLIT, int(np.ceil((f - 1.0) / refine_to)))
        pieces[covered] = np.maximum(pieces[covered], split)
    added = int(np.sum(pieces - 1))
    if added == 0 or s.size + added > MAX_GROWTH * s.size:
        return None
    return np.union1d(s, _interior_points(s, pieces))


def _interior_points(s: np.ndarray, pieces: np.ndarray) -> np.ndarray:
    """The points splitting each interval [s_k, s_k+1] into ``pieces[k]`` equal parts."""
    k = np.repeat(np.arange(pieces.size), pieces - 1)
    # the j-th inner point (1 .. pieces-1) of each split interval
    j = np.arange(k.size) - np.repeat(np.cumsum(pieces - 1) - (pieces - 1), pieces - 1) + 1
    return s[k] + (s[k + 1] - s[k]) * j / pieces[k]
