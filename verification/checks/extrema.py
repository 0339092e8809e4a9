"""Exact extrema of piecewise polynomials, vectorised over segments and joints.

Every polynomial here is written in the unit local variable ``u = (t - b_j) / h_j`` in
[0, 1] of its segment ("scaled" coefficients ``c_k h^k``), so that the size of a
coefficient says how much its term contributes on the segment. The extremum of a polynomial
over [0, 1] lies at an end or at a real root of its derivative; the roots come from the
eigenvalues of companion matrices, computed for many polynomials at once. Using the real
part of every eigenvalue (clipped to [0, 1]) as a candidate, also of complex pairs, only
adds points, and every candidate is evaluated on the polynomial itself, so the maximum over
the candidates is the true maximum up to rounding, never a sampled one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# A leading coefficient below this fraction of the largest one changes the polynomial by
# less than that fraction on [0, 1]; dropping it keeps the companion matrix well posed.
NEGLIGIBLE_COEFFICIENT_RTOL = 1e-13


def scaled_coefficients(coefficients: np.ndarray, breaks_s: np.ndarray) -> np.ndarray:
    """(M, K+1, n) coefficients in powers of t - b_j turned into powers of u in [0, 1]."""
    c = np.asarray(coefficients, dtype=float)
    h = np.diff(np.asarray(breaks_s, dtype=float))
    powers = np.arange(c.shape[1], dtype=float)
    return c * (h[:, None, None] ** powers[None, :, None])


def as_rows(scaled: np.ndarray) -> np.ndarray:
    """(M, K+1, n) to (M*n, K+1): one row per (segment, joint), segment-major."""
    M, K1, n = scaled.shape
    return np.transpose(scaled, (0, 2, 1)).reshape(M * n, K1)


def derivative_rows(rows: np.ndarray) -> np.ndarray:
    """d/du of ascending-coefficient rows (R, K+1) -> (R, max(K, 1))."""
    if rows.shape[1] == 1:
        return np.zeros_like(rows)
    return rows[:, 1:] * np.arange(1, rows.shape[1], dtype=float)[None, :]


def horner(rows: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Values (R, C) of rows (R, K+1) at points u (R, C)."""
    out = np.broadcast_to(rows[:, -1:], u.shape).copy()
    for k in range(rows.shape[1] - 2, -1, -1):
        out = out * u + rows[:, k:k + 1]
    return out


def multiply_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Products of ascending-coefficient polynomials, row by row: (R, p) x (R, q) -> (R, p+q-1)."""
    out = np.zeros((a.shape[0], a.shape[1] + b.shape[1] - 1))
    for i in range(a.shape[1]):
        out[:, i:i + b.shape[1]] += a[:, i:i + 1] * b
    return out


def subtract_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise difference of ascending-coefficient polynomials of any two widths."""
    out = np.zeros((a.shape[0], max(a.shape[1], b.shape[1])))
    out[:, :a.shape[1]] += a
    out[:, :b.shape[1]] -= b
    return out


def effective_degrees(rows: np.ndarray) -> np.ndarray:
    """Degree of each row once negligible leading coefficients are dropped (0 for constants)."""
    magnitude = np.abs(rows)
    scale = magnitude.max(axis=1, keepdims=True)
    significant = magnitude > NEGLIGIBLE_COEFFICIENT_RTOL * scale
    significant[:, 0] = True
    last = rows.shape[1] - 1 - np.argmax(significant[:, ::-1], axis=1)
    return np.where(scale[:, 0] > 0.0, last, 0)


def root_candidates(rows: np.ndarray) -> np.ndarray:
    """(R, d) points in [0, 1]: real parts of the roots of each row (R, d+1), clipped.

    Rows of lower effective degree are padded with 0 (an end point, always a candidate).
    """
    R, width = rows.shape
    out = np.zeros((R, max(width - 1, 1)))
    if width < 2 or R == 0:
        return out
    degrees = effective_degrees(rows)
    for e in np.unique(degrees):
        if e < 1:
            continue
        idx = np.flatnonzero(degrees == e)
        p = rows[idx, : e + 1]
        monic = p[:, :e] / p[:, e:e + 1]
        companion = np.zeros((idx.size, e, e))
        if e > 1:
            companion[:, np.arange(1, e), np.arange(e - 1)] = 1.0
        companion[:, :, -1] = -monic
        roots = np.linalg.eigvals(companion)
        out[idx, :e] = np.clip(roots.real, 0.0, 1.0)
    return out


def critical_points(rows: np.ndarray) -> np.ndarray:
    """(R, C) candidate points in [0, 1] for the extrema of each row: ends + derivative roots."""
    R = rows.shape[0]
    ends = np.column_stack([np.zeros(R), np.ones(R)])
    if rows.shape[1] < 3:
        return ends
    return np.hstack([ends, root_candidates(derivative_rows(rows))])


@dataclass(frozen=True, eq=False)
class Extrema:
    """Per-joint extrema of a piecewise polynomial: values (n,) and their times (n,) [s]."""

    maximum: np.ndarray
    time_of_maximum_s: np.ndarray
    minimum: np.ndarray
    time_of_minimum_s: np.ndarray

    def signed_peak(self) -> tuple[np.ndarray, np.ndarray]:
        """(n,) the value of largest magnitude (with its sign) and (n,) its time [s]."""
        use_max = self.maximum >= -self.minimum
        value = np.where(use_max, self.maximum, self.minimum)
        time = np.where(use_max, self.time_of_maximum_s, self.time_of_minimum_s)
        return value, time


def piecewise_extrema(coefficients: np.ndarray, breaks_s: np.ndarray) -> Extrema:
    """Exact per-joint maximum and minimum over all segments of a piecewise polynomial.

    ``coefficients`` (M, K+1, n) in ascending powers of t - b_j; ``breaks_s`` (M+1,).
    Both one-sided values at each break count (each segment contributes its own ends).
    """
    breaks = np.asarray(breaks_s, dtype=float)
    scaled = scaled_coefficients(coefficients, breaks)
    M, _, n = scaled.shape
    rows = as_rows(scaled)
    u = critical_points(rows)
    values = horner(rows, u).reshape(M, n, -1)
    u = u.reshape(M, n, -1)
    h = np.diff(breaks)
    times = breaks[:-1, None, None] + u * h[:, None, None]
    return Extrema(*_reduce(values, times, np.argmax), *_reduce(values, times, np.argmin))


def segment_peak_abs(coefficients: np.ndarray, breaks_s: np.ndarray) -> np.ndarray:
    """(M, n) exact max |value| of each segment and joint of a piecewise polynomial."""
    scaled = scaled_coefficients(coefficients, breaks_s)
    M, _, n = scaled.shape
    rows = as_rows(scaled)
    return np.abs(horner(rows, critical_points(rows))).max(axis=1).reshape(M, n)


def _reduce(values: np.ndarray, times: np.ndarray, pick) -> tuple[np.ndarray, np.ndarray]:
    """Per joint: the extreme value over (segment, candidate) and its time."""
    M, n, C = values.shape
    flat_v = np.transpose(values, (1, 0, 2)).reshape(n, M * C)
    flat_t = np.transpose(times, (1, 0, 2)).reshape(n, M * C)
    i = pick(flat_v, axis=1)
    joints = np.arange(n)
    return flat_v[joints, i], flat_t[joints, i]
