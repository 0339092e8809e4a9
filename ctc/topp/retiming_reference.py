"""Plain numpy/Python references of the retiming's compiled kernels (:mod:`ctc.topp.kernels`).

Each function takes exactly the arrays its kernel takes and computes the same figure the
way the retiming did before it was compiled (vectorised numpy for the pairwise maximum
velocity curve, Python loops for the two sweeps). They are what the kernels are tested
against; the planners call the kernels.
"""

from __future__ import annotations

import math

import numpy as np

from ctc.topp.retiming import ALPHA_EPS, _first_positive_crossing


def pairwise_speed_limit_reference(lp: np.ndarray, lq: np.ndarray, lr: np.ndarray,
                                   up: np.ndarray, uq: np.ndarray, ur: np.ndarray,
                                   ) -> np.ndarray:
    """(N+1,) largest b with every lower line below every upper one (vectorised)."""
    moving = np.isfinite(lp)
    A = lq[:, :, None] - uq[:, None, :]
    B = lr[:, :, None] - ur[:, None, :]
    C = lp[:, :, None] - up[:, None, :]
    valid = moving[:, :, None] & moving[:, None, :]
    C = np.where(valid, C, -1.0)
    A = np.where(valid, A, 0.0)
    B = np.where(valid, B, 0.0)
    x = _first_positive_crossing(A, B, C)
    return np.min(x.reshape(x.shape[0], -1), axis=1) ** 2


def backward_sweep_reference(A: np.ndarray, lr: np.ndarray, lp: np.ndarray,
                             binding: np.ndarray, mvc: np.ndarray, inv2d: np.ndarray,
                             k_end: float) -> np.ndarray:
    """Controllable b_max (N+1,) from ``k_end`` backwards (Python loop over binding lines)."""
    N = inv2d.size
    offsets = np.concatenate([[0], np.cumsum(binding.sum(axis=1))]).tolist()
    a_sel, r_sel, p_sel = (x[binding].tolist() for x in (A, lr, lp))
    K = np.empty(N + 1)
    K[N] = k_end
    k_next = k_end
    mvc_list = mvc.tolist()
    inv_list = inv2d.tolist()
    for k in range(N - 1, -1, -1):
        best = mvc_list[k]
        reach = k_next * inv_list[k]
        for i in range(offsets[k], offsets[k + 1]):
            a, r, p = a_sel[i], r_sel[i], p_sel[i]
            c = p - reach
            if c >= 0.0:
                best = 0.0
                break
            x = _first_crossing_scalar(a, r, c)
            if x * x < best:
                best = x * x
        K[k] = best
        k_next = best
    return K


def _first_crossing_scalar(a: float, b: float, c: float) -> float:
    """Scalar :func:`_first_positive_crossing` for c < 0."""
    if a > 0.0:
        root = math.sqrt(b * b - 4.0 * a * c)
        return (-2.0 * c) / (b + root) if b >= 0.0 else (root - b) / (2.0 * a)
    if a == 0.0:
        return -c / b if b > 0.0 else math.inf
    disc = b * b - 4.0 * a * c
    if disc < 0.0 or b <= 0.0:
        return math.inf  # opens downward: both roots negative or none
    root = math.sqrt(disc)
    return (-b + root) / (2.0 * a) if b > 0.0 else math.inf


def forward_sweep_reference(up: np.ndarray, uq: np.ndarray, ur: np.ndarray, lp: np.ndarray,
                            lq: np.ndarray, lr: np.ndarray, alpha: np.ndarray,
                            beta: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                            kappa: np.ndarray, delta: np.ndarray, K: np.ndarray,
                            b_start: float) -> tuple[np.ndarray, np.ndarray]:
    """Greedy largest path acceleration inside K: (b (N+1,), sdd (N,)), Python loops."""
    N = delta.size
    finite = np.isfinite(up[:-1])
    offsets = np.concatenate([[0], np.cumsum(finite.sum(axis=1))]).tolist()
    p_sel, q_sel, r_sel = (x[:-1][finite].tolist() for x in (up, uq, ur))
    far = _far_end_rows(alpha, beta, lo, hi, kappa)
    lower = _line_table(lp[:-1], lq[:-1], lr[:-1])
    steps = delta.tolist()
    K_list = K.tolist()
    b = [min(b_start, K_list[0])]
    sdd = []
    sqrt = math.sqrt
    for k in range(N):
        bk = b[k]
        root = sqrt(bk)
        a = (K_list[k + 1] - bk) / (2.0 * steps[k])
        for i in range(offsets[k], offsets[k + 1]):
            upper = p_sel[i] + q_sel[i] * bk + r_sel[i] * root
            if upper < a:
                a = upper
        if a > 0.0:
            a = _respect_far_end(far, k, bk, a, steps[k])
        a = max(a, _lower_bound(lower, k, bk, root))
        sdd.append(a)
        nxt = bk + 2.0 * steps[k] * a
        b.append(nxt if nxt > 0.0 else 0.0)
    return np.array(b), np.array(sdd)


def _line_table(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> tuple[list, ...]:
    """Finite bound lines p + q b + r sqrt(b) per grid point as flat Python lists."""
    finite = np.isfinite(p)
    offsets = np.concatenate([[0], np.cumsum(finite.sum(axis=1))]).tolist()
    return (offsets, p[finite].tolist(), q[finite].tolist(), r[finite].tolist())


def _lower_bound(table: tuple[list, ...], k: int, b: float, root: float) -> float:
    """The largest lower bound on sddot at grid point k and b (-inf if none)."""
    offsets, p, q, r = table
    best = -math.inf
    for i in range(offsets[k], offsets[k + 1]):
        value = p[i] + q[i] * b + r[i] * root
        if value > best:
            best = value
    return best


def _far_end_rows(alpha: np.ndarray, beta: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                  kappa: np.ndarray) -> tuple[list, ...]:
    """Per interval k, the moving rows of point k+1 as Python lists."""
    moving = np.abs(alpha[1:]) > ALPHA_EPS
    offsets = np.concatenate([[0], np.cumsum(moving.sum(axis=1))]).tolist()
    cols = [x[1:][moving].tolist() for x in (alpha, beta, lo, hi, kappa)]
    return (offsets, *cols)


def _respect_far_end(far: tuple[list, ...], k: int, b: float, a: float, ds: float) -> float:
    """Lower ``a`` until every row holds at the far end of interval k.

    With y = sqrt(b + 2 ds a): alpha a + beta y^2 = A y^2 + C0, A = alpha/(2ds) + beta,
    C0 = -alpha b/(2ds); the two sides of a row are quadratics in y.
    """
    offsets, alpha, beta, lo, hi, kappa = far
    y = math.sqrt(max(b + 2.0 * ds * a, 0.0))
    inv = 0.5 / ds
    for i in range(offsets[k], offsets[k + 1]):
        A = alpha[i] * inv + beta[i]
        C0 = -alpha[i] * b * inv
        # The side of the row that accelerating harder pushes against: with A > 0 that is
        # the upper side, A y^2 + kappa y + C0 - hi <= 0; with A < 0 the lower side,
        # -A y^2 + kappa y + lo - C0 <= 0. (Braking is the backward pass's business.)
        qa, qc = (A, C0 - hi[i]) if A > 0.0 else (-A, lo[i] - C0)
        if qa * y * y + kappa[i] * y + qc > 1e-12 * (1.0 + abs(qc)):
            y = _largest_feasible_below(qa, kappa[i], qc, y)
    return (y * y - b) * inv


def _largest_feasible_below(a: float, b: float, c: float, y: float) -> float:
    """The largest y' < y with a y'^2 + b y' + c <= 0 (y itself violates it); y if none."""
    if a == 0.0:
        return -c / b if b > 0.0 and -c / b >= 0.0 else y
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return y
    sq = math.sqrt(disc)
    r1, r2 = sorted(((-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)))
    # a > 0: positive outside [r1, r2], so y > r2 and r2 is the answer; a < 0: y in (r1, r2)
    candidate = r2 if a > 0.0 else r1
    return max(candidate, 0.0) if candidate < y else y


def binding_lines_reference(A: np.ndarray, lr: np.ndarray, lp: np.ndarray, mvc: np.ndarray,
                            ) -> np.ndarray:
    """Numpy form of ``ctc.topp.kernels.binding_lower_lines`` (``lr``, ``lp`` (N, R)
    the lower lines without the last point, ``mvc`` (N+1,))."""
    finite = np.isfinite(lp)
    x_stop = _first_positive_crossing(np.where(finite, A, 1.0), np.where(finite, lr, 0.0),
                                      np.where(finite, lp, -1.0))
    return finite & (x_stop**2 < mvc[:-1, None])

