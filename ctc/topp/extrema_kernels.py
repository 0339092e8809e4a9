"""Compiled exact extrema of piecewise polynomials per segment and channel.

:func:`segment_range_kernel` gives the min and max of the ``order``-th derivative of each
segment and channel on its interval, as :func:`ctc.topp.feasibility.polynomial_range` and
:func:`~ctc.topp.feasibility.segment_abs_max` (its tested reference) do: the candidates are
the interval's ends and the real roots of the next derivative inside it. The roots are
isolated without a companion matrix: the roots of each derivative in the chain bracket
the roots of the one above it (between two neighbouring roots of r' the polynomial r is
monotone), and each bracket with a sign change is bisected to the last bit. Every root
found at every level of the chain is a candidate (a point of the interval: it can only
confirm the extrema, never overstate them). The online planner checks its first answers
with it every replan, where the numpy reference's companion matrices cost half a
millisecond a call.
"""

from __future__ import annotations

import numpy as np

from ctc.core.jit import inline_kernel, kernel

MAX_TERMS = 8  # coefficients per segment the kernel takes (degree 7)
BISECTIONS = 200  # more than enough to reach adjacent doubles on any interval


@inline_kernel
def _horner(p: np.ndarray, terms: int, x: float) -> float:
    value = 0.0
    for j in range(terms - 1, -1, -1):
        value = value * x + p[j]
    return value


@inline_kernel
def _bisect(p: np.ndarray, terms: int, a: float, b: float, fa: float) -> float:
    """A root of p in [a, b] where p(a) = fa and p(b) have opposite signs."""
    for _ in range(BISECTIONS):
        mid = 0.5 * (a + b)
        if mid <= a or mid >= b:
            break
        fm = _horner(p, terms, mid)
        if fm == 0.0:
            return mid
        if (fm < 0.0) == (fa < 0.0):
            a, fa = mid, fm
        else:
            b = mid
    return 0.5 * (a + b)


@inline_kernel
def _range_on(p: np.ndarray, terms: int, h: float, chain: np.ndarray, roots: np.ndarray,
              counts: np.ndarray) -> tuple[float, float]:
    """Min and max of the polynomial p (``terms`` ascending coefficients) on [0, h]."""
    lo = min(p[0], _horner(p, terms, h))
    hi = max(p[0], _horner(p, terms, h))
    degree = terms - 1
    if degree < 2:
        return lo, hi
    # chain[k] = the (k+1)-th derivative of p, of degree - 1 - k
    for j in range(terms):
        chain[0, j] = p[j]
    for k in range(1, degree):
        for j in range(terms - k):
            chain[k, j] = chain[k - 1, j + 1] * float(j + 1)
    # the last derivative with a root is linear: chain[degree - 1]
    for k in range(degree - 1, 0, -1):
        level = k  # roots of chain[k] (degree - k)
        counts[level] = 0
        t = degree - k + 1  # its number of coefficients
        if t == 2:
            a0, a1 = chain[k, 0], chain[k, 1]
            if a1 != 0.0:
                x = -a0 / a1
                if 0.0 < x < h:
                    roots[level, 0] = x
                    counts[level] = 1
            continue
        left, f_left = 0.0, _horner(chain[k], t, 0.0)
        for i in range(counts[level + 1] + 1):
            right = roots[level + 1, i] if i < counts[level + 1] else h
            f_right = _horner(chain[k], t, right)
            if f_left == 0.0 and left > 0.0:
                roots[level, counts[level]] = left
                counts[level] += 1
            elif f_left * f_right < 0.0:
                roots[level, counts[level]] = _bisect(chain[k], t, left, right, f_left)
                counts[level] += 1
            left, f_left = right, f_right
    for level in range(1, degree):
        for i in range(counts[level]):
            value = _horner(p, terms, roots[level, i])
            lo = min(lo, value)
            hi = max(hi, value)
    return lo, hi


@kernel
def segment_range_kernel(breaks: np.ndarray, c: np.ndarray, order: int,
                         ) -> tuple[np.ndarray, np.ndarray]:
    """(M, n) min and max of the ``order``-th derivative of each segment of the piecewise
    polynomial (breaks (M+1,), ascending local coefficients c (M, K+1, n), K+1 <=
    MAX_TERMS) on its interval."""
    M, K1, n = c.shape
    lo = np.empty((M, n))
    hi = np.empty((M, n))
    terms = max(K1 - order, 1)
    p = np.zeros(MAX_TERMS)
    chain = np.zeros((MAX_TERMS, MAX_TERMS))
    roots = np.zeros((MAX_TERMS + 1, MAX_TERMS))
    counts = np.zeros(MAX_TERMS + 1, dtype=np.int64)
    for m in range(M):
        h = breaks[m + 1] - breaks[m]
        for d in range(n):
            for j in range(terms):
                if j + order < K1:
                    coefficient = c[m, j + order, d]
                    for q in range(order):
                        coefficient = coefficient * float(j + order - q)
                    p[j] = coefficient
                else:
                    p[j] = 0.0
            lo[m, d], hi[m, d] = _range_on(p, terms, h, chain, roots, counts)
    return lo, hi


def segment_range(breaks: np.ndarray, c: np.ndarray, order: int = 0,
                  ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`segment_range_kernel` on any arrays (contiguous float copies when needed)."""
    c = np.ascontiguousarray(c, dtype=float)
    if c.shape[1] > MAX_TERMS:
        from ctc.errors import ProblemError

        raise ProblemError(f"at most {MAX_TERMS} coefficients per segment, got "
                           f"{c.shape[1]}", name="coefficients", value=c.shape[1],
                           limit=MAX_TERMS)
    return segment_range_kernel(np.ascontiguousarray(breaks, dtype=float), c, int(order))


def segment_abs_max_compiled(breaks: np.ndarray, c: np.ndarray, order: int) -> np.ndarray:
    """(M, n) max |d^order q / dt^order| per segment and channel (compiled)."""
    lo, hi = segment_range(breaks, c, order)
    return np.maximum(np.abs(lo), np.abs(hi))


def warm_up() -> None:
    """Compile the kernel for writable and read-only arrays."""
    for flags in (True, False):
        breaks = np.array([0.0, 1.0, 2.0])
        c = np.ones((2, 6, 3))
        breaks.flags.writeable = flags
        c.flags.writeable = flags
        segment_range_kernel(breaks, c, 0)


__all__ = ["segment_abs_max_compiled", "segment_range", "segment_range_kernel", "warm_up"]
