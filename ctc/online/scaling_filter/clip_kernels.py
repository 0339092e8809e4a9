"""Compiled per-cycle clip of the adaptive scaling filter: the Eq. 14 interval of the paper
at the current setpoint, narrowed at the cycle's far end, the velocity and controllable-set
cap and the path acceleration chosen under them, in one call.

:func:`clip_cycle` is :meth:`RateClipper.clip_reference
<ctc.online.scaling_filter.clipping.RateClipper.clip_reference>` (the plain Python/numpy
reference it is tested against) for the filter under its real limits (lambda = 1): the
rows of :class:`~ctc.online.scaling_filter.rows.PointRowBuilder` (the torque rows' m, c, g
from the compiled Newton-Euler recursion of :mod:`ctc.topp.newton_euler_kernels`, Drake's
to rounding), :func:`~ctc.online.scaling_filter.rows.rate_interval`, the far-end rows, the
rate cap with the backward pass's own step between grid points
(:meth:`~ctc.online.scaling_filter.capacity.BackwardPass.reach`) and the next setpoint's
velocity limits. The one branch it leaves to the reference is a rate that no admissible
motion brings back into the set (the excess path's backward passes), or one above the set
whose set without the margin is not computed yet: it then returns :data:`TO_REFERENCE`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ctc.core.jit import inline_kernel, kernel
from ctc.core.kernels import bisect_right, segment_of
from ctc.online.scaling_filter.kernels import horizon_cycle
from ctc.topp.newton_euler_kernels import path_coefficients_kernel

ALPHA_EPS = 1e-12  # ctc.topp.retiming.ALPHA_EPS: rows with |alpha| below it bind nothing
BIG_B = 1e8  # ctc.online.scaling_filter.capacity.BIG_B
NOMINAL, CLIPPED, BRAKING_AT_LIMIT, UNFOLLOWABLE = 0, 1, 2, 3  # FilterStatus, in order
TO_REFERENCE = -1  # the reference decides this cycle


@inline_kernel
def _point_rows(q: np.ndarray, v: np.ndarray, a: np.ndarray, acc: np.ndarray,
                velocity: np.ndarray, derating: np.ndarray, has_derating: bool,
                velocity_tolerance: float, torque: np.ndarray, ne: tuple,
                rows: np.ndarray) -> float:
    """Rows (alpha, beta, lo, hi, kappa) into ``rows`` (5, R) at (q, v, a) under ``acc``
    (n,); returns b_max. R = n without torque (``torque`` empty), 2n with it."""
    n = v.shape[0]
    kappa = 0.0
    if has_derating:
        total = 0.0
        for j in range(n):
            total += v[j] * v[j]
        kappa = math.sqrt(total)
    top = 0.0
    for j in range(n):
        top = max(top, abs(v[j]))
    b_max = math.inf
    if top > ALPHA_EPS:
        least = math.inf
        for j in range(n):
            least = min(least, (velocity[j] + velocity_tolerance) / abs(v[j]))
        b_max = least * least
    for j in range(n):
        rows[0, j] = v[j]
        rows[1, j] = a[j]
        rows[2, j] = -acc[j]
        rows[3, j] = acc[j]
        rows[4, j] = derating[j] * kappa if has_derating else 0.0
    if torque.size == 0:
        return b_max
    ca, sa, p, com, mass, inertia, payload_kg, payload_r, gravity = ne
    m = np.empty((1, n))
    c = np.empty((1, n))
    g = np.empty((1, n))
    path_coefficients_kernel(q.reshape(1, n), v.reshape(1, n), a.reshape(1, n), ca, sa, p,
                             com, mass, inertia, payload_kg, payload_r, gravity, m, c, g)
    for j in range(n):
        rows[0, n + j] = m[0, j]
        rows[1, n + j] = c[0, j]
        rows[2, n + j] = -torque[j] - g[0, j]
        rows[3, n + j] = torque[j] - g[0, j]
        rows[4, n + j] = 0.0
    return b_max


@inline_kernel
def _rate_interval(rows: np.ndarray, b: float, slack: np.ndarray,
                   scale: np.ndarray) -> tuple[float, float, float]:
    """Eq. 14 at b: (r_lb, r_ub, still_excess), as
    :func:`ctc.online.scaling_filter.rows.rate_interval`."""
    x = math.sqrt(b) if b > 0.0 else 0.0
    lower, upper, broken = -math.inf, math.inf, -math.inf
    moving_only = True
    for r in range(rows.shape[1]):
        alpha, kap = rows[0, r], rows[4, r]
        common = rows[1, r] * b + kap * x
        low = rows[2, r] - slack[r] + 2.0 * kap * x - common
        high = rows[3, r] + slack[r] - common
        if abs(alpha) > ALPHA_EPS:
            if alpha > 0.0:
                lower, upper = max(lower, low / alpha), min(upper, high / alpha)
            else:
                lower, upper = max(lower, high / alpha), min(upper, low / alpha)
        else:
            moving_only = False
            broken = max(broken, max(low, -high) / scale[r])
    if moving_only:
        return lower, upper, 0.0
    return lower, upper, max(broken, 0.0)


@inline_kernel
def _far_end(v_next: np.ndarray, a_next: np.ndarray, acc: np.ndarray, derating: np.ndarray,
             rate: float, dt: float, tolerance: float, r_lb: float,
             r_ub: float) -> tuple[float, float]:
    """The interval narrowed by the acceleration rows at the cycle's far end, as
    :meth:`RateClipper._with_far_end` (lambda = 1)."""
    total = 0.0
    for j in range(v_next.shape[0]):
        total += v_next[j] * v_next[j]
    speed = math.sqrt(total) * rate
    b = rate * rate
    lo, hi = r_lb, r_ub
    for j in range(v_next.shape[0]):
        vi, ai = v_next[j], a_next[j]
        alpha = vi + 2.0 * ai * rate * dt
        if abs(alpha) <= ALPHA_EPS:
            continue
        room = acc[j] * 1.0 + tolerance - derating[j] * speed
        low, high = -room - ai * b, room - ai * b
        if alpha > 0.0:
            lo, hi = max(lo, low / alpha), min(hi, high / alpha)
        else:
            lo, hi = max(lo, high / alpha), min(hi, low / alpha)
    if lo <= hi:
        return lo, hi
    return r_lb, r_ub


@inline_kernel
def _moving_root(vi: float, ai: float, Ai: float, kappa: float, inv: float,
                 K_next: float) -> float:
    """:func:`ctc.online.scaling_filter.capacity._moving_row_root`."""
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


@inline_kernel
def _still_root(ai: float, Ai: float, kappa: float) -> float:
    """:func:`ctc.online.scaling_filter.capacity._still_row_root`."""
    aa = abs(ai)
    if aa > 1e-12:
        return (-kappa + math.sqrt(kappa * kappa + 4.0 * aa * Ai)) / (2.0 * aa)
    return Ai / kappa if kappa > 0.0 else math.inf


@inline_kernel
def _one_step(K_next: float, delta: float, acc: np.ndarray, v: np.ndarray, a: np.ndarray,
              derating: np.ndarray) -> float:
    """:meth:`BackwardPass._one_step`: the largest b reaching ``K_next`` ``delta`` on."""
    if delta <= 1e-12:
        return K_next
    inv = 0.5 / delta
    total = 0.0
    for j in range(v.shape[0]):
        total += v[j] * v[j]
    speed = math.sqrt(total)
    best = BIG_B
    for j in range(v.shape[0]):
        kappa = derating[j] * speed
        if abs(v[j]) > ALPHA_EPS:
            x = _moving_root(v[j], a[j], acc[j], kappa, inv, K_next)
        else:
            x = _still_root(a[j], acc[j], kappa)
        if x * x < best:
            best = x * x
    return best


@inline_kernel
def _reach(capacity: tuple, sigma: float, v: np.ndarray, a: np.ndarray,
           derating: np.ndarray) -> float:
    """The controllable b at ``sigma`` (:meth:`ControllableSet.capacity_at`): the uniform
    value, or the backward pass's step from the next grid point."""
    uniform, grid_s, cap_b, grid_v, grid_a, cap_acc, lifted = capacity
    if grid_s.size == 0:
        return uniform
    G = grid_s.size
    lo = bisect_right(grid_s, sigma)
    if lo >= G:
        value = cap_b[G - 1]
    else:
        delta = grid_s[lo] - sigma
        value = min(_one_step(cap_b[lo], delta, cap_acc, v, a, derating),
                    _one_step(cap_b[lo], delta, cap_acc, grid_v[lo], grid_a[lo], derating))
    return max(value, 1.0) if lifted else value


@inline_kernel
def _rate_cap(v_next: np.ndarray, a_next: np.ndarray, sigma_next: float, rate: float,
              dt: float, velocity: np.ndarray, capacity: tuple, rate_cap_b: float,
              derating: np.ndarray) -> float:
    """:meth:`RateClipper._rate_cap`: the largest sigma_ddot keeping the next rate inside
    the velocity limits and the controllable set at the next point."""
    b_vel = math.inf
    for j in range(v_next.shape[0]):
        av = abs(v_next[j])
        if av > ALPHA_EPS:
            b_vel = min(b_vel, (velocity[j] / av) ** 2)
    cap = min(_reach(capacity, sigma_next, v_next, a_next, derating), b_vel, rate_cap_b)
    return (math.sqrt(cap) - rate) / dt


@inline_kernel
def _velocity_at(breaks: np.ndarray, coefficients: np.ndarray, t: float,
                 out: np.ndarray) -> None:
    """q_ref' (n,) at ``t`` (clamped to the domain) from the stacked (q, q', q'')
    coefficients (M, K1, 3n) of :class:`PiecewiseEvaluator` (Horner)."""
    t = min(max(t, breaks[0]), breaks[-1])
    m = segment_of(breaks, t)
    local = t - breaks[m]
    n = out.shape[0]
    top = coefficients.shape[1] - 1
    for d in range(n):
        out[d] = coefficients[m, top, n + d]
    for j in range(top - 1, -1, -1):
        for d in range(n):
            out[d] = out[d] * local + coefficients[m, j, n + d]


@inline_kernel
def _keep_next_velocity(breaks: np.ndarray, coefficients: np.ndarray, sigma: float,
                        rate: float, dt: float, velocity: np.ndarray, sdd: float) -> float:
    """:meth:`RateClipper._keep_next_velocity`: ``sdd`` lowered if the next setpoint,
    where sigma really lands, would pass a velocity limit."""
    landing = min(sigma + rate * dt + 0.5 * sdd * dt * dt, breaks[-1])
    v = np.empty(velocity.shape[0])
    _velocity_at(breaks, coefficients, landing, v)
    top = 0.0
    for j in range(v.shape[0]):
        top = max(top, abs(v[j]))
    if top <= ALPHA_EPS:
        return sdd
    rate_max = math.inf
    for j in range(v.shape[0]):
        av = abs(v[j])
        if av > ALPHA_EPS:
            rate_max = min(rate_max, velocity[j] / max(av, 1e-300))
    if rate + sdd * dt <= rate_max:
        return sdd
    return (rate_max - rate) / dt


@inline_kernel
def _least_excess_rate(rows: np.ndarray, b: float, scale: np.ndarray) -> float:
    """:func:`ctc.online.scaling_filter.rows.least_excess_rate`: the sigma_ddot with the
    smallest worst normalised row excess at b (the crossing of a rising and a falling
    line with the least worst value, the first such in the reference's order)."""
    x = math.sqrt(max(b, 0.0))
    R = rows.shape[1]
    count = 0
    for r in range(R):
        if abs(rows[0, r]) > ALPHA_EPS:
            count += 1
    if count == 0:
        return 0.0
    slope = np.empty(2 * count)
    offset = np.empty(2 * count)
    k = 0
    for r in range(R):
        if abs(rows[0, r]) > ALPHA_EPS:
            al, be, lo, hi, ka, sc = rows[0, r], rows[1, r], rows[2, r], rows[3, r], \
                rows[4, r], scale[r]
            slope[k] = al / sc
            offset[k] = (be * b + ka * x - hi) / sc
            slope[count + k] = -al / sc
            offset[count + k] = (lo + ka * x - be * b) / sc
            k += 1
    best, best_worst = 0.0, math.inf
    first = True
    for i in range(2 * count):
        if not slope[i] > 0.0:
            continue
        for f in range(2 * count):
            if not slope[f] < 0.0:
                continue
            cross = (offset[f] - offset[i]) / (slope[i] - slope[f])
            worst = -math.inf
            for line in range(2 * count):
                worst = max(worst, slope[line] * cross + offset[line])
            if first or worst < best_worst:
                best, best_worst, first = cross, worst, False
    return best


@inline_kernel
def _row_excess(rows: np.ndarray, b: float, sdd: float, b_max: float,
                scale: np.ndarray) -> float:
    """:func:`ctc.online.scaling_filter.rows.row_excess` at (b, sigma_ddot)."""
    x = math.sqrt(max(b, 0.0))
    worst = -math.inf
    for r in range(rows.shape[1]):
        value = rows[0, r] * sdd + rows[1, r] * b
        over = max(value + rows[4, r] * x - rows[3, r], rows[2, r] + rows[4, r] * x - value)
        worst = max(worst, over / scale[r])
    if math.isfinite(b_max) and b > b_max:
        worst = max(worst, math.sqrt(b / b_max) - 1.0)
    return max(worst, 0.0)


@kernel
def clip_cycle(sigma: float, rate: float, dt: float, q: np.ndarray, v: np.ndarray,
               a: np.ndarray, sigma_next: float, v_next: np.ndarray, a_next: np.ndarray,
               nominal: float, steady: bool, acc: np.ndarray, velocity: np.ndarray,
               static: tuple, capacity: tuple, rate_cap_b: float, braking_pending: bool,
               full: tuple, has_full: bool, breaks: np.ndarray, coefficients: np.ndarray,
               ) -> tuple[float, int, float, float, float]:
    """(sigma_ddot, status, r_lb, r_ub, excess) of one cycle under the real limits in
    force (``acc``, ``velocity`` (n,)); status :data:`TO_REFERENCE` when the reference
    must decide (a rate above the set, no exact set on its way).

    The cycle: reference time ``sigma``, ``rate``, period ``dt``; q_ref, q_ref', q_ref''
    (n,) at sigma and q_ref', q_ref'' (n,) at ``sigma_next``; H(s)'s ``nominal`` path
    acceleration; ``steady``: the planned motion at rate 1 under limits that keep it.
    ``static``: (derating (n,), has_derating, velocity tolerance, slack (R,), torque
    limits (n,) or empty, row scale (R,) or empty (the rated accelerations in force),
    acceleration slack, Newton-Euler constants); ``capacity``: (uniform b, grid s (G,) or
    empty, set b (G,), grid q_ref' and q_ref'' (G, n), its accelerations (n,), lifted);
    ``braking_pending``: the set is deferred with an exact one on its way; ``full``: the set
    without the margin as ``capacity`` (when ``has_full``; else the reference computes it);
    the reference's breaks and stacked coefficients for the next setpoint's velocity.
    """
    derating, has_derating, velocity_tolerance, slack, torque, row_scale, acc_slack, ne = \
        static
    n = v.shape[0]
    R = n if torque.size == 0 else 2 * n
    rows = np.empty((5, R))
    b_max = _point_rows(q, v, a, acc, velocity, derating, has_derating, velocity_tolerance,
                        torque, ne, rows)
    scale = acc if torque.size == 0 else row_scale
    b = rate * rate
    floor = -rate / dt
    r_lb0, r_ub0, still = _rate_interval(rows, b, slack, scale)
    r_lb, r_ub = r_lb0, r_ub0
    if r_lb <= r_ub and not (steady and r_lb <= 0.0 <= r_ub):
        r_lb, r_ub = _far_end(v_next, a_next, acc, derating, rate, dt, acc_slack, r_lb, r_ub)
    cap_hi = _rate_cap(v_next, a_next, sigma_next, rate, dt, velocity, capacity, rate_cap_b,
                       derating)
    lower, upper = r_lb, r_ub
    if r_lb > r_ub or still > 0.0 or b > b_max:
        if r_lb > r_ub:
            sdd = _least_excess_rate(rows, b, scale)
        else:
            sdd = min(max(nominal, r_lb), min(r_ub, cap_hi))
        sdd, status = max(sdd, floor), UNFOLLOWABLE
    else:
        low, high = max(r_lb, floor), min(r_ub, cap_hi)
        if low <= high:
            sdd = min(max(nominal, low), high)
            status = NOMINAL if sdd == nominal else CLIPPED
        elif r_ub < floor:
            sdd, status = floor, UNFOLLOWABLE
        elif braking_pending or (has_full and (rate + low * dt) ** 2
                                 <= _reach(full, sigma_next, v_next, a_next, derating)):
            # brake at the limit while the exact set is computed off the control path, or
            # when that still reaches the set without the margin
            sdd, status, lower, upper = low, BRAKING_AT_LIMIT, r_lb0, r_ub0
        else:  # no admissible motion reaches the end: the excess path
            return math.nan, TO_REFERENCE, math.nan, math.nan, math.nan
    if status != UNFOLLOWABLE and not (steady and sdd <= 0.0):
        capped = _keep_next_velocity(breaks, coefficients, sigma, rate, dt, velocity, sdd)
        if capped < sdd:
            sdd = max(capped, lower)  # never past this setpoint's rows
    excess = _row_excess(rows, b, sdd, b_max, scale) if status == UNFOLLOWABLE else 0.0
    return sdd, status, lower, upper, excess


@kernel
def filter_cycle(sigma: float, rate: float, offsets: np.ndarray, breaks: np.ndarray,
                 coefficients: np.ndarray, values: np.ndarray, steady: bool,
                 cap_uniform: float, cap_s: np.ndarray, cap_b: np.ndarray, cap_v: np.ndarray,
                 cap_a: np.ndarray, cap_acc: np.ndarray, cap_lifted: bool,
                 theta: np.ndarray, steps: int, step_size: np.ndarray, lower: np.ndarray,
                 upper: np.ndarray, dt: float, k: np.ndarray, derating: np.ndarray,
                 has_derating: bool, weights: np.ndarray, rate_max: float, bandwidth: float,
                 acc: np.ndarray, velocity: np.ndarray,
                 velocity_tolerance: float, slack: np.ndarray, torque: np.ndarray,
                 row_scale: np.ndarray, acc_slack: float, ne_ca: np.ndarray,
                 ne_sa: np.ndarray, ne_p: np.ndarray, ne_com: np.ndarray,
                 ne_mass: np.ndarray, ne_inertia: np.ndarray, ne_payload_kg: float,
                 ne_payload_r: np.ndarray, ne_gravity: float,
                 rate_cap_b: float, braking_pending: bool,
                 full_uniform: float, full_s: np.ndarray, full_b: np.ndarray,
                 full_v: np.ndarray, full_a: np.ndarray, full_acc: np.ndarray,
                 full_lifted: bool, has_full: bool,
                 setpoint: np.ndarray) -> tuple[float, float, float, float, float, int,
                                                float, float, float]:
    """One whole cycle of the filter under its real limits: :func:`horizon_cycle
    <ctc.online.scaling_filter.kernels.horizon_cycle>` (the reference at sigma + rate
    ``offsets`` into ``values`` (K, 3n), Eq. 15's step from ``theta`` ..
    ``bandwidth``), then :func:`clip_cycle` at the cycle so built, and the setpoint q, qd,
    qdd into ``setpoint`` (3, n). The tuples of :func:`clip_cycle` come flat (``cap_*``:
    its ``capacity``, ``velocity_tolerance`` .. ``ne_gravity`` with ``derating`` and
    ``has_derating``: its ``static``, ``full_*``: its ``full``): numba types a flat array
    argument in C, a tuple's members in Python, every cycle. Returns (r, w, J, H(s)'s
    proposal, sigma_ddot, status, r_lb, r_ub, excess); status :data:`TO_REFERENCE` leaves
    the clip (and ``setpoint``) to the reference."""
    capacity = (cap_uniform, cap_s, cap_b, cap_v, cap_a, cap_acc, cap_lifted)
    r, w, cost, nominal = horizon_cycle(sigma, rate, offsets, breaks, coefficients, values,
                                        steady, capacity, theta, steps, step_size, lower,
                                        upper, dt, k, acc, velocity, derating, has_derating,
                                        weights, rate_max, bandwidth)
    static = (derating, has_derating, velocity_tolerance, slack, torque, row_scale,
              acc_slack, (ne_ca, ne_sa, ne_p, ne_com, ne_mass, ne_inertia, ne_payload_kg,
                          ne_payload_r, ne_gravity))
    full = (full_uniform, full_s, full_b, full_v, full_a, full_acc, full_lifted)
    n = values.shape[1] // 3
    sigma_next = min(sigma + rate * offsets[1], breaks[-1])
    q, v, a = values[0, :n], values[0, n:2 * n], values[0, 2 * n:]
    sdd, code, r_lb, r_ub, excess = clip_cycle(
        sigma, rate, dt, q, v, a, sigma_next, values[1, n:2 * n], values[1, 2 * n:], nominal,
        steady, acc, velocity, static, capacity, rate_cap_b, braking_pending, full, has_full,
        breaks, coefficients)
    if code != TO_REFERENCE:
        b = rate * rate
        for j in range(n):
            setpoint[0, j] = q[j]
            setpoint[1, j] = v[j] * rate
            setpoint[2, j] = a[j] * b + v[j] * sdd
    return r, w, cost, nominal, sdd, code, r_lb, r_ub, excess


def warm_up() -> None:
    """Compile the clip on a tiny kinematic and a torque case, uniform and grid sets."""
    from ur5e.newton_euler import link_arrays

    n = 6
    ones = np.ones(n)
    ne = (*link_arrays(), 1.0, np.zeros(3), 9.81)
    breaks = np.array([0.0, 1.0])
    coefficients = np.zeros((1, 2, 3 * n))
    coefficients[0, 1, :n] = 1.0
    coefficients[0, 0, n:2 * n] = 1.0
    grid = np.array([0.0, 0.5, 1.0])
    capacities = ((1.0, np.zeros(0), np.zeros(0), np.zeros((0, n)), np.zeros((0, n)), ones,
                   True),
                  (1.0, grid, np.full(3, 2.0), np.ones((3, n)), np.zeros((3, n)), ones, False))
    for torque in (np.zeros(0), 100.0 * ones):
        R = n if torque.size == 0 else 2 * n
        static = (0.1 * ones, True, 1e-9, np.full(R, 1e-9), torque,
                  np.ones(R) if torque.size else np.zeros(0), 1e-9, ne)
        for capacity in capacities:
            clip_cycle(0.2, 0.9, 0.002, 0.1 * ones, ones, 0.5 * ones, 0.2018, ones,
                       0.5 * ones, 0.0, False, 3.0 * ones, 3.0 * ones, static, capacity, 1.0,
                       False, capacity, True, breaks, coefficients)
            adaptation = (np.array([1.0, 20.0]), 1, np.array([0.1, 1.0]), np.zeros(2),
                          np.array([1.0, 50.0]), 0.002, np.ones(2), 0.1 * ones, True,
                          np.ones(4), 1.0, 20.0)
            for steady in (False, True):
                arguments: tuple[Any, ...] = (
                    0.2, 0.9, np.array([0.0, 0.002, 0.004, 0.008]), breaks, coefficients,
                    np.empty((4, 3 * n)), steady, *capacity, *adaptation, 3.0 * ones,
                    3.0 * ones, *static[2:7], *static[7], 1.0, False, *capacity, True,
                    np.empty((3, n)))
                filter_cycle(*arguments)


__all__ = ["TO_REFERENCE", "clip_cycle", "filter_cycle", "warm_up"]
