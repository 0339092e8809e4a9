"""Compiled Horner evaluations for the torque certificate: a trajectory's derivatives at
points of its segments with a bound on their rounding, and the Taylor radii that turn them
into enclosures over an interval.

:func:`horner_with_rounding` is one derivative order of
:func:`ur5e.torque_certificate.local_derivatives_reference` (value and rounding bound, the
segments gathered in the loop instead of copied), and :func:`taylor_radius` the radius sum
of :func:`ur5e.torque_certificate.derivative_enclosures`. Each performs the numpy form's
floating-point operations in the same order, so the results are equal bit for bit (the
tests check it); the numpy forms stay the plain references.
"""

from __future__ import annotations

import numpy as np

from ur5e.jit import kernel


@kernel
def horner_with_rounding(c: np.ndarray, seg: np.ndarray, s: np.ndarray, rounding: float,
                         value: np.ndarray, bound: np.ndarray) -> None:
    """Into ``value`` and ``bound`` (K, n): the polynomials ``c[seg[k]]`` ((M, D+1, n),
    lowest power first) at local times ``s`` (K,) [s] by Horner's rule, and ``rounding``
    times ``sum_j |c_j| |s|^j`` (a bound on the evaluation's rounding), as the reference
    computes them."""
    D1, n = c.shape[1], c.shape[2]
    for k in range(seg.size):
        m = seg[k]
        x = s[k]
        ax = abs(x)
        for d in range(n):
            v = c[m, D1 - 1, d]
            size = abs(v)
            for j in range(D1 - 2, -1, -1):
                v = v * x + c[m, j, d]
                size = size * ax + abs(c[m, j, d])
            value[k, d] = v
            bound[k, d] = rounding * size


@kernel
def taylor_radius(d: np.ndarray, err: np.ndarray, r_powers: np.ndarray,
                  factorials: np.ndarray, order: int) -> np.ndarray:
    """(K, n) radius of the enclosure of derivative ``order`` over ``|t - m| <= r``:
    ``err[order] + sum_{k>=1} (|d[order+k]| + err[order+k]) r^k / k!`` with ``d``, ``err``
    (orders, K, n) at the midpoints, ``r_powers`` (orders, K) holding r^k and
    ``factorials`` (orders,) k!, summed in the reference's order."""
    orders, K, n = d.shape
    out = np.empty((K, n))
    for i in range(K):
        for j in range(n):
            radius = err[order, i, j]
            for k in range(1, orders - order):
                radius += (abs(d[order + k, i, j]) + err[order + k, i, j]) \
                    * r_powers[k, i] / factorials[k]
            out[i, j] = radius
    return out


def warm_up() -> None:
    """Compile (or load) both kernels on one segment, writable and read-only."""
    for writeable in (True, False):
        c = np.ones((1, 3, 2))
        c.flags.writeable = writeable
        value, bound = np.empty((1, 2)), np.empty((1, 2))
        horner_with_rounding(c, np.zeros(1, dtype=np.int64), np.ones(1), 1e-14, value, bound)
    d = np.ones((3, 1, 2))
    taylor_radius(d, d, np.ones((3, 1)), np.ones(3), 0)


__all__ = ["horner_with_rounding", "taylor_radius", "warm_up"]
