"""The adaptive scaling filter of Fig. 2 and Eq. 15 of the paper: online time scaling.

A reference trajectory q_ref(tau) (any :class:`JointTrajectory`, in its own time tau [s])
is played as q(t) = q_ref(sigma(t)). The filter's state is sigma [s of reference time] and
the rate sigma_dot [-]; with q_ref' and q_ref'' the reference's velocity and acceleration,

    qd  = q_ref'(sigma) sigma_dot
    qdd = q_ref''(sigma) sigma_dot^2 + q_ref'(sigma) sigma_ddot.

Each cycle the filter H(s) proposes a path acceleration sigma_ddot, its parameters theta
adapted by Eq. 15 (:mod:`~ctc.online.scaling_filter.adaptation`), and the proposal is
clipped into the exact Eq. 14 interval (:mod:`~ctc.online.scaling_filter.rows`) and the
controllable set (:mod:`~ctc.online.scaling_filter.capacity`), so no setpoint leaves the
limits in force unless it is reported (:mod:`~ctc.online.scaling_filter.clipping`). While
the limits in force are at least what the reference uses at rate 1, the filter plays it
exactly.

Not enforced by the filter: jerk limits (the commanded path acceleration may switch between
cycles) and position limits (the reference's geometry fixes where the arm goes; the filter
never leaves the reference).
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import partial
from typing import Any

import numpy as np

from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.errors import ProblemError
from ctc.online.scaling_filter.adaptation import Horizon, ObjectiveValue, ThetaAdaptation
from ctc.online.scaling_filter.capacity import BackwardPass, ControllableSet
from ctc.online.scaling_filter.clipping import STATUSES, Clipped, RateClipper
from ctc.online.scaling_filter.config import FilterConfig, FilterOutput, FilterStatus
from ctc.online.scaling_filter.cycle import Cycle
from ctc.online.scaling_filter.deferred import CapacityRequest
from ctc.online.scaling_filter.grid import lookahead_grid
from ctc.online.scaling_filter.limits import ReferenceLimits
from ctc.online.scaling_filter.reference import PiecewiseEvaluator, reference_usage
from ctc.online.scaling_filter.rows import PointRowBuilder
from ctc.topp.retiming import ALPHA_EPS
from ur5e.model import UR5eModel


class AdaptiveScalingFilter:
    """Plays a reference trajectory at the rate the current limits allow (Fig. 2, Eq. 15).

    ``spec`` gives the static limits (velocity, acceleration, derating, torque, tolerances;
    the position range is the reference's business); each :meth:`step` may pass new rated
    accelerations and velocity limits. ``reference_limits`` are the (acceleration,
    velocity) limits the reference keeps at rate 1 (default: what it uses,
    :func:`~ctc.online.scaling_filter.reference.reference_usage`, measured exactly);
    ``model`` is the arm with the spec's payload for the exact torque rows (None: torque not
    enforced). ``initial_rate`` is the rate at the start (1 for a reference that starts at
    the commanded state; any value when it starts at rest, where the rate moves nothing).
    ``start_viable`` says whether that start lies in the controllable set.
    ``kept_from_s`` (a break of the reference, optional) says the reference keeps
    ``1 - lookahead_margin`` of the limits in force at rate 1 from there on: the first
    controllable set is then computed on the reference up to there only
    (:class:`~ctc.online.scaling_filter.capacity.ControllableSet`'s prefix).
    """

    def __init__(self, reference: JointTrajectory, spec: ConstraintSpec,
                 config: FilterConfig | None = None, *,
                 reference_limits: tuple[np.ndarray, np.ndarray] | None = None,
                 model: UR5eModel | None = None, initial_rate: float = 1.0,
                 kept_from_s: float | None = None) -> None:
        self.config = config or FilterConfig()
        _check_arguments(reference, spec, initial_rate)
        self.reference = reference
        self.spec = spec
        self.model = model if (self.config.torque_rows and spec.torque_max_Nm is not None) \
            else None
        self._eval = PiecewiseEvaluator(reference)
        self._dt = self.config.period_s
        if reference_limits is None:
            derating = np.array(spec.velocity_derating_per_s, dtype=float)
            reference_limits = reference_usage(reference, derating)
        self._reference_limits = ReferenceLimits(np.array(reference_limits[0], dtype=float),
                                                 np.array(reference_limits[1], dtype=float),
                                                 spec.tolerance)
        self._limits = self._reference_limits.in_force(
            np.array(spec.acceleration_max_rad_s2, dtype=float),
            np.array(spec.velocity_max_rad_s, dtype=float))
        self._rows = PointRowBuilder(spec, self.model)
        self._adaptation = ThetaAdaptation(self.config, spec, initial_rate)
        self._offsets = np.concatenate([[0.0, 1.0], self._adaptation.horizon_cycles]) * self._dt
        self.sigma = self._eval.start_s
        self.rate = float(initial_rate)
        self.rate_dot = 0.0
        self.finished = False
        grid = partial(lookahead_grid, self._eval, self.config.lookahead_spacing_s,
                       self.config.lookahead_refine)
        prefix = None if kept_from_s is None else BackwardPass(
            partial(lookahead_grid, PiecewiseEvaluator(_up_to(reference, kept_from_s)),
                    self.config.lookahead_spacing_s, self.config.lookahead_refine), spec)
        self._capacity = ControllableSet(BackwardPass(grid, spec), self.config, self._limits,
                                         self.sigma, prefix)
        self._clipper = RateClipper(self._eval, self._rows, self._capacity, spec)
        self.start_viable = self._start_rate()

    def _start_rate(self) -> bool:
        """Bring a start at rest into the controllable set (there the rate moves nothing
        yet); say whether the start is in it: a moving start's rate cannot jump."""
        cap0 = self.capacity_b(self.sigma)
        _, v0, _ = self._eval.at(self.sigma)
        if self.rate * self.rate > cap0 and float(np.max(np.abs(v0))) <= ALPHA_EPS:
            self.rate = math.sqrt(cap0)
        return self.rate * self.rate <= cap0 * (1.0 + 1e-9)

    @property
    def theta(self) -> np.ndarray:
        """H(s)'s parameters (r, w [1/s]) now."""
        return self._adaptation.theta

    # -- limits and the controllable set ----------------------------------------------------
    def retime(self, rate_max: float) -> None:
        """Let the filter play the reference up to ``rate_max`` times faster than planned
        where the controllable set allows (a new time law along the same path)."""
        if not (math.isfinite(rate_max) and rate_max > 0.0):
            raise ProblemError(f"rate_max must be a finite number > 0, got {rate_max!r}",
                               name="rate_max", value=rate_max)
        self.config = replace(self.config, rate_max=float(rate_max))
        self._adaptation.retime(self.config)
        self._capacity.retime(self.config.rate_max, self.sigma)

    def set_limits(self, acceleration_max_rad_s2: np.ndarray | None = None,
                   velocity_max_rad_s: np.ndarray | None = None) -> None:
        """New rated accelerations a_i,0 (n,) [rad/s^2] and/or velocity limits (n,) [rad/s]."""
        limits = self._reference_limits.updated(self._limits, acceleration_max_rad_s2,
                                                velocity_max_rad_s)
        if limits is not None:
            self._limits = limits
            self._capacity.new_limits(limits, self.sigma)

    def defer_capacity(self, deferred: bool) -> None:
        """With ``deferred`` a change of limits or of ``rate_max`` never computes a new
        controllable set inside :meth:`step`: the set held is scaled into the new limits
        at once and the exact one waits in :attr:`capacity_request` for someone to compute
        it off the control path (:mod:`~ctc.online.scaling_filter.deferred`); without, a
        pending set is computed at the next step."""
        self._capacity.deferred = bool(deferred)

    @property
    def keeps_reference(self) -> bool:
        """The limits in force are at least what the reference uses at rate 1 (every rate
        in [0, 1] is then controllable)."""
        return self._limits.keeps_reference

    @property
    def capacity_request(self) -> CapacityRequest | None:
        """The exact controllable set waiting to be computed or taken (None: none)."""
        return self._capacity.pending

    def capacity_b(self, sigma: float) -> float:
        """The largest b = sigma_dot^2 kept controllable at reference time ``sigma``."""
        return self._capacity.capacity_b(sigma)

    # -- the adaptation (Eq. 15) -------------------------------------------------------------
    def objective(self, theta: np.ndarray, horizon: Horizon | None = None) -> ObjectiveValue:
        """J(theta) and its analytic gradient (dJ/dr, dJ/dw) at the current state and limits,
        over ``horizon`` (default: where the current rate takes the reference)."""
        if horizon is None:
            horizon = self._horizon()
        return self._adaptation.objective(theta, self.rate, horizon, self._limits)

    def _horizon(self) -> Horizon:
        """Where the reference is after each horizon step at the current rate."""
        sigma = np.minimum(self.sigma + self.rate * self._adaptation.horizon_cycles * self._dt,
                           self._eval.end_s)
        _, v, a = self._eval.many(sigma)
        return Horizon(v, a, self._capacity.capacity_many(sigma))

    # -- one cycle ----------------------------------------------------------------------------
    def current_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The commanded q, qd, qdd (each (n,)) at the current sigma with the last path
        acceleration."""
        q, v, a = self._eval.at(self.sigma)
        if self.finished:
            return q, np.zeros(self.spec.num_joints), np.zeros(self.spec.num_joints)
        return q, v * self.rate, a * self.rate**2 + v * self.rate_dot

    def step(self, acceleration_max_rad_s2: np.ndarray | None = None,
             velocity_max_rad_s: np.ndarray | None = None) -> FilterOutput:
        """One control cycle: adapt theta, choose sigma_ddot, output the setpoint, advance.

        Under the real limits one compiled call
        (:func:`~ctc.online.scaling_filter.clip_kernels.filter_cycle`); :meth:`step_reference`
        is the same cycle from the plain parts (the reference it is tested against)."""
        self._capacity.take_ready()
        self.set_limits(acceleration_max_rad_s2, velocity_max_rad_s)
        if self.finished:
            return self._finished_output(self._eval.at(self.sigma)[0])
        if self._capacity.excess_factor != 1.0:
            return self._step_parts(compiled=True)
        from ctc.online.scaling_filter.clip_kernels import TO_REFERENCE, filter_cycle

        n = self.spec.num_joints
        values = np.empty((self._offsets.size, 3 * n))
        setpoint = np.empty((3, n))
        steady = self._steady()
        adaptation, acc, vel = self._adaptation.cycle_arguments(self._limits)
        arguments: tuple[Any, ...] = (
            self.sigma, self.rate, self._offsets, self._eval.breaks, self._eval.coefficients,
            values, steady, *self._capacity.reach_arguments(), *adaptation, acc, vel,
            *self._clipper.cycle_arguments(), setpoint)
        r, w, cost, nominal, sdd, code, lower, upper, excess = filter_cycle(*arguments)
        if not steady:
            self._adaptation.theta = np.array([r, w])
        if code == TO_REFERENCE:  # the excess path: the reference's clip
            cycle = self._cycle(values)
            return self._finish(cycle, self._clipper.clip_reference(cycle, self._limits,
                                                                    nominal, steady), cost)
        out = FilterOutput(setpoint[0], setpoint[1], setpoint[2], self.sigma, self.rate, sdd,
                           lower, upper, self._theta_pair(), cost, STATUSES[code], excess)
        self._advance(self.sigma + self.rate * self._dt + 0.5 * sdd * self._dt * self._dt,
                      sdd)
        return out

    def step_reference(self, acceleration_max_rad_s2: np.ndarray | None = None,
                       velocity_max_rad_s: np.ndarray | None = None) -> FilterOutput:
        """:meth:`step` from its parts: numpy evaluation of the reference, the set by
        np.interp, Eq. 15's descent, H(s)'s proposal and :meth:`RateClipper.clip_reference`
        (Python, Drake's torque terms)."""
        self._capacity.take_ready()
        self.set_limits(acceleration_max_rad_s2, velocity_max_rad_s)
        if self.finished:
            return self._finished_output(self._eval.at(self.sigma)[0])
        return self._step_parts(compiled=False)

    def _step_parts(self, compiled: bool) -> FilterOutput:
        """One cycle from separate calls (past the limits: the compiled horizon and the
        reference's clip with its excess path; ``compiled`` False: every part plain)."""
        if compiled:
            values = np.empty((self._offsets.size, 3 * self.spec.num_joints))
            steady = self._steady()
            cost, nominal = self._adaptation.horizon_cycle(
                self.sigma, self.rate, self._offsets, self._eval,
                self._capacity.reach_arguments(), self._limits, steady, values)
        else:
            points = np.minimum(self.sigma + self.rate * self._offsets, self._eval.end_s)
            values = np.hstack(self._eval.many_reference(points))
            steady = self._steady()
            cost, nominal = 0.0, 0.0
            if not steady:
                n = self.spec.num_joints
                horizon = Horizon(values[2:, n:2 * n], values[2:, 2 * n:],
                                  self._capacity.capacity_many(points[2:]))
                cost = self._adaptation.descend(self.rate, horizon, self._limits)
                nominal = self._adaptation.nominal_rate_dot(self.rate)
        cycle = self._cycle(values)
        return self._finish(cycle, self._clipper.clip_reference(cycle, self._limits, nominal,
                                                                steady), cost)

    def _cycle(self, values: np.ndarray) -> Cycle:
        """The cycle from the reference's q, q', q'' (K, 3n) at the cycle's points."""
        n = self.spec.num_joints
        sigma_next = min(self.sigma + self.rate * self._offsets[1], self._eval.end_s)
        return Cycle.start(self.sigma, self.rate, self._dt, values[:, :n], values[:, n:2 * n],
                           values[:, 2 * n:], sigma_next)

    def _finish(self, cycle: Cycle, clipped: Clipped, cost: float) -> FilterOutput:
        """The setpoint of ``cycle`` under the path acceleration ``clipped``, and advance."""
        sdd = clipped.rate_dot_per_s
        out = FilterOutput(cycle.q, cycle.v * self.rate, cycle.a * cycle.b + cycle.v * sdd,
                           self.sigma, self.rate, sdd, clipped.lower_per_s,
                           clipped.upper_per_s, self._theta_pair(), cost, clipped.status,
                           clipped.excess)
        self._advance(cycle.landing_s(sdd), sdd)
        return out

    def _steady(self) -> bool:
        """At rest in the planned motion (rate 1 = r = r_max, w = w0, limits the reference
        keeps): every term of J and of its gradient is zero, Eq. 15 leaves theta as it is."""
        return (self.rate == 1.0 and self._capacity.excess_factor == 1.0
                and self._limits.keeps_reference and self._adaptation.at_plan())

    def _advance(self, sigma: float, sdd: float) -> None:
        """To where sigma lands (``sigma``) under the path acceleration ``sdd``."""
        self.rate = max(self.rate + sdd * self._dt, 0.0)
        self.rate_dot = sdd
        if sigma >= self._eval.end_s:
            sigma = self._eval.end_s
            self.finished = True
        self.sigma = sigma

    def _theta_pair(self) -> tuple[float, float]:
        return float(self.theta[0]), float(self.theta[1])

    def _finished_output(self, q: np.ndarray) -> FilterOutput:
        zeros = np.zeros(self.spec.num_joints)
        return FilterOutput(q, zeros, zeros.copy(), self.sigma, 0.0, 0.0, -np.inf, np.inf,
                            self._theta_pair(), 0.0, FilterStatus.FINISHED)

    def __repr__(self) -> str:
        return (f"AdaptiveScalingFilter(sigma_s={self.sigma:.6f}/{self._eval.end_s:.6f}, "
                f"rate={self.rate:.6f}, theta={self.theta.tolist()}, "
                f"finished={self.finished})")


def _up_to(reference: JointTrajectory, break_s: float) -> JointTrajectory:
    """The reference's segments up to its break at ``break_s`` (an interior break)."""
    m = int(np.argmin(np.abs(reference.breaks_s - break_s)))
    if not (0 < m < reference.num_segments
            and abs(reference.breaks_s[m] - break_s) <= 1e-12 * max(1.0, abs(break_s))):
        raise ProblemError(f"kept_from_s must be an interior break of the reference, got "
                           f"{break_s!r}", name="kept_from_s", value=break_s)
    return JointTrajectory(reference.breaks_s[:m + 1], reference.coefficients[:m],
                           reference.joint_names, dict(reference.metadata))


def _check_arguments(reference: JointTrajectory, spec: ConstraintSpec,
                     initial_rate: float) -> None:
    """Refuse a reference whose joints are not the spec's, or a negative initial rate."""
    if reference.num_joints != spec.num_joints:
        raise ProblemError(f"reference has {reference.num_joints} joints, spec "
                           f"{spec.num_joints}", name="reference",
                           value=reference.num_joints, limit=spec.num_joints)
    if not (math.isfinite(initial_rate) and initial_rate >= 0.0):
        raise ProblemError(f"initial_rate must be a finite number >= 0, got {initial_rate!r}",
                           name="initial_rate", value=initial_rate)
