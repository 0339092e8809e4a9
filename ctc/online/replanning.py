"""The replan computations: the critical reference, the new reference of a replan from the
commanded state, and when a trajectory passes its waypoints.

:attr:`ReplanMode.REFERENCE` is the cheap entry point: the improved CTC's quintic reference
through the waypoints with the classical heuristic durations and velocities, stretched to
its critical scale (the CTC idea: the reference at rate 1 just keeps the limits), then timed
online by the filter, which may play it up to ``reference_rate_max`` times faster where the
limits allow. :attr:`ReplanMode.PLANNER` hands the problem to the configured
:class:`~ctc.planners.base.Planner`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ctc.core.path import JointPath
from ctc.core.problem import PlanningProblem
from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.core.waypoints import Waypoints
from ctc.errors import PlanningError
from ctc.online.config import OnlineConfig, PlanInUse, ReplanMode
from ctc.online.scaling_filter.reference import PiecewiseEvaluator
from ctc.planners.base import Planner, PlanStatus
from ctc.planners.heuristics import heuristic_velocities, static_limits
from ctc.planners.improved.planner import ImprovedCtcPlanner
from ctc.planners.improved.reference import (
    POSITION_PENALTY,
    ReferenceTask,
    reference_path,
    segment_coefficients,
)
from ctc.planners.improved.search import ReferenceSeed

REFERENCE_LABEL = "online-reference"


def critical_timing(waypoints_rad: np.ndarray, spec: ConstraintSpec,
                    start_velocity_rad_s: np.ndarray, start_acceleration_rad_s2: np.ndarray,
                    samples_per_segment: int = 24, candidates: int = 24,
                    max_scale: float = 1.5,
                    ) -> tuple[ReferenceTask, np.ndarray, np.ndarray]:
    """Durations (M,) [s] and waypoint velocities (N, n) [rad/s] of the critical reference.

    Durations start from the classical per-segment rest-to-rest times d0 and velocities
    from the classical heuristic (:mod:`ctc.planners.traditional`); the first segment
    starts at the given (moving) state, the last ends at rest. The reference's shape
    changes with a common factor c on the durations (the start velocity is fixed), so c is
    searched, not scaled into place: ``candidates`` factors on a geometric grid are
    evaluated at once under the dynamic critical function (Eq. 12 of the paper, sampled
    ``samples_per_segment`` times a segment; compiled,
    :mod:`ctc.online.critical_kernels`), then once more between the smallest that
    keeps the limits and its neighbour; the smallest c whose critical scale is <= 1 is
    taken (the reference at rate 1 just keeps the limits); when none is, the least
    critical c if its scale is at most ``max_scale``, else :class:`PlanningError`.
    """
    q = np.asarray(waypoints_rad, dtype=float)
    zero = np.zeros(q.shape[1])
    v0 = np.asarray(start_velocity_rad_s, dtype=float)
    task = ReferenceTask(q, v0, zero, np.asarray(start_acceleration_rad_s2, dtype=float), zero)
    d0 = _rest_to_rest_durations(q, spec)
    inner0 = heuristic_velocities(q, d0, v0, zero)[1:-1]   # scales as 1/c

    def scales(factors: np.ndarray) -> np.ndarray:
        durations = factors[:, None] * d0[None, :]
        P = factors.size
        velocities = np.concatenate([
            np.broadcast_to(v0, (P, 1, v0.size)), inner0[None] / factors[:, None, None],
            np.zeros((P, 1, v0.size))], axis=1)
        from ctc.online.critical_kernels import critical_durations_compiled

        with np.errstate(over="ignore", invalid="ignore"):
            c = segment_coefficients(task, durations, velocities)
            critical = critical_durations_compiled(c, durations, spec, samples_per_segment,
                                                   POSITION_PENALTY)
        return np.nan_to_num(critical / durations.sum(axis=1), nan=np.inf)

    factor = _critical_factor(scales, candidates, max_scale)
    durations = factor * d0
    velocities = np.vstack([v0[None], inner0 / factor, zero[None]])
    return task, durations, velocities


def _rest_to_rest_durations(q: np.ndarray, spec: ConstraintSpec) -> np.ndarray:
    """The classical per-segment rest-to-rest times (M,) [s] through waypoints q (N, n):
    the slowest joint's triangular or trapezoidal profile, at least 1 ms."""
    limits = static_limits(spec)
    dq = np.abs(np.diff(q, axis=0))
    vmax, amax = limits.velocity_rad_s, limits.acceleration_rad_s2
    return np.maximum(np.max(np.where(dq * amax <= vmax * vmax, 2.0 * np.sqrt(dq / amax),
                                      dq / vmax + vmax / amax), axis=1), 1e-3)


def _critical_factor(scales: Callable[[np.ndarray], np.ndarray], candidates: int,
                     max_scale: float) -> float:
    """The smallest duration factor in [0.25, 16] whose critical scale (``scales`` of
    factors (P,)) is <= 1, refined once between grid neighbours; else the least critical
    one if its scale is at most ``max_scale``."""
    factors = np.geomspace(0.25, 16.0, candidates)
    lam = scales(factors)
    ok = np.flatnonzero(lam <= 1.0)
    if ok.size:
        k = int(ok[0])
        factor = float(factors[k])
        if k > 0:
            fine = np.linspace(factors[k - 1], factors[k], candidates)
            good = np.flatnonzero(scales(fine) <= 1.0)
            factor = float(fine[good[0]]) if good.size else factor
        return factor
    # E.g. a start at the acceleration limit whose jerk points outward: no factor keeps the
    # limits at rate 1 right after the start. The least critical one is taken if it is
    # within max_scale; the filter slows it where needed (and the online planner rejects it
    # when the start is not in its controllable set).
    k = int(np.argmin(lam))
    if not lam[k] <= max_scale:
        raise PlanningError(
            f"no duration factor in [0.25, 16] brings the critical reference's scale to "
            f"{max_scale} or below (best {float(lam[k]):.6g})", planner=REFERENCE_LABEL,
            status=PlanStatus.INFEASIBLE, details={"best_scale": float(lam[k])})
    return float(factors[k])


def critical_reference(waypoints_rad: np.ndarray, spec: ConstraintSpec,
                       start_velocity_rad_s: np.ndarray, start_acceleration_rad_s2: np.ndarray,
                       samples_per_segment: int = 24, candidates: int = 24,
                       ) -> JointTrajectory:
    """The improved CTC's quintic reference through waypoints (N, n) at its critical scale
    (:func:`critical_timing`), as a trajectory in its own time.

    Raises :class:`PlanningError` when it leaves the position range (exact check).
    """
    task, durations, velocities = critical_timing(
        waypoints_rad, spec, start_velocity_rad_s, start_acceleration_rad_s2,
        samples_per_segment, candidates)
    c = segment_coefficients(task, durations[None], velocities[None])[0]
    breaks = np.concatenate([[0.0], np.cumsum(durations)])
    trajectory = JointTrajectory(breaks, c, spec.joint_names, {"planner": REFERENCE_LABEL})
    from ctc.topp.extrema_kernels import segment_range  # compiled, exact

    lo, hi = segment_range(trajectory.breaks_s, trajectory.coefficients)
    outside = np.maximum(spec.position_min_rad - lo, hi - spec.position_max_rad)
    if float(np.max(outside)) > spec.tolerance.position_rad:
        seg, joint = np.unravel_index(int(np.argmax(outside)), outside.shape)
        raise PlanningError(f"the critical reference leaves joint {joint + 1}'s position range "
                            f"by {outside[seg, joint]:.3g} rad", planner=REFERENCE_LABEL,
                            status=PlanStatus.INFEASIBLE,
                            details={"joint": int(joint), "segment": int(seg)})
    return trajectory


def waypoint_pass_times(trajectory: JointTrajectory, waypoints_rad: np.ndarray,
                        step_s: float) -> np.ndarray:
    """When (N,) [s] the trajectory passes each waypoint, in order: the closest approach,
    searched forward from the previous one on a ``step_s`` sampling; the breaks themselves
    when the trajectory has one segment per waypoint and its breaks are the waypoints (the
    critical reference)."""
    breaks = trajectory.breaks_s
    if breaks.size == waypoints_rad.shape[0] + 1 and np.allclose(
            trajectory.position(breaks[1:]), waypoints_rad, rtol=0.0, atol=1e-9):
        return breaks[1:].copy()
    evaluator = PiecewiseEvaluator(trajectory)
    t = np.arange(trajectory.start_time_s, trajectory.end_time_s + step_s, step_s)
    t[-1] = min(t[-1], trajectory.end_time_s)
    q, _, _ = evaluator.many(t)
    out = np.empty(waypoints_rad.shape[0])
    start = 0
    for i, w in enumerate(waypoints_rad):
        distance = np.max(np.abs(q[start:] - w[None, :]), axis=1)
        k = start + int(np.argmin(distance))
        out[i] = t[k]
        start = k
    return out


class ReferenceBuilder:
    """Builds the new reference of a replan from the commanded state, with ``planner``
    (:attr:`ReplanMode.PLANNER`) or as the critical reference (:attr:`ReplanMode.REFERENCE`).
    """

    def __init__(self, planner: Planner, config: OnlineConfig) -> None:
        self.planner = planner
        self.config = config
        self._optimiser = _budgeted(planner, config.planner_budget_s)
        self._sampled: tuple[ConstraintSpec, ConstraintSpec] | None = None

    def label_of(self, plan: PlanInUse) -> str:
        """Who makes the plans of a replan stage."""
        return REFERENCE_LABEL if plan is PlanInUse.CRITICAL_REFERENCE else self.planner.name

    def build_stage(self, plan: PlanInUse, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                    remaining: np.ndarray, spec: ConstraintSpec,
                    warm_start: ReferenceSeed | None = None,
                    ) -> tuple[JointTrajectory, float, str]:
        """A stage's new reference from (q, qd, qdd) through ``remaining`` (N, n): the
        critical reference, or the planner's plan, the improved CTC's swarm seeded with
        ``warm_start`` (the running plan) and under the budget; with the filter's rate
        limit and who made it."""
        if plan is PlanInUse.CRITICAL_REFERENCE:
            return self.build(q, qd, qdd, remaining, ReplanMode.REFERENCE, spec)
        problem = self._problem(np.vstack([q[None, :], remaining]), spec, qd, qdd)
        if isinstance(self._optimiser, ImprovedCtcPlanner) and problem.path is None:
            result = self._optimiser.plan_from(problem, warm_start)
        else:
            result = self._optimiser.plan(problem)
        return result.trajectory, self.config.filter.rate_max, self.planner.name

    def label(self, mode: ReplanMode) -> str:
        """Who makes the references of ``mode``."""
        return self.planner.name if mode is ReplanMode.PLANNER else REFERENCE_LABEL

    def build(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, remaining: np.ndarray,
              mode: ReplanMode, spec: ConstraintSpec) -> tuple[JointTrajectory, float, str]:
        """The new reference from (q, qd, qdd) (each (n,)) through the ``remaining``
        waypoints (N, n) under ``spec``, the filter's rate limit for it and who made it."""
        waypoints = np.vstack([q[None, :], remaining])
        if mode is ReplanMode.REFERENCE:
            trajectory = critical_reference(waypoints, self._sampled_spec(spec), qd, qdd,
                                            self.config.reference_samples_per_segment,
                                            self.config.reference_candidates)
            return trajectory, self.config.reference_rate_max, REFERENCE_LABEL
        problem = self._problem(waypoints, spec, qd, qdd)
        result = self.planner.plan(problem)
        return result.trajectory, self.config.filter.rate_max, self.planner.name

    def _sampled_spec(self, spec: ConstraintSpec) -> ConstraintSpec:
        """``spec`` with ``1 - reference_sample_margin`` of its rated accelerations (the
        last one kept: the limits in use change rarely)."""
        margin = self.config.reference_sample_margin
        if margin == 0.0:
            return spec
        cached = self._sampled
        if cached is None or cached[0] is not spec:
            cached = (spec, replace(spec, acceleration_max_rad_s2=np.asarray(
                spec.acceleration_max_rad_s2, dtype=float) * (1.0 - margin)))
            self._sampled = cached
        return cached[1]

    def _problem(self, waypoints: np.ndarray, spec: ConstraintSpec, qd: np.ndarray,
                 qdd: np.ndarray) -> PlanningProblem:
        """The planning problem from the commanded state; path followers get the reference's
        path when the start moves (their spline would not start along qd)."""
        moving = bool(np.any(qd) or np.any(qdd))
        path = None
        if moving and self.planner.kind in self.config.moving_start_path:
            path = self._reference_path(waypoints, spec, qd, qdd)
        return PlanningProblem(Waypoints(waypoints, "online"), spec,
                               start_velocity_rad_s=qd, start_acceleration_rad_s2=qdd,
                               path=path)

    def _reference_path(self, waypoints: np.ndarray, spec: ConstraintSpec, qd: np.ndarray,
                        qdd: np.ndarray) -> JointPath:
        task, durations, velocities = critical_timing(
            waypoints, spec, qd, qdd, self.config.reference_samples_per_segment,
            self.config.reference_candidates)
        path, _ = reference_path(task, durations, velocities[1:-1])
        return path


def _budgeted(planner: Planner, budget_s: float | None) -> Planner:
    """The improved CTC with its swarm under a wall-time budget [s] (None: as given); other
    planners as given."""
    if budget_s is None or not isinstance(planner, ImprovedCtcPlanner):
        return planner
    swarm = replace(planner.config.swarm, time_budget_s=budget_s)
    return ImprovedCtcPlanner(replace(planner.config, swarm=swarm))
