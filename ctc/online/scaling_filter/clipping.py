"""The guarantee: every cycle the filter's path acceleration is clipped into the exact Eq. 14
interval of the paper at the current setpoint and capped by the controllable set.

The interval holds every acceleration and torque row, half the spec's tolerance as the only
slack; it is narrowed so the acceleration rows also hold at the end of the cycle (where
sigma_ddot is still the same), and the path acceleration is capped so that the next rate
stays inside the velocity limits where sigma really lands and inside the controllable set
(:mod:`ctc.online.scaling_filter.capacity`). The guarantee does not rest on the adaptation.

When the rate is above the set with the margin but braking at the real limits still reaches
the set without it, the filter brakes at the limits (BRAKING_AT_LIMIT); when no admissible
motion reaches the end any more it follows inflated limits
(:mod:`ctc.online.scaling_filter.excess`). Every setpoint past the real limits is reported
UNFOLLOWABLE with its excess: the worst over rows of (|value| + kappa sqrt(b) - limit) /
limit, and |qd_i| / v_max - 1. When even the current setpoint cannot keep the limits (empty
interval, speed already past a new velocity limit) the filter takes the path acceleration
with the smallest worst excess and reports that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ctc.core.spec import ConstraintSpec
from ctc.online.scaling_filter.capacity import ControllableSet
from ctc.online.scaling_filter.config import FilterStatus
from ctc.online.scaling_filter.cycle import Cycle
from ctc.online.scaling_filter.excess import leave_excess_if_viable, smallest_excess_factor
from ctc.online.scaling_filter.limits import LimitsInForce
from ctc.online.scaling_filter.reference import PiecewiseEvaluator
from ctc.online.scaling_filter.rows import (
    PointRowBuilder,
    PointRows,
    least_excess_rate,
    rate_interval,
    row_excess,
)
from ctc.topp.retiming import ALPHA_EPS

# the kernel's status codes, in order
STATUSES = (FilterStatus.NOMINAL, FilterStatus.CLIPPED, FilterStatus.BRAKING_AT_LIMIT,
            FilterStatus.UNFOLLOWABLE)


@dataclass(frozen=True)
class Choice:
    """A path acceleration [1/s] with its status, the rows it was chosen under and the
    Eq. 14 interval [lower, upper] [1/s] reported with it."""

    rate_dot_per_s: float
    status: FilterStatus
    rows: PointRows
    lower_per_s: float
    upper_per_s: float


@dataclass(frozen=True)
class Clipped:
    """The cycle's path acceleration [1/s], its status, the Eq. 14 interval [1/s] and the
    setpoint's worst normalised excess (0 when it keeps every limit)."""

    rate_dot_per_s: float
    status: FilterStatus
    lower_per_s: float
    upper_per_s: float
    excess: float


class RateClipper:
    """Chooses each cycle's path acceleration from H(s)'s output under the guarantee."""

    def __init__(self, evaluator: PiecewiseEvaluator, rows: PointRowBuilder,
                 capacity: ControllableSet, spec: ConstraintSpec) -> None:
        self._eval = evaluator
        self._rows = rows
        self._capacity = capacity
        self._acceleration_slack = 0.5 * spec.tolerance.acceleration_rad_s2
        self._derating_list = np.array(spec.velocity_derating_per_s, dtype=float).tolist()
        self._static = rows.kernel_static()
        self._static_flat = (*self._static[2:7], *self._static[7])  # after the derating
        self._limits_for: LimitsInForce | None = None
        self._limit_arrays = (np.zeros(0), np.zeros(0))

    def clip(self, cycle: Cycle, limits: LimitsInForce, nominal: float,
             steady: bool) -> Clipped:
        """The path acceleration for ``cycle`` given H(s)'s ``nominal`` one; ``steady``: the
        planned motion at rate 1 under limits that keep it (its far end and velocity are
        then kept already).

        Under the real limits (lambda = 1) one compiled call
        (:func:`~ctc.online.scaling_filter.clip_kernels.clip_cycle`); past them, or when the
        rate is above the set with no exact set on its way, :meth:`clip_reference`.
        """
        clipped = self.clip_compiled(cycle, limits, nominal, steady)
        return clipped if clipped is not None \
            else self.clip_reference(cycle, limits, nominal, steady)

    def clip_compiled(self, cycle: Cycle, limits: LimitsInForce, nominal: float,
                      steady: bool) -> Clipped | None:
        """:meth:`clip_reference` in one compiled call, or None when the cycle is one the
        kernel leaves to the reference (past the limits, or the excess path); it changes
        no state."""
        capacity = self._capacity
        if capacity.excess_factor != 1.0:
            return None
        from ctc.online.scaling_filter.clip_kernels import TO_REFERENCE, clip_cycle

        acc, vel = self._kernel_limits(limits)
        reach = capacity.reach_arguments()
        full = capacity.full_reach_arguments()
        sdd, code, lower, upper, excess = clip_cycle(
            cycle.sigma, cycle.rate, cycle.dt, cycle.q, cycle.v, cycle.a, cycle.sigma_next,
            cycle.v_next, cycle.a_next, float(nominal), bool(steady), acc, vel, self._static,
            reach, capacity.rate_cap_b, capacity.deferred and capacity.pending is not None,
            reach if full is None else full, full is not None, self._eval.breaks,
            self._eval.coefficients)
        if code == TO_REFERENCE:
            return None
        return Clipped(sdd, STATUSES[code], lower, upper, excess)

    def cycle_arguments(self) -> tuple:
        """(the static rows' parts after derating, the rate cap b, braking while an exact
        set is pending, the set without the margin's parts, whether it is known), flat, as
        :func:`~ctc.online.scaling_filter.clip_kernels.filter_cycle` takes them."""
        capacity = self._capacity
        full = capacity.full_reach_arguments()
        return (*self._static_flat, capacity.rate_cap_b,
                capacity.deferred and capacity.pending is not None,
                *(capacity.reach_arguments() if full is None else full), full is not None)

    def _kernel_limits(self, limits: LimitsInForce) -> tuple[np.ndarray, np.ndarray]:
        """The limits' arrays as the kernel was compiled for (writable, contiguous), made
        once per limits in force."""
        if self._limits_for is not limits:
            self._limits_for = limits
            self._limit_arrays = (np.array(limits.acceleration_rad_s2, dtype=float),
                                  np.array(limits.velocity_rad_s, dtype=float))
        return self._limit_arrays

    def clip_reference(self, cycle: Cycle, limits: LimitsInForce, nominal: float,
                       steady: bool) -> Clipped:
        """:meth:`clip` in plain Python and numpy, every branch (the reference the compiled
        clip is tested against; the torque rows from Drake's MultibodyPlant)."""
        choice = self._choose(cycle, limits, nominal, steady)
        sdd = choice.rate_dot_per_s
        if choice.status is not FilterStatus.UNFOLLOWABLE and not (steady and sdd <= 0.0):
            capped = self._keep_next_velocity(cycle, limits, sdd)
            if capped < sdd:
                sdd = max(capped, choice.lower_per_s)  # never past this setpoint's rows
        status, excess = self._excess(cycle, limits, choice, sdd)
        return Clipped(sdd, status, choice.lower_per_s, choice.upper_per_s, excess)

    def _choose(self, cycle: Cycle, limits: LimitsInForce, nominal: float,
                steady: bool) -> Choice:
        """H(s)'s path acceleration clipped into the interval and under the cap, or the
        best the limits (or their inflation) allow when it cannot be."""
        if self._capacity.excess_factor > 1.0:
            leave_excess_if_viable(cycle, self._rows, limits, self._capacity)
        factor = self._capacity.excess_factor
        rows = self._rows.at(cycle.q, cycle.v, cycle.a, limits, factor)
        r_lb, r_ub, still_excess = rate_interval(rows, cycle.b, self._rows.slack)
        if r_lb <= r_ub and not (steady and r_lb <= 0.0 <= r_ub):
            # (holding rate 1 on a reference that keeps its limits keeps them at the far end)
            r_lb, r_ub = self._with_far_end(cycle, limits, r_lb, r_ub, factor)
        cap_hi = self._rate_cap(cycle, limits)
        floor = cycle.floor
        if r_lb > r_ub or still_excess > 0.0 or cycle.b > rows.b_max:
            sdd = least_excess_rate(rows, cycle.b) if r_lb > r_ub \
                else min(max(nominal, r_lb), min(r_ub, cap_hi))
            return Choice(max(sdd, floor), FilterStatus.UNFOLLOWABLE, rows, r_lb, r_ub)
        if factor > 1.0:
            # past the limits: slow down at the best rate the inflated limits allow, until
            # the state is controllable under the real limits again
            return Choice(min(max(r_lb, floor), r_ub), FilterStatus.BRAKING_AT_LIMIT, rows,
                          r_lb, r_ub)
        low, high = max(r_lb, floor), min(r_ub, cap_hi)
        if low <= high:
            sdd = min(max(nominal, low), high)
            status = FilterStatus.NOMINAL if sdd == nominal else FilterStatus.CLIPPED
            return Choice(sdd, status, rows, r_lb, r_ub)
        if r_ub < floor:
            # the limits ask the rate to fall below zero within one cycle
            return Choice(floor, FilterStatus.UNFOLLOWABLE, rows, r_lb, r_ub)
        return self._outside_cap(cycle, limits, low)

    def _excess(self, cycle: Cycle, limits: LimitsInForce, choice: Choice,
                sdd: float) -> tuple[FilterStatus, float]:
        """The status to report and the setpoint's excess over the real limits."""
        status = choice.status
        if self._capacity.excess_factor != 1.0:
            # following an inflated limit: say so whenever the setpoint is past the real one
            excess = row_excess(self._rows.at(cycle.q, cycle.v, cycle.a, limits), cycle.b, sdd)
            if excess > 0.0:
                status = FilterStatus.UNFOLLOWABLE
            return status, excess
        excess = row_excess(choice.rows, cycle.b, sdd) \
            if status is FilterStatus.UNFOLLOWABLE else 0.0
        return status, excess

    def _keep_next_velocity(self, cycle: Cycle, limits: LimitsInForce, sdd: float) -> float:
        """Lower ``sdd`` if the next setpoint, where sigma really lands (sigma_dot dt +
        sigma_ddot dt^2 / 2 on), would pass a velocity limit."""
        dt = cycle.dt
        sigma = min(cycle.landing_s(sdd), self._eval.end_s)
        _, v, _ = self._eval.at(sigma)
        av = np.abs(v)
        top = float(av.max())
        if top <= ALPHA_EPS:
            return sdd
        rate_max = float(np.min(np.where(av > ALPHA_EPS,
                                         limits.velocity_rad_s / np.maximum(av, 1e-300),
                                         np.inf)))
        if cycle.rate + sdd * dt <= rate_max:
            return sdd
        return (rate_max - cycle.rate) / dt

    def _with_far_end(self, cycle: Cycle, limits: LimitsInForce, r_lb: float, r_ub: float,
                      factor: float) -> tuple[float, float]:
        """The Eq. 14 interval narrowed so that the acceleration rows also hold at the end of
        the cycle, where sigma_ddot is still the same (b there linearised, b + 2 sigma_dot
        sigma_ddot dt): a fast switch of the reference's acceleration inside one cycle must
        not carry the motion past the limit between two setpoints. Left as it is when the
        two do not meet (the next cycle's own bounds then decide)."""
        sd, dt = cycle.rate, cycle.dt
        tol = self._acceleration_slack
        vs, as_ = cycle.v_next.tolist(), cycle.a_next.tolist()
        speed = math.sqrt(sum(x * x for x in vs)) * sd
        b = sd * sd
        lo, hi = r_lb, r_ub
        for vi, ai, Ai, ki in zip(vs, as_, limits.acceleration_rad_s2.tolist(),
                                  self._derating_list):
            alpha = vi + 2.0 * ai * sd * dt
            if abs(alpha) <= ALPHA_EPS:
                continue
            room = Ai * factor + tol - ki * speed
            low, high = -room - ai * b, room - ai * b
            if alpha > 0.0:
                lo, hi = max(lo, low / alpha), min(hi, high / alpha)
            else:
                lo, hi = max(lo, high / alpha), min(hi, low / alpha)
        return (lo, hi) if lo <= hi else (r_lb, r_ub)

    def _rate_cap(self, cycle: Cycle, limits: LimitsInForce) -> float:
        """Largest sigma_ddot keeping the next rate inside the velocity limits and the
        controllable set at the next point."""
        av = np.abs(cycle.v_next)
        with np.errstate(divide="ignore"):
            b_vel = float(np.min(np.where(av > ALPHA_EPS,
                                          (limits.velocity_rad_s / av) ** 2, np.inf)))
        cap = min(self._capacity.capacity_at(cycle.sigma_next, cycle.v_next, cycle.a_next),
                  b_vel, self._capacity.rate_cap_b)
        return (math.sqrt(cap) - cycle.rate) / cycle.dt

    def _outside_cap(self, cycle: Cycle, limits: LimitsInForce, low: float) -> Choice:
        """The rate is above the controllable set computed with the margin; ``low`` is the
        least path acceleration the setpoint's rows allow.

        While the exact set is being computed off the control path, or if braking at the
        limit still reaches the set computed without the margin, do that
        (BRAKING_AT_LIMIT). Otherwise no admissible motion reaches the end: find the
        smallest factor lambda > 1 on the acceleration and torque limits under which one
        does, and follow that from now on (UNFOLLOWABLE, with the excess it costs).
        """
        if self._capacity.deferred and self._capacity.pending is not None:
            # the set held is the scaled stand-in while the exact one is computed off the
            # control path: brake at the limit meanwhile (no admissible choice keeps the
            # state more controllable); the exact set decides next cycles
            rows = self._rows.at(cycle.q, cycle.v, cycle.a, limits)
            r_lb, r_ub, _ = rate_interval(rows, cycle.b, self._rows.slack)
            return Choice(low, FilterStatus.BRAKING_AT_LIMIT, rows, r_lb, r_ub)
        full_next = self._capacity.full_reach(cycle.sigma, cycle.sigma_next, cycle.v_next,
                                              cycle.a_next)
        if cycle.next_b(low) <= full_next:
            # back towards the set with the margin as fast as the limits allow
            rows = self._rows.at(cycle.q, cycle.v, cycle.a, limits)
            r_lb, r_ub, _ = rate_interval(rows, cycle.b, self._rows.slack)
            return Choice(low, FilterStatus.BRAKING_AT_LIMIT, rows, r_lb, r_ub)
        factor = smallest_excess_factor(cycle, self._rows, limits, self._capacity)
        self._capacity.inflate(factor, cycle.sigma)
        rows = self._rows.at(cycle.q, cycle.v, cycle.a, limits, factor)
        r_lb, r_ub, _ = rate_interval(rows, cycle.b, self._rows.slack)
        return Choice(min(max(r_lb, cycle.floor), r_ub), FilterStatus.UNFOLLOWABLE, rows,
                      r_lb, r_ub)
