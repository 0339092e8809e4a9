"""Compiled kernels of the adaptive scaling filter's per-cycle step (Eq. 15).

:func:`adaptation_objective` is J(theta) and its analytic gradient over the horizon, the
same arithmetic as :meth:`ThetaAdaptation.objective_reference
<ctc.online.scaling_filter.adaptation.ThetaAdaptation.objective_reference>` (numpy), in one
loop without (H, n) temporaries; :func:`adaptation_descent` runs the projected gradient
steps of one cycle with it. The controllable set itself is the compiled backward sweep of
:mod:`ctc.topp.kernels`.
"""

from __future__ import annotations

import math

import numpy as np

from ctc.core.jit import kernel
from ctc.core.kernels import bisect_right, evaluate_kernel


@kernel
def adaptation_objective(r: float, w: float, rate: float, dt: float, k: np.ndarray,
                         v: np.ndarray, a: np.ndarray, cap: np.ndarray,
                         acceleration: np.ndarray, velocity: np.ndarray,
                         derating: np.ndarray, has_derating: bool, weights: np.ndarray,
                         rate_max: float, bandwidth: float) -> tuple[float, float, float]:
    """(J, dJ/dr, dJ/dw) at theta = (r, w) from ``rate``, horizon cycles k (H,), reference
    q_ref', q_ref'' (H, n) and controllable b (H,) there, under the limits (n,) in force.

    ``weights`` = (violation, capacity, progress, bandwidth) weights of J.
    """
    H, n = v.shape
    rho = math.exp(-w * dt)
    gain = (1.0 - rho) / dt
    wv = weights[0] / (H * n)
    wc = weights[1] / H
    cost_rows, cost_cap = 0.0, 0.0
    g_r, g_w = 0.0, 0.0
    for h in range(H):
        rk = rho ** k[h]
        sd = r + (rate - r) * rk
        sdd = (r - rate) * gain * rk
        x = max(sd, 0.0)
        speed = 0.0
        if has_derating:
            for j in range(n):
                speed += v[h, j] * v[h, j]
            speed = math.sqrt(speed)
        d_sdd, d_x_a, d_x_s, d_x_k = 0.0, 0.0, 0.0, 0.0
        for j in range(n):
            inv_a = 1.0 / acceleration[j]
            aA, vA = a[h, j] * inv_a, v[h, j] * inv_a
            sv = abs(v[h, j]) * (1.0 / velocity[j])
            value = aA * (x * x) + vA * sdd
            kap = (derating[j] * inv_a) * speed if has_derating else 0.0
            kx = kap * x
            up = max(value + kx - 1.0, 0.0)
            dn = max(kx - value - 1.0, 0.0)
            sp = max(sv * x - 1.0, 0.0)
            cost_rows += up * up + dn * dn + sp * sp
            d_value = 2.0 * wv * (up - dn)
            d_sdd += d_value * vA
            d_x_a += d_value * aA
            d_x_s += sp * sv
            d_x_k += (up + dn) * kap
        over = max(sd - math.sqrt(max(cap[h], 0.0)), 0.0)
        cost_cap += over * over
        d_x = 2.0 * x * d_x_a + 2.0 * wv * d_x_s
        if has_derating:
            d_x = d_x + 2.0 * wv * d_x_k
        d_sd = (d_x if sd > 0.0 else 0.0) + 2.0 * wc * over
        g_r += d_sd * (1.0 - rk) + d_sdd * (gain * rk)
        g_w += d_sd * (-(rate - r) * dt * k[h] * rk) \
            + d_sdd * (-(r - rate) * rk * (k[h] * (1.0 - rho) - rho))
    cost = wv * cost_rows + wc * cost_cap
    cost += weights[2] * (rate_max - r) ** 2 + weights[3] * ((w - bandwidth) / bandwidth) ** 2
    g_r -= 2.0 * weights[2] * (rate_max - r)
    g_w += 2.0 * weights[3] * (w - bandwidth) / (bandwidth * bandwidth)
    return cost, g_r, g_w


@kernel
def adaptation_descent(theta: np.ndarray, steps: int, step_size: np.ndarray,
                       lower: np.ndarray, upper: np.ndarray, rate: float, dt: float,
                       k: np.ndarray, v: np.ndarray, a: np.ndarray, cap: np.ndarray,
                       acceleration: np.ndarray, velocity: np.ndarray,
                       derating: np.ndarray, has_derating: bool, weights: np.ndarray,
                       rate_max: float, bandwidth: float) -> tuple[float, float, float]:
    """``steps`` projected gradient steps of Eq. 15 from ``theta``: (new r, new w, J
    before). Floats only: returning an array would box it through numba's pickler,
    tens of microseconds of every control cycle."""
    r, w = theta[0], theta[1]
    first = np.nan
    for m in range(steps):
        cost, g_r, g_w = adaptation_objective(r, w, rate, dt, k, v, a, cap,
                                              acceleration, velocity, derating,
                                              has_derating, weights, rate_max, bandwidth)
        if m == 0:
            first = cost
        r = min(max(r - step_size[0] * g_r, lower[0]), upper[0])
        w = min(max(w - step_size[1] * g_w, lower[1]), upper[1])
    return r, w, first


@kernel
def _interp(x: float, xp: np.ndarray, fp: np.ndarray) -> float:
    """``np.interp(x, xp, fp)`` at one point, with numpy's arithmetic (and its NaN rule)."""
    last = xp.size - 1
    if x < xp[0]:
        return fp[0]
    if x > xp[last]:
        return fp[last]
    if x == xp[last]:
        return fp[last]
    j = bisect_right(xp, x) - 1  # xp[j] <= x < xp[j + 1]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    value = slope * (x - xp[j]) + fp[j]
    if math.isnan(value):
        value = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(value) and fp[j] == fp[j + 1]:
            value = fp[j]
    return value


@kernel
def horizon_cycle(sigma: float, rate: float, offsets: np.ndarray, breaks: np.ndarray,
                  coefficients: np.ndarray, out: np.ndarray, steady: bool,
                  capacity: tuple, theta: np.ndarray, steps: int, step_size: np.ndarray,
                  lower: np.ndarray, upper: np.ndarray, dt: float, k: np.ndarray,
                  acceleration: np.ndarray, velocity: np.ndarray, derating: np.ndarray,
                  has_derating: bool, weights: np.ndarray, rate_max: float,
                  bandwidth: float) -> tuple[float, float, float, float]:
    """The reference where the current rate takes it and Eq. 15's step, in one call: q_ref,
    q_ref', q_ref'' at sigma + rate ``offsets`` (K,) (clamped to the reference) into ``out``
    (K, 3n) from its breaks and stacked coefficients; unless ``steady``, the controllable b
    at the horizon points (K - 2,) from ``capacity`` (the clip's view of the set:
    uniform b, or grid s and set b, lifted) and :func:`adaptation_descent` there. Returns
    (new r, new w, J before, H(s)'s path acceleration from ``rate`` at the new theta);
    at ``steady``, theta kept, J = 0 and no path acceleration."""
    start, end = breaks[0], breaks[-1]
    K = offsets.size
    points = np.empty(K)
    for i in range(K):
        p = min(sigma + rate * offsets[i], end)
        points[i] = min(max(p, start), end)
    out[:, :] = evaluate_kernel(breaks, coefficients, points, 0)
    if steady:
        return theta[0], theta[1], 0.0, 0.0
    uniform, grid_s, cap_b, _, _, _, lifted = capacity
    H = K - 2
    cap = np.empty(H)
    for h in range(H):
        if grid_s.size == 0:
            cap[h] = uniform
        else:
            value = _interp(points[2 + h], grid_s, cap_b)
            cap[h] = max(value, 1.0) if lifted else value
    n = out.shape[1] // 3
    v = np.ascontiguousarray(out[2:, n:2 * n])
    a = np.ascontiguousarray(out[2:, 2 * n:])
    r, w, first = adaptation_descent(theta, steps, step_size, lower, upper, rate, dt, k, v,
                                     a, cap, acceleration, velocity, derating,
                                     has_derating, weights, rate_max, bandwidth)
    return r, w, first, (r - rate) * (1.0 - math.exp(-w * dt)) / dt


def warm_up() -> None:
    """Compile the adaptation kernels on a two-point horizon, and the horizon cycle with a
    uniform and a grid set, steady or not."""
    ones, two = np.ones(6), np.ones(2)
    breaks = np.array([0.0, 1.0])
    coefficients = np.ones((1, 3, 18))
    grid = np.array([0.0, 0.5, 1.0])
    for capacity in ((1.0, np.zeros(0), np.zeros(0), np.zeros((0, 6)), np.zeros((0, 6)),
                      ones, True),
                     (0.0, grid, np.ones(3), np.ones((3, 6)), np.ones((3, 6)), ones, False)):
        for steady in (False, True):
            horizon_cycle(0.1, 0.9, np.array([0.0, 0.002, 0.004, 0.008]), breaks,
                          coefficients, np.empty((4, 18)), steady, capacity,
                          np.array([1.0, 20.0]), 1, np.array([0.1, 1.0]), np.zeros(2),
                          np.array([1.0, 50.0]), 0.002, two, ones, ones, ones, True,
                          np.ones(4), 1.0, 20.0)
    ones_ro = np.ones(6)
    ones_ro.flags.writeable = False
    for limits in (ones, ones_ro):
        adaptation_descent(np.array([1.0, 20.0]), 2, np.array([0.1, 1.0]), np.zeros(2),
                           np.array([1.0, 50.0]), 0.9, 0.002, two, np.ones((2, 6)),
                           np.ones((2, 6)), two, limits, limits, limits, True,
                           np.ones(4), 1.0, 20.0)
