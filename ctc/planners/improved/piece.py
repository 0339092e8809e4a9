"""One stop-free piece of the improved CTC: retimed, composed, then made to touch its limits.

The finished trajectory is measured against the spec (exactly for the kinematic limits, at
every grid point for torque) as critical scales, and its torque is then certified at every
instant (:mod:`ctc.planners.certified_torque`). Between rests a uniform time scale does
this exactly (the critical T of the paper). A piece that starts or ends moving would lose
its boundary state under a time scale, so instead the limits that overshoot between grid
points are tightened by their excess and the piece retimed. Either way the piece is checked
again, and a piece that still breaks a limit raises.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ctc.core.path import JointPath
from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.errors import PlanningError
from ctc.planners.base import PlanStatus
from ctc.planners.certified_torque import certified_torque_scale
from ctc.planners.improved.grid_refinement import refined_grid
from ctc.planners.improved.grid_retiming import GridRetimer
from ctc.planners.improved.limits import tightened
from ctc.planners.improved.local_repair import locally_tightened
from ctc.planners.improved.path_range import check_path_range
from ctc.planners.improved.retimed import (
    Retimed,
    retime_path,
    retimed_on_grid,
    retimed_on_rows,
)
from ctc.planners.improved.scales import critical_scales
from ctc.topp.smoothing import compose_quintic, crossing_times
from ur5e.model import UR5eModel

# Overshoots below this fraction are left to the time scale: a retiming costs more than
# the few microseconds per second of motion it could save.
LOCAL_REPAIR_FROM = 5e-4


@dataclass(frozen=True)
class PieceResult:
    """One stop-free piece: its trajectory and the figures the planner reports."""

    trajectory: JointTrajectory
    raw_duration_s: float
    window_s: float
    scales: dict[str, float]


@dataclass(frozen=True)
class _Attempt:
    """One retiming of a piece, composed, with its critical scales and their maximum."""

    trajectory: JointTrajectory
    retimed: Retimed
    scales: dict[str, float]
    factor: float


def plan_piece(retimer: GridRetimer, path: JointPath, boundary: dict[str, float],
               spec: ConstraintSpec, model: UR5eModel | None) -> PieceResult:
    """Retime, smooth and compose one stop-free piece, then make it touch its limits."""
    check_path_range(path, spec, retimer.planner, retimer.memo)
    at_rest = all(boundary[k] == 0.0 for k in boundary)
    if at_rest:
        attempt, rounds = _scaled_to_limits(retimer, path, boundary, spec, model)
        # A uniform time scale f divides every critical scale by f exactly (velocity,
        # derated acceleration, jerk and torque alike): no recomputation is needed.
        final = {k: v / attempt.factor for k, v in attempt.scales.items()}
    else:
        attempt, rounds = _repaired(retimer, path, boundary, spec, model)
        final = attempt.scales
    if max(final.values()) > 1.0 + 1e-9:
        raise PlanningError(
            f"the trajectory still breaks a limit after {rounds} repair rounds ({final})",
            planner=retimer.planner, status=PlanStatus.LIMITS_VIOLATED,
            details={"scales": final})
    figures = {**{k: float(v) for k, v in attempt.scales.items()}, "repair_rounds": rounds,
               "applied_time_scale": float(attempt.factor) if at_rest else 1.0}
    return PieceResult(attempt.trajectory, attempt.retimed.grid.duration_s,
                       attempt.retimed.window_s, figures)


def _scaled_to_limits(retimer: GridRetimer, path: JointPath, boundary: dict[str, float],
                      spec: ConstraintSpec, model: UR5eModel | None
                      ) -> tuple[_Attempt, int]:
    """Between rests: one retiming (tightened locally where its smoothing overshoots),
    played at the scale that touches its binding limit; with the local rounds taken."""
    attempt, rounds = _attempt(retimer, path, boundary, spec, spec, model), 0
    if spec.jerk_max_rad_s3 is None:
        attempt, rounds = _locally_repaired(retimer, path, attempt, spec, model)
    elif attempt.retimed.exact_straight and spec.has_derating:
        # The line's profile takes Eq. 9 at its peak speed throughout; the windowed law
        # follows the derating with speed and can be faster: keep the faster.
        windowed = _attempt(retimer, path, boundary, spec, spec, model, exact_straight=False)
        if windowed.factor * windowed.trajectory.duration_s < \
                attempt.factor * attempt.trajectory.duration_s:
            attempt = windowed
    factor = attempt.factor * (1.0 + 1e-9)  # land just inside, not on, the binding limit
    if model is None or spec.torque_max_Nm is None:
        played = attempt.trajectory.time_scaled(factor)
    else:  # the trajectory the certificate proved, played at its scale
        certified = certified_torque_scale(attempt.trajectory, model, spec.torque_max_Nm,
                                           factor, retimer.planner)
        factor, played = certified.scale, certified.trajectory
    return replace(attempt, trajectory=played, retimed=attempt.retimed.time_scaled(factor),
                   factor=factor), rounds


def _locally_repaired(retimer: GridRetimer, path: JointPath, attempt: _Attempt,
                      spec: ConstraintSpec, model: UR5eModel | None
                      ) -> tuple[_Attempt, int]:
    """Up to ``grid_refinement_rounds`` local grid refinements
    (:mod:`ctc.planners.improved.grid_refinement`), then up to ``local_repair_rounds``
    local tightenings (:mod:`ctc.planners.improved.local_repair`), each kept while it makes
    the piece, played at its critical scale, shorter; with their count. When no tightening
    helps the refined piece, the unrefined one is tightened too and the shorter kept (a
    finer grid can resolve the law's switches more sharply, so its smoothing overshoots
    where the tightening cannot follow)."""
    refined, refinements = _refined(retimer, path, attempt, spec, model)
    best, tightenings = _tightened(retimer, path, refined, spec, model)
    if refinements and not tightenings and best.factor > 1.0 + LOCAL_REPAIR_FROM:
        other, rounds = _tightened(retimer, path, attempt, spec, model)
        if rounds and _shorter(other, best):
            return other, rounds
    return best, refinements + tightenings


def _refined(retimer: GridRetimer, path: JointPath, attempt: _Attempt,
             spec: ConstraintSpec, model: UR5eModel | None) -> tuple[_Attempt, int]:
    """Grid refinements while the overshoot is above ``grid_refinement_from`` and each
    shortens the piece; with their count."""
    rounds = 0
    threshold = retimer.config.grid_refinement_from
    for _ in range(retimer.config.grid_refinement_rounds):
        if attempt.factor <= 1.0 + threshold:
            break
        sigma = refined_grid(attempt.trajectory, attempt.retimed, spec, refine_to=threshold)
        if sigma is None:
            break
        retried = _measured(retimer, path, retimed_on_grid(retimer, attempt.retimed, sigma,
                                                           spec, model), spec, model)
        if not _shorter(retried, attempt):
            break
        attempt, rounds = retried, rounds + 1
    return attempt, rounds


def _tightened(retimer: GridRetimer, path: JointPath, attempt: _Attempt,
               spec: ConstraintSpec, model: UR5eModel | None) -> tuple[_Attempt, int]:
    """Local tightenings while the overshoot is above :data:`LOCAL_REPAIR_FROM` and each
    shortens the piece; with their count."""
    rounds = 0
    for _ in range(retimer.config.local_repair_rounds):
        if attempt.factor <= 1.0 + LOCAL_REPAIR_FROM:
            break
        rows = locally_tightened(attempt.trajectory, attempt.retimed, spec)
        if rows is None:
            break
        retried = _measured(retimer, path, retimed_on_rows(retimer, attempt.retimed, rows),
                            spec, model)
        if not _shorter(retried, attempt):
            break
        attempt, rounds = retried, rounds + 1
    return attempt, rounds


def _shorter(retried: _Attempt, attempt: _Attempt) -> bool:
    """Whether ``retried``, played at its critical scale, is shorter than ``attempt``."""
    return retried.factor * retried.trajectory.duration_s < \
        attempt.factor * attempt.trajectory.duration_s


def _repaired(retimer: GridRetimer, path: JointPath, boundary: dict[str, float],
              spec: ConstraintSpec, model: UR5eModel | None) -> tuple[_Attempt, int]:
    """A moving piece: retimed under ever tighter limits until it keeps the spec's.

    At most ``repair_rounds`` tightenings; returns the last attempt and their count.
    """
    planning, rounds = spec, 0
    while True:
        attempt = _attempt(retimer, path, boundary, planning, spec, model)
        if attempt.factor <= 1.0 + 1e-12:
            # sampled inside every limit: the torque must also be proven between samples
            torque = _torque_certified(attempt.trajectory, spec, model, 1.0, retimer.planner)
            attempt = replace(attempt, factor=torque, scales={
                **attempt.scales, "torque": max(attempt.scales.get("torque", 0.0), torque)})
        if attempt.factor <= 1.0 + 1e-12 or rounds >= retimer.config.repair_rounds:
            return attempt, rounds
        planning = tightened(planning, attempt.scales)
        rounds += 1


def _torque_certified(trajectory: JointTrajectory, spec: ConstraintSpec,
                      model: UR5eModel | None, proposed: float, planner: str) -> float:
    """The smallest time scale >= ``proposed`` at which the piece's torque is certified at
    every instant (``proposed`` itself without torque limits or model)."""
    if model is None or spec.torque_max_Nm is None:
        return proposed
    return certified_torque_scale(trajectory, model, spec.torque_max_Nm, proposed,
                                  planner).scale


# Knots of the composed quintic at most: a long, slow motion (a tiny jerk limit smooths over
# thousands of seconds) gets knots as far apart as its smoothness allows, not per 4 ms.
MAX_KNOTS = 100_000


def knot_spacing(configured_s: float, retimed: Retimed) -> float:
    """The configured knot spacing [s], widened so the law's duration takes at most
    :data:`MAX_KNOTS` knots (the output is measured against the limits and rescaled as
    any other)."""
    return max(configured_s, float(retimed.law.duration_s) / MAX_KNOTS)


def _attempt(retimer: GridRetimer, path: JointPath, boundary: dict[str, float],
             planning: ConstraintSpec, spec: ConstraintSpec,
             model: UR5eModel | None, exact_straight: bool = True) -> _Attempt:
    """The piece retimed under ``planning``, composed, and measured against ``spec``."""
    retimed = retime_path(retimer, path, boundary, planning, model, exact_straight)
    return _measured(retimer, path, retimed, spec, model)


def _measured(retimer: GridRetimer, path: JointPath, retimed: Retimed, spec: ConstraintSpec,
              model: UR5eModel | None) -> _Attempt:
    """A retimed piece composed and measured against ``spec``."""
    waypoint_sigma = retimed.arc.sigma(path.waypoint_s[1:-1])
    trajectory = compose_quintic(retimed.arc.geometry, retimed.law,
                                 knot_spacing(retimer.config.knot_spacing_s, retimed),
                                 spec.joint_names,
                                 crossing_times(retimed.law, waypoint_sigma))
    scales = critical_scales(trajectory, retimed, spec, model, retimer.config)
    factor = max(scales.values())
    if not np.isfinite(factor) or factor <= 0.0:
        raise PlanningError(f"no time scale keeps every limit (scales {scales})",
                            planner=retimer.planner, status=PlanStatus.INFEASIBLE,
                            details={"scales": scales})
    return _Attempt(trajectory, retimed, scales, factor)
