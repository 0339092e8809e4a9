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


def warm_up() -> None:
    """Compile the adaptation kernels on a two-point horizon."""
    ones, two = np.ones(6), np.ones(2)
    ones_ro = np.ones(6)
    ones_ro.flags.writeable = False
    for limits in (ones, ones_ro):
        adaptation_descent(np.array([1.0, 20.0]), 2, np.array([0.1, 1.0]), np.zeros(2),
                           np.array([1.0, 50.0]), 0.9, 0.002, two, np.ones((2, 6)),
                           np.ones((2, 6)), two, limits, limits, limits, True,
                           np.ones(4), 1.0, 20.0)
