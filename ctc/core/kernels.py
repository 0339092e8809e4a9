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
def segment_of(breaks: np.ndarray, x: float) -> int:
    """searchsorted(breaks, x, 'right') - 1, clipped to [0, M-1]."""
    lo, hi = 0, breaks.size
    while lo < hi:
        mid = (lo + hi) // 2
        if breaks[mid] <= x:
            lo = mid + 1
        else:
            hi = mid
    return min(max(lo - 1, 0), breaks.size - 2)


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


def warm_up() -> None:
    """Compile the evaluation kernels for writable and read-only coefficient arrays."""
    breaks = np.array([0.0, 1.0, 2.0])
    c = np.ones((2, 4, 3))
    x = np.array([0.5, 1.5])
    for flags in (True, False):
        b, cc = breaks.copy(), c.copy()
        b.flags.writeable = flags
        cc.flags.writeable = flags
        for order in (0, 1):
            evaluate_kernel(b, cc, x, order)
        speed_kernel(b, cc, x)
        node_speeds_kernel(b, cc, x, x + 0.1, x)
