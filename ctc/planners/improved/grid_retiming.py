"""One path's retiming problem on its grid (Eq. 14 bounds), and its time-optimal solution.

The path is retimed in arc length sigma on a curvature-adapted grid; the boundary states
set the raw law's end speeds through the smoothing window (:func:`window_offsets`), and
optional speed caps (b = sigma_dot^2 bounded on a stretch, or pointwise) shape the solution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ctc.core.path import ArcLength, JointPath
from ctc.core.spec import ConstraintSpec
from ctc.errors import PlanningError, RetimingInfeasibleError
from ctc.planners.base import PlanStatus
from ctc.planners.improved.boundary import arc_boundary
from ctc.planners.improved.config import ImprovedCtcConfig
from ctc.planners.improved.grid import curvature_adapted_grid
from ctc.planners.improved.limits import torque_margin
from ctc.planners.improved.path_memo import PathMemo
from ctc.topp.retiming import PathRows, TimeOptimalLaw, constraint_rows, time_optimal_grid
from ctc.topp.smoothing import BoundaryMotion, window_offsets
from ctc.topp.torque_rows import PathDynamicsCache
from ur5e.model import UR5eModel


@dataclass(frozen=True)
class SpeedCap:
    """b = sigma_dot^2 <= ``b_max`` for arc lengths in [sigma_lo, sigma_hi]."""

    sigma_lo: float
    sigma_hi: float
    b_max: float


@dataclass(frozen=True)
class GridGeometry:
    """A path's retiming grid sigma (N+1,) [rad] with q, q_sigma, q_sigma_sigma on it
    (each (N+1, n), read-only), its boundary motion and the raw law's end speeds."""

    arc: ArcLength
    start: BoundaryMotion
    end: BoundaryMotion
    sigma: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    speed_0: float
    speed_e: float


@dataclass(frozen=True)
class Prepared:
    """What retiming one path needs: arc length, boundary motion, rows on the grid."""

    arc: ArcLength
    start: BoundaryMotion
    end: BoundaryMotion
    rows: PathRows
    b_start: float
    b_end: float


class GridRetimer:
    """Builds a path's grid problem and solves it time-optimally; errors name ``planner``."""

    def __init__(self, config: ImprovedCtcConfig, planner: str,
                 dynamics_cache: PathDynamicsCache | None = None) -> None:
        self.config = config
        self.planner = planner
        # Drake's terms per path point, reused while this retimer lives (one plan, or a
        # caller's sequence of replans that passes its own cache)
        self.dynamics_cache = dynamics_cache or PathDynamicsCache()
        # arc length, grids and range checks of the paths met in this plan, by content
        self.memo = PathMemo()
        self._margins: dict[int, tuple[ConstraintSpec, ConstraintSpec]] = {}

    def prepare(self, path: JointPath, boundary: dict[str, float], spec: ConstraintSpec,
                model: UR5eModel | None, window_s: float,
                intervals: int | None = None) -> Prepared:
        """Arc length, boundary motion and constraint rows on the retiming grid.

        ``intervals`` overrides the configured grid size (e.g. the coarse selection grid);
        the turning per added grid point is then coarsened in the same proportion, so the
        coarse grid is the fine one thinned evenly, not the fine one's bends alone. The
        geometry on the grid is looked up in :attr:`memo` for a path met before.
        """
        count = intervals or self.config.grid_intervals
        geometry = self.memo.get(
            "grid", path, (tuple(sorted(boundary.items())), float(window_s), count),
            lambda: self._grid_geometry(path, boundary, window_s, count))
        # without the arm's model there are no torque rows, so no margin to apply
        rows = self._rows(geometry.sigma, geometry.q, geometry.dq, geometry.ddq, spec, model)
        return Prepared(geometry.arc, geometry.start, geometry.end, rows,
                        geometry.speed_0**2, geometry.speed_e**2)

    def _with_margin(self, spec: ConstraintSpec) -> ConstraintSpec:
        """:func:`torque_margin` of ``spec``, built once per spec object (the entry keeps
        the spec alive, so its id cannot be reused for another)."""
        kept = self._margins.get(id(spec))
        if kept is None or kept[0] is not spec:
            kept = (spec, torque_margin(spec, self.config.torque_utilisation))
            self._margins[id(spec)] = kept
        return kept[1]

    def _grid_geometry(self, path: JointPath, boundary: dict[str, float], window_s: float,
                       count: int) -> GridGeometry:
        """The path's grid in arc length and q, q_sigma, q_sigma_sigma on it."""
        arc = self.memo.arc_length(path)
        start, end = arc_boundary(path, boundary)
        sigma_0, speed_0, sigma_e, speed_e = window_offsets(window_s, start, end, arc.total)
        if not 0.0 <= sigma_0 < sigma_e <= arc.total:
            raise PlanningError(
                "the boundary speeds are too high for the smoothing window on this path",
                planner=self.planner, status=PlanStatus.INFEASIBLE,
                details={"sigma_start": sigma_0, "sigma_end": sigma_e})
        fine = self.config.grid_intervals
        sigma = curvature_adapted_grid(arc, sigma_0, sigma_e, count,
                                       self.config.grid_turn_rad * fine / count)
        q, dq, ddq = arc.geometry(sigma)
        for x in (sigma, q, dq, ddq):
            x.flags.writeable = False
        return GridGeometry(arc, start, end, sigma, q, dq, ddq, speed_0, speed_e)

    def solve(self, prepared: Prepared, caps: tuple[SpeedCap, ...] = (),
              pointwise_cap: np.ndarray | None = None) -> TimeOptimalLaw:
        """The time-optimal grid solution (Eq. 14 bounds) under optional speed caps.

        ``pointwise_cap`` (N+1,) bounds b at each grid point; each of ``caps`` on its stretch.
        """
        cap = None if pointwise_cap is None else pointwise_cap.copy()
        if caps:
            cap = np.full(prepared.rows.s.shape, np.inf) if cap is None else cap
            for c in caps:
                inside = (prepared.rows.s >= c.sigma_lo) & (prepared.rows.s <= c.sigma_hi)
                cap[inside] = np.minimum(cap[inside], c.b_max)
        try:
            return time_optimal_grid(prepared.rows, prepared.b_start, prepared.b_end, cap)
        except RetimingInfeasibleError as exc:
            raise PlanningError(f"the limits cannot be met along the path: {exc}",
                                planner=self.planner, status=PlanStatus.INFEASIBLE,
                                details={"arc_length_rad": exc.s}) from exc

    def rows_on(self, arc: ArcLength, sigma: np.ndarray, spec: ConstraintSpec,
                model: UR5eModel | None) -> PathRows:
        """The constraint rows (Eq. 14) of the path at arc lengths ``sigma`` (K,), as
        :meth:`prepare` builds them on its own grid (e.g. a grid refined locally)."""
        q, dq, ddq = arc.geometry(sigma)
        return self._rows(sigma, q, dq, ddq, spec, model)

    def _rows(self, sigma: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
              spec: ConstraintSpec, model: UR5eModel | None) -> PathRows:
        """The constraint rows at the grid ``sigma`` with the path's q, q', q'' there."""
        # without the arm's model there are no torque rows, so no margin to apply
        planning = spec if model is None else self._with_margin(spec)
        return constraint_rows(sigma, q, dq, ddq, planning, model,
                               torque_rows_from=self.config.torque_dense_from,
                               dynamics_cache=self.dynamics_cache,
                               dynamics_source=self.config.path_dynamics)
