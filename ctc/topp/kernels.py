"""Compiled kernels of the grid retiming (:mod:`ctc.topp.retiming`, Eq. 14 bounds).

Each kernel is the scalar loop of a numpy/Python reference kept in
:mod:`ctc.topp.retiming_reference` and tested against it on seeded random rows: the pairwise
maximum velocity curve, the backward (controllable set) pass and the forward (greedy
acceleration) pass; and the smoothing's thinning of close breaks (:func:`kept_breaks`,
reference ``ctc.topp.smoothing.dedupe_reference``). The arithmetic follows the references
operation by operation, so the results agree to rounding.
"""

from __future__ import annotations

import math

import numpy as np

from ctc.core.jit import kernel

ALPHA_EPS = 1e-12


@kernel
def _fmin(a: float, b: float) -> float:
    """numpy's fmin: the smaller, ignoring a nan operand."""
    if math.isnan(a):
        return b
    if math.isnan(b):
        return a
    return min(a, b)


@kernel
def _fmax(a: float, b: float) -> float:
    """numpy's fmax: the larger, ignoring a nan operand."""
    if math.isnan(a):
        return b
    if math.isnan(b):
        return a
    return max(a, b)


@kernel
def first_positive_crossing(A: float, B: float, C: float) -> float:
    """Largest x0 >= 0 with A x^2 + B x + C <= 0 on [0, x0] (inf if unbounded, 0 if C > 0).

    Scalar form of ``retiming_reference.first_positive_crossing``, branch by branch.
    """
    out = np.inf
    disc = B * B - 4.0 * A * C
    sq = math.sqrt(max(disc, 0.0))
    q = -0.5 * (B + (sq if B >= 0.0 else -sq))
    root_1 = q / A
    root_2 = C / q
    lo_root = _fmin(root_1, root_2)
    hi_root = _fmax(root_1, root_2)
    if A > 0.0:
        out = np.nan if math.isnan(hi_root) else max(hi_root, 0.0)
    elif A < 0.0 and disc >= 0.0 and hi_root > 0.0:
        out = lo_root if lo_root > 0.0 else hi_root
    elif A == 0.0 and B > 0.0:
        out = -C / B
    if C == 0.0 and (B > 0.0 or (B == 0.0 and A > 0.0)):
        out = 0.0
    if C > 0.0:
        out = 0.0
    return 0.0 if math.isnan(out) else out


@kernel
def pairwise_speed_limit(lp: np.ndarray, lq: np.ndarray, lr: np.ndarray, up: np.ndarray,
                         uq: np.ndarray, ur: np.ndarray) -> np.ndarray:
    """(N+1,) largest b where every lower bound line stays below every upper one.

    Lines are p + q b + r sqrt(b), (N+1, R) each; a line with p = -inf/+inf (alpha = 0)
    takes no part. Each pair is a quadratic in sqrt(b) solved in closed form.
    """
    N1, R = lp.shape
    out = np.empty(N1)
    for k in range(N1):
        best = np.inf
        for j in range(R):
            if not math.isfinite(lp[k, j]):
                continue
            for m in range(R):
                if not math.isfinite(lp[k, m]):
                    continue
                x = first_positive_crossing(lq[k, j] - uq[k, m], lr[k, j] - ur[k, m],
                                            lp[k, j] - up[k, m])
                best = min(best, x)
        out[k] = best * best
    return out


@kernel
def binding_lower_lines(A: np.ndarray, lr: np.ndarray, lp: np.ndarray, mvc: np.ndarray,
                        ) -> np.ndarray:
    """(N, R) mask of the lower lines the backward pass must sweep: finite lines whose
    crossing with a dead stop at the next point, :func:`first_positive_crossing` of
    (A, lr, lp), is below the maximum velocity curve ``mvc`` (N+1,) there.

    Scalar form of the vectorised filter in ``ctc.topp.retiming.backward_pass`` (kept as
    ``ctc.topp.retiming_reference.binding_lines_reference``).
    """
    N, R = A.shape
    out = np.zeros((N, R), dtype=np.bool_)
    for k in range(N):
        for j in range(R):
            if math.isfinite(lp[k, j]):
                x = first_positive_crossing(A[k, j], lr[k, j], lp[k, j])
                out[k, j] = x * x < mvc[k]
    return out


@kernel
def crossing_below_zero(a: float, b: float, c: float) -> float:
    """:func:`first_positive_crossing` for c < 0 (the backward pass's inner step)."""
    if a > 0.0:
        root = math.sqrt(b * b - 4.0 * a * c)
        return (-2.0 * c) / (b + root) if b >= 0.0 else (root - b) / (2.0 * a)
    if a == 0.0:
        return -c / b if b > 0.0 else np.inf
    disc = b * b - 4.0 * a * c
    if disc < 0.0 or b <= 0.0:
        return np.inf
    root = math.sqrt(disc)
    return (-b + root) / (2.0 * a)


@kernel
def backward_sweep(A: np.ndarray, lr: np.ndarray, lp: np.ndarray, binding: np.ndarray,
                   mvc: np.ndarray, inv2d: np.ndarray, k_end: float) -> np.ndarray:
    """Controllable b_max (N+1,) from the end value ``k_end`` backwards.

    ``A`` = q + 1/(2 ds), ``lr``, ``lp`` (N, R) are the lower lines of each interval's near
    point; only the ``binding`` ones (N, R) are tested.
    """
    N = inv2d.size
    K = np.empty(N + 1)
    K[N] = k_end
    k_next = k_end
    for k in range(N - 1, -1, -1):
        best = mvc[k]
        reach = k_next * inv2d[k]
        for i in range(A.shape[1]):
            if not binding[k, i]:
                continue
            c = lp[k, i] - reach
            if c >= 0.0:
                best = 0.0
                break
            x = crossing_below_zero(A[k, i], lr[k, i], c)
            if x * x < best:
                best = x * x
        K[k] = best
        k_next = best
    return K


@kernel
def _largest_feasible_below(a: float, b: float, c: float, y: float) -> float:
    """The largest y' < y with a y'^2 + b y' + c <= 0 (y itself violates it); y if none."""
    if a == 0.0:
        return -c / b if b > 0.0 and -c / b >= 0.0 else y
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return y
    sq = math.sqrt(disc)
    r1 = (-b - sq) / (2.0 * a)
    r2 = (-b + sq) / (2.0 * a)
    if r1 > r2:
        r1, r2 = r2, r1
    candidate = r2 if a > 0.0 else r1
    return max(candidate, 0.0) if candidate < y else y


@kernel
def _respect_far_end(alpha: np.ndarray, beta: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     kappa: np.ndarray, b: float, a: float, ds: float) -> float:
    """Lower ``a`` until every moving row (alpha != 0) holds at the interval's far end."""
    y = math.sqrt(max(b + 2.0 * ds * a, 0.0))
    inv = 0.5 / ds
    for i in range(alpha.size):
        if not abs(alpha[i]) > ALPHA_EPS:
            continue
        A = alpha[i] * inv + beta[i]
        C0 = -alpha[i] * b * inv
        if A > 0.0:
            qa, qc = A, C0 - hi[i]
        else:
            qa, qc = -A, lo[i] - C0
        if qa * y * y + kappa[i] * y + qc > 1e-12 * (1.0 + abs(qc)):
            y = _largest_feasible_below(qa, kappa[i], qc, y)
    return (y * y - b) * inv


@kernel
def forward_sweep(up: np.ndarray, uq: np.ndarray, ur: np.ndarray, lp: np.ndarray,
                  lq: np.ndarray, lr: np.ndarray, alpha: np.ndarray, beta: np.ndarray,
                  lo: np.ndarray, hi: np.ndarray, kappa: np.ndarray, delta: np.ndarray,
                  K: np.ndarray, b_start: float) -> tuple[np.ndarray, np.ndarray]:
    """Greedy largest path acceleration inside the controllable set K: (b (N+1,), sdd (N,)).

    Upper/lower lines (N+1, R); the rows (alpha ... kappa, (N+1, R)) at each interval's far
    end bound the acceleration there too; ``delta`` (N,) are the interval lengths.
    """
    N = delta.size
    b = np.empty(N + 1)
    sdd = np.empty(N)
    b[0] = min(b_start, K[0])
    for k in range(N):
        bk = b[k]
        root = math.sqrt(bk)
        a = (K[k + 1] - bk) / (2.0 * delta[k])
        for i in range(up.shape[1]):
            if math.isfinite(up[k, i]):
                upper = up[k, i] + uq[k, i] * bk + ur[k, i] * root
                if upper < a:
                    a = upper
        if a > 0.0:
            a = _respect_far_end(alpha[k + 1], beta[k + 1], lo[k + 1], hi[k + 1],
                                 kappa[k + 1], bk, a, delta[k])
        lower = -np.inf
        for i in range(lp.shape[1]):
            if math.isfinite(lp[k, i]):
                value = lp[k, i] + lq[k, i] * bk + lr[k, i] * root
                if value > lower:
                    lower = value
        a = max(a, lower)
        sdd[k] = a
        nxt = bk + 2.0 * delta[k] * a
        b[k + 1] = nxt if nxt > 0.0 else 0.0
    return b, sdd


@kernel
def kept_breaks(breaks: np.ndarray, tol: float) -> np.ndarray:
    """Indices of the sorted breaks kept when any closer than ``tol`` to the previous kept
    one is dropped; the last break always stays (it replaces the last kept one)."""
    keep = np.empty(breaks.size, dtype=np.int64)
    keep[0] = 0
    count = 1
    for i in range(1, breaks.size):
        if breaks[i] - breaks[keep[count - 1]] > tol:
            keep[count] = i
            count += 1
    keep[count - 1] = breaks.size - 1
    return keep[:count]


def warm_up() -> None:
    """Compile every retiming kernel on a three-point grid with two rows."""
    rows = np.array([[1.0, -0.5], [0.8, 0.3], [0.2, 1.0]])
    ones = np.ones_like(rows)
    lines = (-ones, 0.1 * rows, 0.0 * ones, ones, 0.1 * rows, 0.0 * ones)
    mvc = pairwise_speed_limit(*lines)
    binding = np.ones((2, 2), dtype=np.bool_)
    inv2d = np.array([1.0, 1.0])
    K = backward_sweep(lines[1][:-1] + 1.0, lines[2][:-1], lines[0][:-1], binding, mvc,
                       inv2d, 0.0)
    binding_lower_lines(lines[1][:-1] + 1.0, lines[2][:-1], lines[0][:-1], mvc)
    forward_sweep(*lines[3:], *lines[:3], rows, 0.1 * rows, -ones, ones, 0.0 * ones,
                  np.array([0.5, 0.5]), K, 0.0)
    for writeable in (True, False):
        breaks = np.array([0.0, 0.5, 1.0])
        breaks.flags.writeable = writeable
        kept_breaks(breaks, 1e-12)
