"""Time-optimal time law along a path under path-acceleration bounds (Eq. 14 of the paper).

Along a path q(s), with b = sdot^2, every joint acceleration and torque limit becomes a row

    lo + kappa*sqrt(b)  <=  alpha * sddot + beta * b  <=  hi - kappa*sqrt(b)

(kappa > 0 only for the velocity-derated acceleration of Eq. 9, where kappa = k_i*||q'||).
At each path point these give r_lb(s, b) <= sddot <= r_ub(s, b). The classical assumption
r_lb < 0 < r_ub is NOT made: under gravity-loaded torque limits or on curved paths at speed
both bounds can share a sign, and the passes below only require the interval to be
non-empty. Each pairwise condition "a lower bound <= an upper bound" is a quadratic in
x = sqrt(b), solved in closed form, so the derated bound is handled exactly at grid points.

Backward pass: the largest b at each grid point from which the end can still be reached
(controllable set). Forward pass: the largest feasible path acceleration that stays inside
it. Constraints are enforced at the grid points (collocation); a finished trajectory is
checked exactly and slowed uniformly to its critical scale if anything overshoots between
them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ctc.core.path import JointPath
from ctc.core.spec import ConstraintSpec
from ctc.errors import RetimingInfeasibleError
from ctc.topp import kernels
from ctc.topp.torque_rows import (
    PathDynamicsCache,
    PathDynamicsSource,
    torque_coefficients,
    torque_rows_needed,
)
from ur5e.model import UR5eModel

ALPHA_EPS = 1e-12
INF = np.inf


@dataclass(frozen=True)
class PathRows:
    """Constraint rows on a grid: each (N+1, R); ``b_max`` (N+1,) from velocity limits."""

    s: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    kappa: np.ndarray
    b_max: np.ndarray
    names: tuple[str, ...]
    torque_gravity: np.ndarray | None = None


@dataclass(frozen=True)
class TimeOptimalLaw:
    """A time law on the grid: b = sdot^2 (N+1,), constant sddot per interval (N,)."""

    s: np.ndarray
    b: np.ndarray
    sdd: np.ndarray
    t: np.ndarray
    controllable_b: np.ndarray
    mvc_b: np.ndarray

    @property
    def duration_s(self) -> float:
        return float(self.t[-1])


def path_rows(path: JointPath, s: np.ndarray, spec: ConstraintSpec,
              model: UR5eModel | None, utilisation: float = 1.0,
              acceleration_limit_rad_s2: np.ndarray | None = None) -> PathRows:
    """Rows of every acceleration and torque limit at coordinates ``s`` of ``path``."""
    return constraint_rows(s, path.evaluate(s, 0), path.evaluate(s, 1), path.evaluate(s, 2),
                           spec, model, utilisation, acceleration_limit_rad_s2)


def constraint_rows(s: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                    spec: ConstraintSpec, model: UR5eModel | None, utilisation: float = 1.0,
                    acceleration_limit_rad_s2: np.ndarray | None = None, *,
                    torque_rows_from: float = 1.0,
                    dynamics_cache: PathDynamicsCache | None = None,
                    dynamics_source: PathDynamicsSource = PathDynamicsSource.DRAKE,
                    ) -> PathRows:
    """Rows at path coordinates s (K,) from the path's q, q', q'' there (each (K, n)).

    ``acceleration_limit_rad_s2`` overrides the spec's rated a_i,0 (e.g. an EKF estimate).
    ``utilisation`` < 1 plans against that fraction of each limit. Torque rows are built
    only at points where the arm's torque bound reaches ``torque_rows_from`` of the
    headroom (:func:`ctc.topp.torque_rows.torque_rows_needed`; inactive rows elsewhere),
    with the coefficients from ``dynamics_source`` (Drake's terms through
    ``dynamics_cache`` when given).
    """
    a0 = spec.acceleration_max_rad_s2 if acceleration_limit_rad_s2 is None \
        else np.asarray(acceleration_limit_rad_s2, dtype=float)
    a0 = utilisation * a0
    k = utilisation * spec.velocity_derating_per_s
    speed = np.linalg.norm(dq, axis=1, keepdims=True)
    alpha, beta = [dq], [ddq]
    lo, hi = [np.broadcast_to(-a0, dq.shape)], [np.broadcast_to(a0, dq.shape)]
    kappa = [k[None, :] * speed]
    names = [f"acceleration[{j}]" for j in range(dq.shape[1])]
    if spec.torque_max_Nm is not None and model is not None:
        tau = utilisation * spec.torque_max_Nm
        needed = torque_rows_needed(dq, utilisation * spec.velocity_max_rad_s, a0, tau,
                                    model.torque_bounds, torque_rows_from)
        m, c, g = torque_coefficients(model, q, dq, ddq, needed, dynamics_cache,
                                      dynamics_source)
        alpha.append(m)
        beta.append(c)
        lo.append(np.where(needed[:, None], -tau[None, :] - g, -INF))
        hi.append(np.where(needed[:, None], tau[None, :] - g, INF))
        kappa.append(np.zeros_like(m))
        names += [f"torque[{j}]" for j in range(m.shape[1])]
    vmax = utilisation * spec.velocity_max_rad_s
    with np.errstate(divide="ignore"):
        b_vel = np.min(np.where(np.abs(dq) > ALPHA_EPS, (vmax / np.abs(dq)) ** 2, INF), axis=1)
    gravity = g if len(names) > dq.shape[1] else None
    return PathRows(s, np.hstack(alpha), np.hstack(beta), np.hstack(lo), np.hstack(hi),
                    np.hstack(kappa), b_vel, tuple(names), gravity)


def bound_lines(rows: PathRows) -> tuple[np.ndarray, ...]:
    """Lower and upper sddot bounds as p + q*b + r*sqrt(b): six (N+1, R) arrays.

    Rows whose alpha vanishes constrain b alone; they get p = -inf / +inf here and are
    folded into the maximum velocity curve by :func:`maximum_velocity_curve`.
    """
    a = rows.alpha
    moving = np.abs(a) > ALPHA_EPS
    safe = np.where(moving, a, 1.0)
    pos = a > 0.0
    q_line = np.where(moving, -rows.beta / safe, 0.0)
    lower_p = np.where(pos, rows.lo / safe, rows.hi / safe)
    upper_p = np.where(pos, rows.hi / safe, rows.lo / safe)
    lower_r = np.where(pos, rows.kappa / safe, -rows.kappa / safe)
    upper_r = -lower_r
    lower_p = np.where(moving, lower_p, -INF)
    upper_p = np.where(moving, upper_p, INF)
    return lower_p, q_line, lower_r, upper_p, q_line.copy(), upper_r


def _first_positive_crossing(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Largest x0 >= 0 with A x^2 + B x + C <= 0 on all of [0, x0] (inf if unbounded).

    Where C > 0 (infeasible already at x = 0) the result is 0.
    """
    A, B, C = (np.asarray(x, dtype=float) for x in np.broadcast_arrays(A, B, C))
    out = np.full(A.shape, INF)
    disc = B * B - 4.0 * A * C
    sq = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        # The two roots in cancellation-free form.
        q = -0.5 * (B + np.where(B >= 0.0, sq, -sq))
        root_1 = q / A
        root_2 = C / q
    lo_root = np.fmin(root_1, root_2)
    hi_root = np.fmax(root_1, root_2)
    quad = A != 0.0
    opening_up = quad & (A > 0.0)
    # A > 0 and C <= 0: exactly one root >= 0, the larger.
    out = np.where(opening_up, np.maximum(hi_root, 0.0), out)
    # A < 0: crosses upward at the first positive root when the roots are real and positive.
    down = quad & (A < 0.0) & (disc >= 0.0) & (hi_root > 0.0)
    out = np.where(down, np.where(lo_root > 0.0, lo_root, hi_root), out)
    linear = ~quad & (B > 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(linear, -C / B, out)
    # C == 0: tight at rest; feasible beyond 0 only if the slope there is negative.
    tight = C == 0.0
    out = np.where(tight & (B > 0.0), 0.0, out)
    out = np.where(tight & (B == 0.0) & (A > 0.0), 0.0, out)
    out = np.where(C > 0.0, 0.0, out)
    return np.where(np.isnan(out), 0.0, out)


def maximum_velocity_curve(rows: PathRows, lines: tuple[np.ndarray, ...]) -> np.ndarray:
    """Largest b (N+1,) at each point with a non-empty sddot interval, from b = 0 upward."""
    moving = np.isfinite(lines[0])
    # pairs (lower j, upper m): (lp_j - up_m) + (lq_j - uq_m) b + (lr_j - ur_m) sqrt(b) <= 0
    b_pairs = kernels.pairwise_speed_limit(
        *(np.ascontiguousarray(x, dtype=float) for x in lines))
    # rows with alpha = 0: lo + kappa sqrt(b) <= beta b <= hi - kappa sqrt(b)
    still = ~moving
    b_still = np.full(rows.s.shape, INF)
    if np.any(still):
        for sign, bound in ((1.0, rows.hi), (-1.0, -rows.lo)):
            side = still & np.isfinite(bound)  # an infinite side (inactive row) bounds nothing
            Ab = np.where(side, sign * rows.beta, 0.0)
            Bb = np.where(side, rows.kappa, 0.0)
            Cb = np.where(side, -bound, -1.0)
            xb = _first_positive_crossing(Ab, Bb, Cb)
            b_still = np.minimum(b_still, np.min(xb, axis=1) ** 2)
    return np.minimum(np.minimum(b_pairs, b_still), rows.b_max)


def backward_pass(rows: PathRows, lines: tuple[np.ndarray, ...], mvc: np.ndarray,
                  b_end: float) -> np.ndarray:
    """Controllable b_max at each grid point (N+1,): the end is reachable from below it.

    At point k, each lower bound line p + q b + r sqrt(b) must not exceed the deceleration
    that still lands under K[k+1]: (K[k+1] - b) / (2 ds). That is a quadratic in sqrt(b)
    opening upward, whose positive root bounds b. Lines that cannot bind even for
    K[k+1] = 0 are dropped first (vectorised); the sequential sweep is compiled
    (:func:`ctc.topp.kernels.backward_sweep`).
    """
    s = rows.s
    lp, lq, lr = lines[0], lines[1], lines[2]
    N = s.size - 1
    if b_end > mvc[N] * (1 + 1e-9) + 1e-12:
        raise RetimingInfeasibleError(
            f"the end path speed^2 {b_end:.6g} exceeds the limit {mvc[N]:.6g} there", s[N])
    inv2d = 1.0 / (2.0 * np.diff(s))
    A = lq[:-1] + inv2d[:, None]
    lr_k, lp_k = np.ascontiguousarray(lr[:-1]), np.ascontiguousarray(lp[:-1])
    mvc = np.ascontiguousarray(mvc, dtype=float)
    # a line that allows mvc[k] even when stopping dead at k+1 never binds
    binding = kernels.binding_lower_lines(A, lr_k, lp_k, mvc)
    return kernels.backward_sweep(A, lr_k, lp_k, binding, mvc, inv2d,
                                  float(min(b_end, mvc[N])))


def forward_pass(rows: PathRows, lines: tuple[np.ndarray, ...], K: np.ndarray,
                 b_start: float) -> tuple[np.ndarray, np.ndarray]:
    """Greedy largest path acceleration inside the controllable set: (b (N+1,), sdd (N,)).

    Each interval's acceleration also respects every row at the interval's far end, where
    b has grown to b + 2 ds sddot (exact in y = sqrt(b_next): each row is a quadratic in y),
    so acceleration phases do not overshoot between grid points, e.g. under the derated
    bound, which tightens as the speed grows. On the controllable boundary or the maximum
    velocity curve the interval shrinks to a point and rounding can put the step just below
    the lower bound; it is never put past it. The sweep is compiled
    (:func:`ctc.topp.kernels.forward_sweep`). Raises RetimingInfeasibleError where even the
    largest allowed acceleration is below the lower bound.
    """
    s = rows.s
    N = s.size - 1
    if b_start > K[0] * (1 + 1e-9) + 1e-12:
        raise RetimingInfeasibleError(
            f"the start path speed^2 {b_start:.6g} exceeds the controllable {K[0]:.6g}", s[0])
    delta = np.diff(s)
    up, uq, ur, lp, lq, lr, alpha, beta, lo, hi, kappa = (
        np.ascontiguousarray(x, dtype=float) for x in (
            *lines[3:], *lines[:3], rows.alpha, rows.beta, rows.lo, rows.hi, rows.kappa))
    b_arr, sdd_arr = kernels.forward_sweep(up, uq, ur, lp, lq, lr, alpha, beta, lo, hi, kappa,
                                           delta, np.ascontiguousarray(K, dtype=float),
                                           float(b_start))
    if b_arr[N] > K[N]:
        # rounding in b + 2 ds a can leave the end a hair above its target (e.g. 2e-16
        # instead of rest); land exactly, keeping the last interval's acceleration consistent
        b_arr[N] = K[N]
        sdd_arr[N - 1] = (b_arr[N] - b_arr[N - 1]) / (2.0 * delta[N - 1])
    _check_lower_bounds(rows, lines, b_arr, sdd_arr)
    return b_arr, sdd_arr


def _check_lower_bounds(rows: PathRows, lines: tuple[np.ndarray, ...], b: np.ndarray,
                        sdd: np.ndarray) -> None:
    """Every chosen acceleration must respect its lower bound at its grid point."""
    lp, lq, lr = lines[0], lines[1], lines[2]
    bk = b[:-1, None]
    lower = np.max(np.where(np.isfinite(lp[:-1]), lp[:-1] + lq[:-1] * bk
                            + lr[:-1] * np.sqrt(bk), -INF), axis=1)
    short = sdd < lower - 1e-9 * np.maximum(1.0, np.abs(lower))
    if np.any(short):
        k = int(np.flatnonzero(short)[0])
        raise RetimingInfeasibleError(
            f"no feasible path acceleration at s = {rows.s[k]:.6g} (needs >= "
            f"{lower[k]:.6g}, allowed <= {sdd[k]:.6g})", rows.s[k])


def grid_times(s: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Arrival times (N+1,) [s] with constant path acceleration on each interval."""
    root = np.sqrt(np.maximum(b, 0.0))
    speed_sum = root[:-1] + root[1:]
    if np.any(speed_sum <= 0.0):
        k = int(np.flatnonzero(speed_sum <= 0.0)[0])
        raise RetimingInfeasibleError(f"the path speed is zero on [{s[k]:.6g}, {s[k + 1]:.6g}]",
                                 s[k])
    return np.concatenate([[0.0], np.cumsum(2.0 * np.diff(s) / speed_sum)])


def time_optimal_grid(rows: PathRows, b_start: float = 0.0, b_end: float = 0.0,
                      mvc_cap: np.ndarray | None = None) -> TimeOptimalLaw:
    """The time-optimal time law on the rows' grid (raises RetimingInfeasibleError)."""
    lines = bound_lines(rows)
    mvc = maximum_velocity_curve(rows, lines)
    if mvc_cap is not None:
        mvc = np.minimum(mvc, mvc_cap)
    interior = mvc[1:-1]
    if interior.size and np.any(interior <= 0.0):
        k = int(np.flatnonzero(interior <= 0.0)[0]) + 1
        raise RetimingInfeasibleError(f"the limits leave no speed at s = {rows.s[k]:.6g}",
                                 rows.s[k])
    K = backward_pass(rows, lines, mvc, b_end)
    b, sdd = forward_pass(rows, lines, K, b_start)
    return TimeOptimalLaw(rows.s, b, sdd, grid_times(rows.s, b), K, mvc)
