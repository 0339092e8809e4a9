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
from ctc.planners.improved.grid_retiming import GridRetimer, SpeedCap
from ctc.planners.improved.jerk import jerk_window
from ctc.topp.retiming import PathRows, TimeOptimalLaw
from ctc.topp.smoothing import PolynomialTimeLaw, box_filtered, time_law_from_grid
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
                spec: ConstraintSpec, model: UR5eModel | None) -> Retimed:
    """Time-optimal law along ``path`` in arc length, made smooth (and jerk-limited)."""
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
