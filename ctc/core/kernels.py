"""Compiled kernels of piecewise polynomial evaluation (:mod:`ctc.core.polynomial`).

:func:`evaluate_kernel` is :func:`ctc.core.polynomial.evaluate_reference` (segment search,
derivative coefficients, Horner) in one loop without temporaries; :func:`speed_kernel` is
the norm of the first derivative, the integrand of the arc length. Derivative coefficients
are formed with the same products, in the same order, as
:func:`ctc.core.polynomial.derivative_coefficients`, so the values agree to rounding.
"""

from __future__ import annotations

import math

import numpy as np

from ctc.core.jit import inline_kernel, kernel


@inline_kernel
def bisect_right(xs: np.ndarray, x: float) -> int:
    """How many of the sorted ``xs`` are <= x (``bisect.bisect_right``)."""
    lo, hi = 0, xs.size
    while lo < hi:
        mid = (lo + hi) // 2
        if xs[mid] <= x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@inline_kernel
def segment_of(breaks: np.ndarray, x: float) -> int:
    """searchsorted(breaks, x, 'right') - 1, clipped to [0, M-1]."""
    return min(max(bisect_right(breaks, x) - 1, 0), breaks.size - 2)


@inline_kernel
def _coefficient(c: np.ndarray, m: int, j: int, d: int, order: int) -> float:
    """Coefficient j of the ``order``-th derivative of segment m, channel d: one derivative
    pass at a time, (((c_(j+o) (j+o)) (j+o-1)) ... (j+1)), as the reference forms it."""
    coefficient = c[m, j + order, d]
    for p in range(order):
        coefficient = coefficient * float(j + order - p)
    return coefficient


@inline_kernel
def _horner_into(c: np.ndarray, m: int, order: int, local: float, out: np.ndarray) -> None:
    """out (n,) = d^order/dx^order of segment m at local coordinate ``local`` (Horner)."""
    n = c.shape[2]
    top = c.shape[1] - 1 - order
    if top < 0:
        out[:] = 0.0
        return
    for d in range(n):
        out[d] = _coefficient(c, m, top, d, order)
    for j in range(top - 1, -1, -1):
        for d in range(n):
            out[d] = out[d] * local + _coefficient(c, m, j, d, order)


@kernel
def evaluate_kernel(breaks: np.ndarray, c: np.ndarray, x: np.ndarray, order: int,
                    ) -> np.ndarray:
    """(K, n) values of the ``order``-th derivative at points x (K,) inside the breaks."""
    out = np.empty((x.size, c.shape[2]))
    for i in range(x.size):
        m = segment_of(breaks, x[i])
        _horner_into(c, m, order, x[i] - breaks[m], out[i])
    return out


@kernel
def speed_kernel(breaks: np.ndarray, c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(K,) norm of the first derivative at points x (K,) inside the breaks."""
    out = np.empty(x.size)
    v = np.empty(c.shape[2])
    for i in range(x.size):
        m = segment_of(breaks, x[i])
        _horner_into(c, m, 1, x[i] - breaks[m], v)
        total = 0.0
        for d in range(v.size):
            total += v[d] * v[d]
        out[i] = math.sqrt(total)
    return out


@kernel
def node_speeds_kernel(breaks: np.ndarray, c: np.ndarray, a: np.ndarray, b: np.ndarray,
                       nodes: np.ndarray) -> np.ndarray:
    """(K, J) ||q'(s)|| at the quadrature nodes of each [a_k, b_k] (nodes on [-1, 1]),
    each node clipped to the breaks: the integrand of the arc length pieces."""
    lo, hi = breaks[0], breaks[breaks.size - 1]
    out = np.empty((a.size, nodes.size))
    v = np.empty(c.shape[2])
    for k in range(a.size):
        half = 0.5 * (b[k] - a[k])
        mid = 0.5 * (a[k] + b[k])
        for j in range(nodes.size):
            x = min(max(mid + half * nodes[j], lo), hi)
            m = segment_of(breaks, x)
            _horner_into(c, m, 1, x - breaks[m], v)
            total = 0.0
            for d in range(v.size):
                total += v[d] * v[d]
            out[k, j] = math.sqrt(total)
    return out


@inline_kernel
def _arc_piece(breaks: np.ndarray, c: np.ndarray, a: float, b: float, nodes: np.ndarray,
               weights: np.ndarray, v: np.ndarray) -> float:
    """Arc length on [a, b]: Gauss quadrature of ||q'|| (nodes clipped to the breaks)."""
    lo, hi = breaks[0], breaks[breaks.size - 1]
    half = 0.5 * (b - a)
    mid = 0.5 * (a + b)
    total = 0.0
    for j in range(nodes.size):
        x = min(max(mid + half * nodes[j], lo), hi)
        m = segment_of(breaks, x)
        _horner_into(c, m, 1, x - breaks[m], v)
        square = 0.0
        for d in range(v.size):
            square += v[d] * v[d]
        total += math.sqrt(square) * weights[j]
    return half * total


@inline_kernel
def _hermite_fraction(d_sigma: float, span: float, width: float, speed_lo: float,
                      speed_hi: float) -> float:
    """s - s_lo from the cubic Hermite of s(sigma) on one table interval (the scalar form
    of ``ctc.core.path._hermite_inverse_fraction``, nan taken as 0, inf as the largest
    float, as numpy's nan_to_num does)."""
    x = d_sigma / span if span > 0.0 else 0.0
    safe = width if width > 0.0 else 1.0
    m0 = span / speed_lo / safe
    m1 = span / speed_hi / safe
    x2, x3 = x * x, x * x * x
    frac = (x3 - 2 * x2 + x) * m0 + (-2 * x3 + 3 * x2) + (x3 - x2) * m1
    if math.isnan(frac):
        frac = 0.0
    elif math.isinf(frac):
        frac = 1.7976931348623157e308 if frac > 0.0 else -1.7976931348623157e308
    return frac * width


@kernel
def arc_inverse_kernel(breaks: np.ndarray, c: np.ndarray, edges: np.ndarray,
                       cumulative: np.ndarray, edge_speed: np.ndarray, sigma: np.ndarray,
                       nodes: np.ndarray, weights: np.ndarray, tolerance: float,
                       iterations: int) -> np.ndarray:
    """(K,) path coordinates at arc lengths sigma (K,) (clipped into the table): the
    Hermite guess on each table interval, then Newton steps on all points together until
    the largest error is within ``tolerance`` (``ArcLength.s_at_reference``, step by step)."""
    K = sigma.size
    last = edges.size - 2
    idx = np.empty(K, dtype=np.int64)
    s = np.empty(K)
    error = np.empty(K)
    v = np.empty(c.shape[2])
    for i in range(K):
        k = segment_of(cumulative, sigma[i])
        k = min(max(k, 0), last)
        idx[i] = k
        lo, hi = edges[k], edges[k + 1]
        guess = lo + _hermite_fraction(sigma[i] - cumulative[k], cumulative[k + 1] - cumulative[k],
                                       hi - lo, edge_speed[k], edge_speed[k + 1])
        s[i] = min(max(guess, lo), hi)
    for _ in range(iterations):
        worst = 0.0
        for i in range(K):
            k = idx[i]
            error[i] = cumulative[k] + _arc_piece(breaks, c, edges[k], s[i], nodes, weights,
                                                  v) - sigma[i]
            worst = max(worst, abs(error[i]))
        if worst <= tolerance:
            break
        lo_b, hi_b = breaks[0], breaks[breaks.size - 1]
        for i in range(K):
            k = idx[i]
            x = min(max(s[i], lo_b), hi_b)
            m = segment_of(breaks, x)
            _horner_into(c, m, 1, x - breaks[m], v)
            square = 0.0
            for d in range(v.size):
                square += v[d] * v[d]
            speed = math.sqrt(square)
            step = error[i] / speed if speed > 0.0 else 0.0
            s[i] = min(max(s[i] - step, edges[k]), edges[k + 1])
    return s


@kernel
def arc_geometry_kernel(breaks: np.ndarray, c: np.ndarray, s: np.ndarray,
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q, dq/dsigma and d2q/dsigma2 (each (K, n)) at path coordinates s (K,): the path's
    first two derivatives L u = q', q'' turned into arc-length ones,
    q_sigma = q' / L and q_sigma_sigma = (q'' - q' (q'.q'')/L^2) / L^2."""
    K, n = s.size, c.shape[2]
    q = np.empty((K, n))
    q_sigma = np.empty((K, n))
    q_sigma_sigma = np.empty((K, n))
    d1 = np.empty(n)
    d2 = np.empty(n)
    for i in range(K):
        m = segment_of(breaks, s[i])
        local = s[i] - breaks[m]
        _horner_into(c, m, 0, local, q[i])
        _horner_into(c, m, 1, local, d1)
        _horner_into(c, m, 2, local, d2)
        speed_sq = 0.0
        dot = 0.0
        for d in range(n):
            speed_sq += d1[d] * d1[d]
            dot += d1[d] * d2[d]
        speed = math.sqrt(speed_sq)
        along = dot / speed_sq
        for d in range(n):
            q_sigma[i, d] = d1[d] / speed
            q_sigma_sigma[i, d] = (d2[d] - d1[d] * along) / speed_sq
    return q, q_sigma, q_sigma_sigma


def warm_up() -> None:
    """Compile the evaluation kernels for writable and read-only breaks and coefficient
    arrays, in every combination (a trajectory's read-only breaks beside coefficients
    computed from it would otherwise compile inside the first replan)."""
    breaks = np.array([0.0, 1.0, 2.0])
    c = np.ones((2, 4, 3))
    x = np.array([0.5, 1.5])
    for flags, c_flags in ((True, True), (False, False), (False, True), (True, False)):
        b, cc = breaks.copy(), c.copy()
        b.flags.writeable = flags
        cc.flags.writeable = c_flags
        for order in (0, 1):
            evaluate_kernel(b, cc, x, order)
        speed_kernel(b, cc, x)
        node_speeds_kernel(b, cc, x, x + 0.1, x)
        arc_geometry_kernel(b, cc, x)
        table = np.array([0.0, 1.0, 2.0])
        arc_inverse_kernel(b, cc, table, table, np.ones(3), x, x, x, 1e-14, 2)
