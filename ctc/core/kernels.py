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

from ctc.core.jit import kernel


@kernel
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


@kernel
def _horner_channel(c: np.ndarray, m: int, d: int, order: int, local: float) -> float:
    """d^order/dx^order of segment m, channel d, at local coordinate ``local``."""
    K1 = c.shape[1]
    top = K1 - 1 - order
    if top < 0:
        return 0.0
    out = 0.0
    for j in range(top, -1, -1):
        coefficient = c[m, j + order, d]
        # (((c_{j+o} * (j+o)) * (j+o-1)) ... * (j+1)): one derivative pass at a time
        for p in range(order):
            coefficient = coefficient * float(j + order - p)
        out = coefficient if j == top else out * local + coefficient
    return out


@kernel
def evaluate_kernel(breaks: np.ndarray, c: np.ndarray, x: np.ndarray, order: int,
                    ) -> np.ndarray:
    """(K, n) values of the ``order``-th derivative at points x (K,) inside the breaks."""
    n = c.shape[2]
    out = np.empty((x.size, n))
    for i in range(x.size):
        m = segment_of(breaks, x[i])
        local = x[i] - breaks[m]
        for d in range(n):
            out[i, d] = _horner_channel(c, m, d, order, local)
    return out


@kernel
def speed_kernel(breaks: np.ndarray, c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(K,) norm of the first derivative at points x (K,) inside the breaks."""
    n = c.shape[2]
    out = np.empty(x.size)
    for i in range(x.size):
        m = segment_of(breaks, x[i])
        local = x[i] - breaks[m]
        total = 0.0
        for d in range(n):
            v = _horner_channel(c, m, d, 1, local)
            total += v * v
        out[i] = math.sqrt(total)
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
