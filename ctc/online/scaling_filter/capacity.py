"""The controllable set the filter follows: the largest b = sigma_dot^2 at each point of the
reference from which its end can still be reached under the limits in force.

It is the backward pass of :mod:`ctc.topp.retiming` on the lookahead grid
(:mod:`ctc.online.scaling_filter.grid`), each point's rows together with the next point's;
in stretches where the reference rests the set is capped at the rate that stretch can be
held at, and the rate itself at ``max(rate_max, 1)``. It is computed at
``1 - lookahead_margin`` of the limits in force and recomputed when they fall below those
it was computed for (or rise well above them); between grid points it is evaluated as the
backward pass's own step. While the limits in force keep the reference
(:class:`~ctc.online.scaling_filter.limits.LimitsInForce`), every rate in [0, 1] is
controllable, so the set never slows a reference that keeps its own limits.

Past the limits (:mod:`ctc.online.scaling_filter.excess`) the set followed is the one for
the limits inflated by a factor lambda; the set for the real limits is kept to go back to.

With ``deferred`` (the control loop's filter) a new set is never computed in the cycle: the
set held is scaled into the new limits at once and the exact one is computed off the
control path (:mod:`ctc.online.scaling_filter.deferred`), taken when ready. The excess path
above still computes its inflated sets in the cycle.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ctc.core.spec import ConstraintSpec
from ctc.online.scaling_filter.config import FilterConfig
from ctc.online.scaling_filter.deferred import CapacityRequest, interim_factor
from ctc.online.scaling_filter.grid import LookaheadGrid
from ctc.online.scaling_filter.limits import LimitsInForce
from ctc.topp.retiming import (
    ALPHA_EPS,
    PathRows,
    backward_pass,
    bound_lines,
    constraint_rows,
    maximum_velocity_curve,
)

BIG_B = 1e8  # b = sigma_dot^2 bound where nothing limits the rate (an end at rest)


class BackwardPass:
    """Controllable b bounds on the ``grid`` under given limits, and between its points."""

    def __init__(self, grid: LookaheadGrid | Callable[[], LookaheadGrid],
                 spec: ConstraintSpec) -> None:
        # a callable builds the grid when a set is first computed (off the control path
        # for a deferred set: a reference kept at rate <= 1 needs none)
        self._grid: LookaheadGrid | None = grid if isinstance(grid, LookaheadGrid) else None
        self._make_grid = None if isinstance(grid, LookaheadGrid) else grid
        self._spec = spec
        self._derating = np.array(spec.velocity_derating_per_s, dtype=float)
        self._derating_list = self._derating.tolist()
        self.derated = bool(np.any(self._derating > 0.0))

    @property
    def grid(self) -> LookaheadGrid:
        """The lookahead grid (built on first use)."""
        if self._grid is None:
            assert self._make_grid is not None
            self._grid = self._make_grid()
        return self._grid

    def bounds(self, sigma: float, acceleration: np.ndarray, velocity: np.ndarray,
               utilisation: float, rate_cap_b: float) -> np.ndarray:
        """(G,) b bounds along the rest of the reference from ``sigma`` on, under
        ``utilisation`` times the rated accelerations (n,) [rad/s^2] and the velocity limits
        (n,) [rad/s], with b itself at most ``rate_cap_b``.

        Grid points already passed are not computed (they are never looked up again).
        """
        grid = self.grid
        start = max(int(np.searchsorted(grid.s, sigma, side="right")) - 2, 0)
        spec = self._spec if np.array_equal(velocity, self._spec.velocity_max_rad_s) \
            else replace(self._spec, velocity_max_rad_s=velocity)
        rows = _with_next_rows(constraint_rows(grid.s[start:], grid.q[start:], grid.v[start:],
                                               grid.a[start:], spec, None, utilisation,
                                               acceleration))
        # the rate itself is bounded: where the reference rests (q_ref' = 0) nothing else
        # bounds it, and a rate without bound there is a setpoint stream that jumps
        rows = replace(rows, b_max=np.minimum(rows.b_max, rate_cap_b))
        lines = bound_lines(rows)
        # with the next point's rows the pairs across an acceleration jump count too: one
        # path acceleration must serve both sides, the rate cannot change in between
        mvc = np.minimum(maximum_velocity_curve(rows, lines), BIG_B)
        mvc = np.minimum(mvc, self._slow_region_b(grid.s[start:], acceleration * utilisation))
        out = np.full(grid.s.size, BIG_B)
        out[start:] = backward_pass(rows, lines, mvc, float(mvc[-1]))
        return out

    def reach(self, K: np.ndarray, sigma: float, acceleration: np.ndarray, v: np.ndarray,
              a: np.ndarray) -> float:
        """The controllable b at ``sigma`` between grid points, exactly as the backward pass
        would give it there: the largest b from which the next grid point's bound in ``K``
        (G,) is reached with the acceleration rows at ``sigma`` (q_ref' = ``v``, q_ref'' =
        ``a``) and at that grid point, as the grid's own pass does.

        Linear interpolation of the grid values would be optimistic where the set bends
        (where braking starts); this is the backward pass's own step.
        """
        points = self.grid.points
        i = bisect_right(points, sigma)
        if i >= len(points):
            return float(K[-1])
        delta = points[i] - sigma
        return min(self._one_step(float(K[i]), delta, acceleration, v, a),
                   self._one_step(float(K[i]), delta, acceleration, self.grid.v[i],
                                  self.grid.a[i]))

    def _one_step(self, K_next: float, delta: float, acc: np.ndarray, v: np.ndarray,
                  a: np.ndarray) -> float:
        """max b with lower(b) <= (K_next - b) / (2 delta) for every acceleration row, and
        the rows with q_ref' = 0 kept (scalar arithmetic: six joints, every cycle)."""
        if delta <= 1e-12:
            return K_next
        inv = 0.5 / delta
        vs, as_, accs = v.tolist(), a.tolist(), acc.tolist()
        speed = math.sqrt(sum(x * x for x in vs))
        best = BIG_B
        for vi, ai, Ai, ki in zip(vs, as_, accs, self._derating_list):
            kappa = ki * speed
            if abs(vi) > ALPHA_EPS:
                x = _moving_row_root(vi, ai, Ai, kappa, inv, K_next)
            else:
                x = _still_row_root(ai, Ai, kappa)
            if x * x < best:
                best = x * x
        return best

    def _slow_region_b(self, s: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
        """(len(s),) b bounds: inside each stretch where the reference is slow (e.g. coming to
        rest), the rate at which that whole stretch can be played held constant,
        |q_ref''| b + k ||q_ref'|| sqrt(b) <= a_0 at dense samples of it; BIG_B elsewhere.

        Where the reference rests its tangent vanishes and the rows say little about the
        points next to it, so a grid in reference time would let the rate grow without bound
        there and the setpoints would jump. Holding the rate needs only the curvature rows;
        capping the set to that is conservative, never optimistic.
        """
        out = np.full(s.shape, BIG_B)
        for stretch in self.grid.slow_stretches:
            kv = self._derating[None, :] * stretch.speed[:, None]
            x = _still_rate_bound(stretch.abs_acceleration, kv, acceleration[None, :])
            bound = float(min(np.min(x * x), BIG_B))
            inside = (s >= stretch.start_s) & (s <= stretch.end_s)
            out[inside] = np.minimum(out[inside], bound)
        return out


def _moving_row_root(vi: float, ai: float, Ai: float, kappa: float, inv: float,
                     K_next: float) -> float:
    """Largest x = sqrt(b) with lower(b) <= (K_next - b) inv for a row with q_ref' = vi != 0,
    where lower(b) = -A/|v| - (a/v) b + (k||v||/|v|) x (inf when nothing bounds it)."""
    avi = abs(vi)
    A2 = inv - ai / vi
    B2 = kappa / avi
    C2 = -Ai / avi - K_next * inv
    if A2 > 0.0:
        return (-B2 + math.sqrt(B2 * B2 - 4.0 * A2 * C2)) / (2.0 * A2)
    if A2 == 0.0:
        return -C2 / B2 if B2 > 0.0 else math.inf
    disc = B2 * B2 - 4.0 * A2 * C2
    if disc >= 0.0:
        root = (-B2 + math.sqrt(disc)) / (2.0 * A2)
        return root if root > 0.0 else math.inf
    return math.inf


def _still_row_root(ai: float, Ai: float, kappa: float) -> float:
    """Largest x = sqrt(b) with |a| x^2 + kappa x <= A for a row with q_ref' = 0."""
    aa = abs(ai)
    if aa > 1e-12:
        return (-kappa + math.sqrt(kappa * kappa + 4.0 * aa * Ai)) / (2.0 * aa)
    return Ai / kappa if kappa > 0.0 else math.inf


def _still_rate_bound(a_abs: np.ndarray, kappa: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """Largest rate x with |q_ref''| x^2 + kappa x <= a_0 (elementwise; inf when nothing
    bounds it: no curvature and no derating)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        quad = (-kappa + np.sqrt(kappa * kappa + 4.0 * a_abs * acc)) / (2.0 * a_abs)
        lin = np.where(kappa > 0.0, acc / kappa, np.inf)
    return np.where(a_abs > 1e-12, quad, lin)


def _with_next_rows(rows: PathRows) -> PathRows:
    """Each grid point's rows together with the next point's (the last keeps its own).

    The backward pass holds a point's rows over the whole interval to the next point; where
    the reference slows inside an interval (a decelerating cubic, a rest ahead) the rows
    tighten along it, so the next point's rows are imposed too.
    """
    def pair(x: np.ndarray) -> np.ndarray:
        return np.hstack([x, np.vstack([x[1:], x[-1:]])])

    b_max = np.minimum(rows.b_max, np.append(rows.b_max[1:], rows.b_max[-1]))
    return PathRows(rows.s, pair(rows.alpha), pair(rows.beta), pair(rows.lo), pair(rows.hi),
                    pair(rows.kappa), b_max, rows.names + tuple(f"next {n}" for n in rows.names),
                    None)


class ControllableSet:
    """The set the filter follows, kept up to date with the limits in force.

    ``excess_factor`` is lambda: 1 under the real limits, above 1 while the filter follows
    inflated ones.

    ``prefix`` (optional) is a backward pass on the reference up to an instant s1 from
    which the reference keeps ``1 - lookahead_margin`` of the limits in force at rate 1:
    the first set is then computed on it alone, with b <= 1 at s1 and after (a constant
    rate <= 1 keeps every row there), a controllable subset of the whole reference's set
    for rates up to 1 at a fraction of its cost. Every later set (a change of limits or
    rate, the exact set asked for off the path, the excess path) is on ``backward``, the
    whole reference. ``_pass`` is always the pass whose grid ``_cap_b`` lies on.
    """

    def __init__(self, backward: BackwardPass, config: FilterConfig, limits: LimitsInForce,
                 sigma: float, prefix: BackwardPass | None = None) -> None:
        self._whole = backward
        self._pass = backward if prefix is None else prefix
        self._margin = config.lookahead_margin
        self._rate_max = config.rate_max
        self.rate_cap_b = max(config.rate_max, 1.0) ** 2
        self._limits = limits
        self.excess_factor = 1.0
        self._cap_b: np.ndarray | None = None  # None: capacity uniform_b everywhere
        # 1 (rate_max <= 1, limits that keep the reference), or that scaled into lower
        # limits while their exact set is computed off the control path
        self._uniform_b = 1.0
        self._cap_acc = limits.acceleration_rad_s2.copy()
        self._cap_for: tuple[np.ndarray, np.ndarray] | None = None
        self._full_b: np.ndarray | None = None
        self._normal: tuple[np.ndarray | None, np.ndarray, BackwardPass] = (
            None, limits.acceleration_rad_s2, backward)
        self.deferred = False
        self.pending: CapacityRequest | None = None
        self._prefix_first = prefix is not None
        n = limits.acceleration_rad_s2.shape[0]
        self._empty = (np.zeros(0), np.zeros((0, n)))  # no grid (the compiled clip's view)
        self.refresh(sigma)
        self._prefix_first = False

    # -- keeping it up to date ---------------------------------------------------------------
    def refresh(self, sigma: float, previous: LimitsInForce | None = None) -> None:
        """Recompute the set when the limits fell below the ones it is for, or rose well
        above them (to give the speed back); else keep it (it stays safe). ``previous``:
        the limits in force before (the ones a capacity of 1 was kept under)."""
        limits = self._limits
        if self._rate_max <= 1.0 and limits.keeps_reference:
            self._cap_b, self._cap_for, self.pending = None, None, None
            self._uniform_b = 1.0
            return
        acc, vel = limits.acceleration_rad_s2, limits.velocity_rad_s
        if self._cap_for is not None:
            acc_for, vel_for = self._cap_for
            loosen = 1.0 + 2.0 * self._margin
            tighter = np.any(acc < acc_for) or np.any(vel < vel_for)
            looser = np.any(acc > acc_for * loosen) or np.any(vel > vel_for * loosen)
            if not (tighter or looser):
                return
        held_for = self._cap_for
        self._cap_for = (acc.copy(), vel.copy())
        if self.deferred:
            self._defer(sigma, held_for, previous)
            return
        self.pending = None
        self._cap_acc = acc * (1.0 - self._margin)
        if not self._prefix_first:
            self._pass = self._whole  # only the first set may be a prefix's
        self._prefix_first = False
        self._cap_b = self._pass.bounds(sigma, acc, vel, 1.0 - self._margin, self.rate_cap_b)

    def _defer(self, sigma: float, held_for: tuple[np.ndarray, np.ndarray] | None,
               previous: LimitsInForce | None) -> None:
        """The set held, scaled into the limits in force now (exactly inside their set),
        and the exact set asked for off the control path."""
        acc, vel = self._limits.acceleration_rad_s2, self._limits.velocity_rad_s
        if held_for is None:  # the set held is for the limits just before (or these)
            kept = previous if previous is not None else self._limits
            held_for = (kept.acceleration_rad_s2, kept.velocity_rad_s)
        c = interim_factor(held_for[0], held_for[1], acc, vel, self._pass.derated)
        if self._cap_b is not None:
            self._cap_b = np.minimum(self._cap_b * c, self.rate_cap_b)
            self._cap_acc = np.minimum(self._cap_acc * c, acc * (1.0 - self._margin))
        else:  # a uniform capacity (every rate up to sqrt(uniform_b)): scaled the same
            self._uniform_b *= c
            self._cap_acc = np.minimum(held_for[0] * c, acc)
        self._full_b = None
        self.pending = CapacityRequest(self._whole, sigma, acc.copy(), vel.copy(),
                                       1.0 - self._margin, self.rate_cap_b)

    def take_ready(self) -> None:
        """Take the exact set once it is computed (computed now when not ``deferred``)."""
        request = self.pending
        if request is None:
            return
        if not self.deferred:
            request.compute()
        if request.result is None:
            return
        self.pending = None
        margin, full = request.result
        acc = request.acceleration_rad_s2 * request.utilisation
        if self.excess_factor != 1.0:
            self._normal = (margin, acc, self._whole)  # the set to go back to
            return
        self._cap_b, self._cap_acc, self._full_b = margin, acc, full
        self._pass = self._whole
        self._uniform_b = 1.0

    def new_limits(self, limits: LimitsInForce, sigma: float) -> None:
        """New limits in force: back to lambda = 1, and the set refreshed for them."""
        previous = self._limits
        self._limits = limits
        self.excess_factor = 1.0
        self._full_b = None
        self.refresh(sigma, previous)

    def retime(self, rate_max: float, sigma: float) -> None:
        """A new fastest rate: the set recomputed for it."""
        self._rate_max = rate_max
        self.rate_cap_b = max(rate_max, 1.0) ** 2
        self._cap_for = None
        self.refresh(sigma)

    # -- looking it up ------------------------------------------------------------------------
    def _uniform(self) -> float:
        """The uniform capacity (no set computed): 1 while the limits keep the reference."""
        return max(self._uniform_b, 1.0) if self._lifted() else self._uniform_b

    def _lifted(self) -> bool:
        """Every rate in [0, 1] is controllable: the limits keep the reference, lambda = 1."""
        return self._limits.keeps_reference and self.excess_factor == 1.0

    def capacity_b(self, sigma: float) -> float:
        """The largest b = sigma_dot^2 kept controllable at reference time ``sigma``."""
        if self._cap_b is None:
            return self._uniform()
        K = float(np.interp(sigma, self._pass.grid.s, self._cap_b))
        return max(K, 1.0) if self._lifted() else K

    def capacity_many(self, sigma: np.ndarray) -> np.ndarray:
        """:meth:`capacity_b` at reference times ``sigma`` (H,)."""
        if self._cap_b is None:
            return np.full_like(sigma, self._uniform())
        K = np.interp(sigma, self._pass.grid.s, self._cap_b)
        return np.maximum(K, 1.0) if self._lifted() else K

    def reach_arguments(self) -> tuple:
        """The set as the compiled clip reads it (:meth:`capacity_at` inside
        :func:`~ctc.online.scaling_filter.clip_kernels.clip_cycle`): (the uniform b, grid
        s (G,), set b (G,), grid q_ref' and q_ref'' (G, n), the set's accelerations (n,),
        lifted); the grid arrays empty for a uniform capacity."""
        if self._cap_b is None:
            empty, rows = self._empty
            return (self._uniform(), empty, empty, rows, rows, empty, self._lifted())
        grid = self._pass.grid
        return (0.0, grid.s, self._cap_b, grid.v, grid.a, self._cap_acc, self._lifted())

    def full_reach_arguments(self) -> tuple | None:
        """The set :meth:`full_reach` reads, as :meth:`reach_arguments` (not lifted), or
        None when it would have to be computed first."""
        if self._cap_b is None and self.deferred:
            empty, rows = self._empty
            return (self._uniform(), empty, empty, rows, rows, empty, False)
        grid = self._pass.grid if self._cap_b is not None or self._full_b is not None \
            else None
        if self._full_b is None and self.deferred and grid is not None:
            assert self._cap_b is not None
            return (0.0, grid.s, self._cap_b, grid.v, grid.a, self._cap_acc, False)
        if self._full_b is None or grid is None:
            return None
        return (0.0, grid.s, self._full_b, grid.v, grid.a, self._limits.acceleration_rad_s2,
                False)

    def capacity_at(self, sigma: float, v: np.ndarray, a: np.ndarray) -> float:
        """The controllable b at ``sigma`` between grid points (q_ref' = ``v``, q_ref'' =
        ``a``), as the backward pass gives it (:meth:`BackwardPass.reach`)."""
        if self._cap_b is None:
            return self._uniform()
        value = self._pass.reach(self._cap_b, sigma, self._cap_acc, v, a)
        return max(value, 1.0) if self._lifted() else value

    def full_reach(self, sigma_now: float, sigma: float, v: np.ndarray,
                   a: np.ndarray) -> float:
        """The controllable b at ``sigma`` under the full limits in force, without the margin
        (the set computed from ``sigma_now`` on the first time it is asked for)."""
        acc = self._limits.acceleration_rad_s2
        if self._cap_b is None and self.deferred:
            return self._uniform()  # the full set holds it too
        if self._full_b is None and self.deferred and self._cap_b is not None:
            # the set with the margin lies inside the full one (the exact full set is on
            # its way with the pending request)
            return self._pass.reach(self._cap_b, sigma, self._cap_acc, v, a)
        if self._full_b is None:
            self._full_b = self._whole.bounds(sigma_now, acc, self._limits.velocity_rad_s,
                                              1.0, self.rate_cap_b)
        return self._whole.reach(self._full_b, sigma, acc, v, a)

    # -- past the limits ----------------------------------------------------------------------
    def inflated_reach(self, factor: float, sigma_now: float, sigma: float, v: np.ndarray,
                       a: np.ndarray) -> float:
        """The controllable b at ``sigma`` with the rated accelerations ``factor`` times
        those in force (the set computed from ``sigma_now`` on)."""
        acc = self._limits.acceleration_rad_s2
        K = self._whole.bounds(sigma_now, acc * factor, self._limits.velocity_rad_s, 1.0,
                               self.rate_cap_b)
        return self._whole.reach(K, sigma, acc * factor, v, a)

    def inflate(self, factor: float, sigma_now: float) -> None:
        """Follow the set of the limits inflated by lambda = ``factor`` from now on, keeping
        the current one to go back to."""
        acc, vel = self._limits.acceleration_rad_s2, self._limits.velocity_rad_s
        self._normal = (self._cap_b, self._cap_acc, self._pass)
        self.excess_factor = factor
        self._pass = self._whole
        self._cap_b = self._pass.bounds(sigma_now, acc * factor, vel, 1.0, self.rate_cap_b)
        self._cap_acc = acc * factor
        self._cap_for = (acc.copy(), vel.copy())

    @property
    def has_normal_set(self) -> bool:
        """A set under the real limits was kept when the filter went past them."""
        return self._normal[0] is not None

    def normal_reach(self, sigma: float, v: np.ndarray, a: np.ndarray) -> float:
        """The controllable b at ``sigma`` in the set kept under the real limits."""
        cap_b, cap_acc, backward = self._normal
        assert cap_b is not None
        return backward.reach(cap_b, sigma, cap_acc, v, a)

    def restore_normal(self) -> None:
        """Back to the real limits (lambda = 1) and the set kept for them."""
        self.excess_factor = 1.0
        self._cap_b, self._cap_acc, self._pass = self._normal
