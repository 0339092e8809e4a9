"""A path retimed smoothly: the time-optimal law in arc length, averaged over a window.

The averaging window makes the joint accelerations continuous (:mod:`ctc.topp.smoothing`);
with a jerk limit it is the window (and dwell caps) of :mod:`ctc.planners.improved.jerk`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ctc.core.path import ArcLength, JointPath
from ctc.core.spec import ConstraintSpec
from ctc.errors import PlanningError
from ctc.planners.base import PlanStatus
from ctc.planners.improved.grid_retiming import GridRetimer, Prepared, SpeedCap
from ctc.planners.improved.jerk import jerk_window
from ctc.planners.improved.straight import straight_jerk_law
from ctc.topp.retiming import PathRows, TimeOptimalLaw
from ctc.topp.smoothing import (
    BoundaryMotion,
    PolynomialTimeLaw,
    box_filtered,
    time_law_from_grid,
)
from ur5e.model import UR5eModel


@dataclass(frozen=True)
class Retimed:
    """A smoothed time law in arc length, with its grid solution and constraint rows.

    ``time_scale`` records a uniform slow-down applied after the fact (the law itself is
    kept as retimed).
    """

    arc: ArcLength
    law: PolynomialTimeLaw
    rows: PathRows
    grid: TimeOptimalLaw
    window_s: float
    dwell_caps: int
    time_scale: float = 1.0
    exact_straight: bool = False  # the closed-form jerk-limited law of a straight line

    def time_scaled(self, factor: float) -> Retimed:
        return replace(self, time_scale=self.time_scale * factor)


# A jerk limit whose smoothing window, or whose motion, exceeds a day asks for what no cell
# runs (and grids beyond memory): it is refused with the figure it would need.
MAX_SMOOTHING_WINDOW_S = 86_400.0
MAX_PIECE_DURATION_S = 86_400.0


def _refuse_unbounded_window(retimer: GridRetimer, window_s: float,
                             spec: ConstraintSpec) -> None:
    if np.isfinite(window_s) and window_s <= MAX_SMOOTHING_WINDOW_S:
        return
    jerk = float(np.min(spec.jerk_max_rad_s3)) if spec.jerk_max_rad_s3 is not None else None
    raise PlanningError(
        f"the jerk limit {jerk:g} rad/s^3 needs a smoothing window of {window_s:.3g} s, "
        f"more than the {MAX_SMOOTHING_WINDOW_S:g} s the planner allows: raise jerk_max",
        planner=retimer.planner, status=PlanStatus.INFEASIBLE,
        details={"window_s": window_s, "max_window_s": MAX_SMOOTHING_WINDOW_S,
                 "jerk_max_rad_s3": jerk})


def _refuse_unbounded_duration(retimer: GridRetimer, duration_s: float,
                               spec: ConstraintSpec) -> None:
    if np.isfinite(duration_s) and duration_s <= MAX_PIECE_DURATION_S:
        return
    limits = "the limits" if spec.jerk_max_rad_s3 is None else \
        f"the jerk limit {float(np.min(spec.jerk_max_rad_s3)):g} rad/s^3"
    raise PlanningError(
        f"under {limits} the motion between two waypoints takes {duration_s:.3g} s, more "
        f"than the {MAX_PIECE_DURATION_S:g} s the planner allows",
        planner=retimer.planner, status=PlanStatus.INFEASIBLE,
        details={"duration_s": duration_s, "max_duration_s": MAX_PIECE_DURATION_S})


def retime_path(retimer: GridRetimer, path: JointPath, boundary: dict[str, float],
                spec: ConstraintSpec, model: UR5eModel | None,
                exact_straight: bool = True) -> Retimed:
    """Time-optimal law along ``path`` in arc length, made smooth (and jerk-limited).

    With a jerk limit, a straight path between rests gets the closed-form jerk-limited
    optimum (:mod:`ctc.planners.improved.straight`) instead of an averaging window
    (unless ``exact_straight`` is False).
    """
    if exact_straight and spec.jerk_max_rad_s3 is not None \
            and all(v == 0.0 for v in boundary.values()):
        straight = _straight_retimed(retimer, path, boundary, spec, model,
                                     spec.jerk_max_rad_s3)
        if straight is not None:
            return straight
    window = retimer.config.smoothing_window_s
    caps: tuple[SpeedCap, ...] = ()
    curvature_cap: tuple[np.ndarray, np.ndarray] | None = None
    if spec.jerk_max_rad_s3 is not None:
        jerk = jerk_window(retimer, path, boundary, spec, model, spec.jerk_max_rad_s3)
        window, caps, curvature_cap = jerk.window_s, jerk.caps, jerk.curvature_cap
        _refuse_unbounded_window(retimer, window, spec)
    prepared = retimer.prepare(path, boundary, spec, model, window)
    pointwise = None
    if curvature_cap is not None:
        pointwise = np.interp(prepared.rows.s, curvature_cap[0], curvature_cap[1])
    grid = retimer.solve(prepared, caps, pointwise)
    law = box_filtered(time_law_from_grid(grid), window, prepared.start.acceleration,
                       prepared.end.acceleration)
    _refuse_unbounded_duration(retimer, float(law.duration_s), spec)
    return Retimed(prepared.arc, law, prepared.rows, grid, window, len(caps))


def _straight_retimed(retimer: GridRetimer, path: JointPath, boundary: dict[str, float],
                      spec: ConstraintSpec, model: UR5eModel | None,
                      jerk_max_rad_s3: np.ndarray) -> Retimed | None:
    """The straight path's exact jerk-limited law under ``jerk_max_rad_s3`` (n,)
    [rad/s^3] (None when the path is not straight)."""
    prepared = retimer.prepare(path, boundary, spec, model, 0.0)
    law = straight_jerk_law(prepared, spec, jerk_max_rad_s3)
    if law is None:
        return None
    # The grid solution stays the record of the raw (jerk-free) optimum and tells the torque
    # scale where the torque runs close to its limit.
    return Retimed(prepared.arc, law, prepared.rows, retimer.solve(prepared), 0.0, 0,
                   exact_straight=True)


def retimed_on_rows(retimer: GridRetimer, retimed: Retimed, rows: PathRows) -> Retimed:
    """A piece between rests retimed again on its own grid with (tightened) ``rows``,
    smoothed with the same window (no jerk limit: no dwell or curvature caps)."""
    rest = BoundaryMotion()
    prepared = Prepared(retimed.arc, rest, rest, rows, 0.0, 0.0)
    grid = retimer.solve(prepared)
    law = box_filtered(time_law_from_grid(grid), retimed.window_s)
    return Retimed(retimed.arc, law, rows, grid, retimed.window_s, 0)


def retimed_on_grid(retimer: GridRetimer, retimed: Retimed, sigma: np.ndarray,
                    spec: ConstraintSpec, model: UR5eModel | None) -> Retimed:
    """A piece between rests retimed again on the grid ``sigma`` (K,) [rad of arc length]
    under ``spec``'s rows there, smoothed with the same window."""
    return retimed_on_rows(retimer, retimed, retimer.rows_on(retimed.arc, sigma, spec, model))
