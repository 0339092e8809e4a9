"""A curved piece between rests whose smoothed law overshoots (local repair tests)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ctc.core.path import JointPath, SplineBoundary, SplineKnots, knot_positions, spline_path
from ctc.core.spec import ConstraintSpec, builtin_spec
from ctc.planners.improved.candidates import regular_ended
from ctc.planners.improved.config import ImprovedCtcConfig
from ctc.planners.improved.grid_retiming import GridRetimer


def curved_piece() -> tuple[ConstraintSpec, JointPath, GridRetimer]:
    """A regular-ended clamped spline through seeded waypoints (the path bends at speed)."""
    spec = replace(builtin_spec("table2"), torque_max_Nm=None, name="table2-kinematic")
    rng = np.random.default_rng(34)
    lo, hi = spec.position_min_rad, spec.position_max_rad
    q = lo + (hi - lo) * rng.uniform(0.2, 0.8, (6, 6))
    path = regular_ended(spline_path(q, SplineBoundary.CLAMPED,
                                     knot_positions(q, SplineKnots.UNIFORM)))
    return spec, path, GridRetimer(ImprovedCtcConfig(), "improved")
