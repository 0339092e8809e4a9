"""Vector-valued piecewise polynomials in a scalar parameter (time or path parameter).

One segment per interval ``[breaks[j], breaks[j+1]]``; on it each channel is a polynomial
in the local coordinate ``x - breaks[j]`` with coefficients in ascending powers. This is the
exact representation behind both the joint trajectory (parameter: time [s]) and the
geometric path (parameter: path coordinate s).
"""

from __future__ import annotations

import math

import numpy as np

from ctc.errors import TrajectoryError

BREAK_EPS = 1e-12


def validate_breaks(breaks: np.ndarray) -> np.ndarray:
    """Breaks as a read-only (M+1,) float array, strictly increasing and finite."""
    b = np.array(breaks, dtype=float).reshape(-1)
    if b.size < 2:
        raise TrajectoryError(f"need at least two breaks, got {b.size}", value=b)
    if not np.all(np.isfinite(b)):
        raise TrajectoryError("breaks must be finite", value=b)
    steps = np.diff(b)
    if np.any(steps <= 0.0):
        bad = int(np.flatnonzero(steps <= 0.0)[0])
        raise TrajectoryError(
            f"breaks must increase strictly: breaks[{bad}] = {b[bad]!r} >= "
            f"breaks[{bad + 1}] = {b[bad + 1]!r}", value=b)
    b.flags.writeable = False
    return b


def validate_coefficients(coefficients: np.ndarray, num_segments: int) -> np.ndarray:
    """Coefficients as a read-only (M, K+1, n) float array matching ``num_segments``."""
    c = np.array(coefficients, dtype=float)
    if c.ndim != 3 or c.shape[0] != num_segments or c.shape[1] < 1 or c.shape[2] < 1:
        raise TrajectoryError(
            f"coefficients must have shape (segments={num_segments}, degree+1, channels), "
            f"got {c.shape}", value=c.shape)
    if not np.all(np.isfinite(c)):
        raise TrajectoryError("coefficients must be finite", value=c.shape)
    c.flags.writeable = False
    return c


def derivative_coefficients(coefficients: np.ndarray, order: int = 1) -> np.ndarray:
    """Coefficients (M, K+1-order, n) of the ``order``-th derivative (at least degree 0)."""
    c = np.asarray(coefficients)
    for _ in range(order):
        if c.shape[1] == 1:
            return np.zeros_like(c)
        powers = np.arange(1, c.shape[1], dtype=float)
        c = c[:, 1:, :] * powers[None, :, None]
    return c


def segment_index(breaks: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Index of the segment holding each x (the last segment keeps its right end)."""
    idx = np.searchsorted(breaks, x, side="right") - 1
    return np.clip(idx, 0, breaks.size - 2)


def evaluate(breaks: np.ndarray, coefficients: np.ndarray, x: np.ndarray,
             order: int = 0) -> np.ndarray:
    """Values (len(x), n) of the ``order``-th derivative at points x (1-D, in range).

    Compiled (:func:`ctc.core.kernels.evaluate_kernel`); :func:`evaluate_reference` is the
    numpy form it is tested against.
    """
    from ctc.core.kernels import evaluate_kernel

    return evaluate_kernel(_floats(breaks), _floats(coefficients),
                           _floats(np.asarray(x).reshape(-1)), int(order))


def speed(breaks: np.ndarray, coefficients: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(len(x),) norm of the first derivative at points x (1-D, in range), compiled."""
    from ctc.core.kernels import speed_kernel

    return speed_kernel(_floats(breaks), _floats(coefficients),
                        _floats(np.asarray(x).reshape(-1)))


def _floats(a: np.ndarray) -> np.ndarray:
    """A C-contiguous float64 view (a copy only when needed) for the kernels."""
    return np.ascontiguousarray(a, dtype=np.float64)


def evaluate_reference(breaks: np.ndarray, coefficients: np.ndarray, x: np.ndarray,
                       order: int = 0) -> np.ndarray:
    """numpy reference of :func:`evaluate`: derivative coefficients, then Horner."""
    c = derivative_coefficients(coefficients, order) if order else coefficients
    idx = segment_index(breaks, x)
    local = x - breaks[idx]
    seg = c[idx]  # (P, K+1, n)
    out = seg[:, -1, :].copy()
    for k in range(seg.shape[1] - 2, -1, -1):
        out = out * local[:, None] + seg[:, k, :]
    return out


def quintic_hermite(h: np.ndarray, p0: np.ndarray, v0: np.ndarray, a0: np.ndarray,
                    p1: np.ndarray, v1: np.ndarray, a1: np.ndarray) -> np.ndarray:
    """Coefficients (M, 6, n) of quintics matching value, slope and curvature at both ends.

    ``h`` (M,) are the interval lengths; the other arguments are (M, n).
    """
    h = np.asarray(h, dtype=float)[:, None]
    dp = p1 - p0 - v0 * h - 0.5 * a0 * h**2
    dv = v1 - v0 - a0 * h
    da = a1 - a0
    c3 = (10.0 * dp - 4.0 * dv * h + 0.5 * da * h**2) / h**3
    c4 = (-15.0 * dp + 7.0 * dv * h - da * h**2) / h**4
    c5 = (6.0 * dp - 3.0 * dv * h + 0.5 * da * h**2) / h**5
    return np.stack([p0, v0, 0.5 * a0, c3, c4, c5], axis=1)


def cubic_hermite(h: np.ndarray, p0: np.ndarray, v0: np.ndarray, p1: np.ndarray,
                  v1: np.ndarray) -> np.ndarray:
    """Coefficients (M, 4, n) of cubics matching value and slope at both ends."""
    h = np.asarray(h, dtype=float)[:, None]
    c2 = (3.0 * (p1 - p0) - (2.0 * v0 + v1) * h) / h**2
    c3 = (-2.0 * (p1 - p0) + (v0 + v1) * h) / h**3
    return np.stack([p0, v0, c2, c3], axis=1)


def real_roots_in_interval(poly: np.ndarray, upper: np.ndarray) -> list[np.ndarray]:
    """Real roots in (0, upper[m]) of each ascending-coefficient polynomial row of ``poly``.

    ``poly`` is (P, K+1); returns one array of roots per row. Used to find the interior
    extrema of a segment exactly from the roots of the next derivative.
    """
    out: list[np.ndarray] = []
    for row, hi in zip(poly, upper):
        nz = np.flatnonzero(np.abs(row) > 0.0)
        if nz.size == 0 or nz[-1] == 0:
            out.append(np.empty(0))
            continue
        roots = np.roots(row[: nz[-1] + 1][::-1])
        real = roots[np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots.real))].real
        out.append(real[(real > 0.0) & (real < hi)])
    return out


# A coefficient below this fraction of its row's largest does not set the degree.
_LEADING_EPS = 1e-13


def _real_roots_batched(polys: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Real roots in (0, upper[r]) of each ascending polynomial row (R, D+1), as (R, D)
    with NaN where a row has fewer; vectorised by companion-matrix eigenvalues per
    effective degree (vanishing leading coefficients lower it)."""
    R, D1 = polys.shape
    out = np.full((R, max(D1 - 1, 1)), np.nan)
    scale = np.max(np.abs(polys), axis=1, keepdims=True)
    p = polys / np.where(scale > 0.0, scale, 1.0)
    nonzero = np.abs(p) > _LEADING_EPS
    degree = np.where(nonzero.any(axis=1), D1 - 1 - np.argmax(nonzero[:, ::-1], axis=1), 0)
    for d in range(1, D1):
        rows = np.flatnonzero(degree == d)
        if rows.size == 0:
            continue
        monic = p[rows, :d] / p[rows, d:d + 1]
        companion = np.zeros((rows.size, d, d))
        companion[:, 0, :] = -monic[:, ::-1]
        companion[:, np.arange(1, d), np.arange(d - 1)] = 1.0
        roots = np.linalg.eigvals(companion)
        real = np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots.real))
        x = np.where(real, roots.real, np.nan)
        x[~((x > 0.0) & (x < upper[rows, None]))] = np.nan
        out[rows, :d] = x
    return out


def segment_extrema(breaks: np.ndarray, coefficients: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Exact min and max (M, n) of each segment and channel of a piecewise polynomial:
    over the segment's end values and the real roots of its derivative inside."""
    c = np.asarray(coefficients, dtype=float)
    h = np.diff(np.asarray(breaks, dtype=float))
    M, K1, n = c.shape
    x = [np.zeros((M * n, 1)), np.repeat(h, n)[:, None]]
    if K1 >= 3:
        dc = np.transpose(derivative_coefficients(c, 1), (0, 2, 1)).reshape(M * n, K1 - 1)
        roots = _real_roots_batched(dc, np.repeat(h, n))
        x.append(np.where(np.isnan(roots), 0.0, roots))
    t = np.concatenate(x, axis=1)
    rows = np.transpose(c, (0, 2, 1)).reshape(M * n, K1)
    values = np.zeros_like(t)
    for k in range(K1 - 1, -1, -1):
        values = values * t + rows[:, k:k + 1]
    return values.min(axis=1).reshape(M, n), values.max(axis=1).reshape(M, n)


# Rounding allowance of the Bernstein coefficients, relative to the sum of |terms|.
_HULL_ROUNDING = 1e-12


def bernstein_hull(breaks: np.ndarray, coefficients: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Bounds (M, n) below and above every value of each segment and channel: the least
    and largest Bernstein coefficient (the curve lies in their convex hull), widened by a
    bound on their rounding. Cheaper than :func:`segment_extrema` (no roots), and never
    inside its exact range, so a segment whose hull lies inside a range is inside it."""
    c = np.asarray(coefficients, dtype=float)
    h = np.diff(np.asarray(breaks, dtype=float))
    K1 = c.shape[1]
    K = K1 - 1
    # power coefficients in the unit variable u = x / h: a_k h^k
    scaled = c * (h[:, None] ** np.arange(K1))[:, :, None]
    # b_i = sum_{k <= i} C(i, k) / C(K, k) a_k h^k
    basis = np.array([[math.comb(i, k) / math.comb(K, k) if k <= i else 0.0
                       for k in range(K1)] for i in range(K1)])
    b = np.matmul(basis, scaled)  # (M, K+1, n)
    # reductions over the middle axis are slow in numpy: fold the K+1 slices instead
    lo, hi, size = b[:, 0].copy(), b[:, 0].copy(), np.abs(scaled[:, 0])
    for i in range(1, K1):
        np.minimum(lo, b[:, i], out=lo)
        np.maximum(hi, b[:, i], out=hi)
        size += np.abs(scaled[:, i])
    slack = _HULL_ROUNDING * (1.0 + size)
    return lo - slack, hi + slack
