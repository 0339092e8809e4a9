"""Compiled kernels of the improved CTC's reference search: the swarm's objective.

:func:`path_time_kernel` is :func:`ctc.planners.improved.reference.path_time_estimates`
(the QPSO objective) for a whole swarm in one compiled loop: the same samples, the same
maximum speed curve and the same forward/backward running minima, particle by particle,
with no (P, M, S, n) temporaries. The numpy function stays the reference it is tested
against.
"""

from __future__ import annotations

import math

import numpy as np

from ctc.core.jit import kernel

TANGENT_EPS = 1e-12
REST_FRACTION = 1e-9


@kernel
def _sample_geometry(c: np.ndarray, h: np.ndarray, tau: np.ndarray, q: np.ndarray,
                     dq: np.ndarray, ddq: np.ndarray, t: np.ndarray) -> None:
    """q, dq/dt, d2q/dt2 (K, n) and times t (K,) of one reference's samples (K = M S)."""
    M, S, n = c.shape[0], tau.size, c.shape[2]
    offset = 0.0
    for m in range(M):
        for j in range(S):
            i = m * S + j
            x = tau[j] * h[m]
            t[i] = offset + x
            x2 = x * x
            x3 = x2 * x
            x4 = x3 * x
            x5 = x4 * x
            for d in range(n):
                c0, c1, c2, c3, c4, c5 = c[m, 0, d], c[m, 1, d], c[m, 2, d], c[m, 3, d], \
                    c[m, 4, d], c[m, 5, d]
                q[i, d] = c0 + c1 * x + c2 * x2 + c3 * x3 + c4 * x4 + c5 * x5
                dq[i, d] = c1 + (c2 * 2.0) * x + (c3 * 3.0) * x2 + (c4 * 4.0) * x3 \
                    + (c5 * 5.0) * x4
                ddq[i, d] = (c2 * 2.0) * 1.0 + ((c3 * 3.0) * 2.0) * x \
                    + ((c4 * 4.0) * 3.0) * x2 + ((c5 * 5.0) * 4.0) * x3
        offset += h[m]


@kernel
def _norm(v: np.ndarray) -> float:
    total = 0.0
    for d in range(v.size):
        total += v[d] * v[d]
    return math.sqrt(total)


@kernel
def _rest_end_geometry(dq: np.ndarray, ddq: np.ndarray) -> None:
    """At a rest end the tangent vanishes: take the neighbouring sample's geometry there."""
    K = dq.shape[0]
    top = 0.0
    for i in range(K):
        top = max(top, _norm(dq[i]))
    still = REST_FRACTION * max(top, 1e-300)
    first, last = _norm(dq[0]) <= still, _norm(dq[K - 1]) <= still
    if first:
        dq[0, :] = dq[1, :]
        ddq[0, :] = ddq[1, :]
    if last:
        dq[K - 1, :] = dq[K - 2, :]
        ddq[K - 1, :] = ddq[K - 2, :]


@kernel
def _speed_limits(dq: np.ndarray, ddq: np.ndarray, vmax: np.ndarray, a0: np.ndarray,
                  kd: np.ndarray, mvc: np.ndarray, budget: np.ndarray) -> None:
    """Maximum speed curve b (K,) and tangential acceleration budget (K,) at each sample."""
    n = dq.shape[1]
    a0_top = 0.0
    for d in range(n):
        a0_top = max(a0_top, a0[d])
    u = np.empty(n)
    for i in range(dq.shape[0]):
        speed = max(_norm(dq[i]), 1e-12)
        along = 0.0
        for d in range(n):
            u[d] = dq[i, d] / speed
            along += u[d] * ddq[i, d]
        best, top = np.inf, np.inf
        for d in range(n):
            kappa = abs((ddq[i, d] - u[d] * along) / (speed * speed))
            au = abs(u[d])
            b_vel = (vmax[d] / au) ** 2 if au > TANGENT_EPS else np.inf
            if kappa > TANGENT_EPS:
                root = (-kd[d] + math.sqrt(kd[d] ** 2 + 4.0 * kappa * a0[d])) / (2.0 * kappa)
            elif kd[d] > 0.0:
                root = a0[d] / kd[d]
            else:
                root = np.inf
            best = min(best, min(b_vel, root * root))
            if au > TANGENT_EPS:
                top = min(top, a0[d] / au)
        mvc[i] = best
        budget[i] = min(top, 1e6 * a0_top)


@kernel
def _traversal_time(t: np.ndarray, dq_raw_speed: np.ndarray, mvc: np.ndarray,
                    budget: np.ndarray) -> float:
    """Time along the samples under the speed curve and acceleration budget (running minima)."""
    K = t.size
    sigma = np.zeros(K)
    for i in range(1, K):
        sigma[i] = sigma[i - 1] + 0.5 * (dq_raw_speed[i] + dq_raw_speed[i - 1]) * (t[i] - t[i - 1])
    C = np.zeros(K)
    for i in range(1, K):
        C[i] = C[i - 1] + 0.5 * (budget[i] + budget[i - 1]) * (sigma[i] - sigma[i - 1])
    forward = np.empty(K)
    running = np.inf
    for i in range(K):
        running = min(running, mvc[i] - 2.0 * C[i])
        forward[i] = running + 2.0 * C[i]
    b = np.empty(K)
    running = np.inf
    for i in range(K - 1, -1, -1):
        running = min(running, mvc[i] + 2.0 * C[i])
        b[i] = max(min(forward[i], running - 2.0 * C[i]), 0.0)
    total = 0.0
    for i in range(K - 1):
        step = sigma[i + 1] - sigma[i]
        if step > 0.0:
            dt = 2.0 * step / (math.sqrt(b[i + 1]) + math.sqrt(b[i]))
            total += np.inf if math.isnan(dt) else dt
    return total


@kernel
def _position_excess(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Largest excursion past the position range, as a fraction of its width (>= 0)."""
    worst = 0.0
    for i in range(q.shape[0]):
        for d in range(q.shape[1]):
            worst = max(worst, max(lo[d] - q[i, d], q[i, d] - hi[d]) / (hi[d] - lo[d]))
    return worst


@kernel
def _quintic_segments(q: np.ndarray, v: np.ndarray, a_start: np.ndarray, a_end: np.ndarray,
                      T: np.ndarray, c: np.ndarray) -> None:
    """Quintic coefficients c (M, 6, n) of one reference (as ``segment_coefficients``).

    Waypoints q (M+1, n), velocities v (M+1, n), durations T (M,); the waypoint
    accelerations are the boundary ones at the ends and central differences inside.
    """
    M, n = T.size, q.shape[1]
    for m in range(M):
        h = T[m]
        for d in range(n):
            if m == 0:
                a0 = a_start[d]
            else:
                a0 = (v[m + 1, d] - v[m - 1, d]) / (T[m - 1] + T[m])
            if m == M - 1:
                a1 = a_end[d]
            else:
                a1 = (v[m + 2, d] - v[m, d]) / (T[m] + T[m + 1])
            p0, v0, p1, v1 = q[m, d], v[m, d], q[m + 1, d], v[m + 1, d]
            dp = p1 - p0 - v0 * h - 0.5 * a0 * h**2
            dv = v1 - v0 - a0 * h
            da = a1 - a0
            c[m, 0, d] = p0
            c[m, 1, d] = v0
            c[m, 2, d] = 0.5 * a0
            c[m, 3, d] = (10.0 * dp - 4.0 * dv * h + 0.5 * da * h**2) / h**3
            c[m, 4, d] = (-15.0 * dp + 7.0 * dv * h - da * h**2) / h**4
            c[m, 5, d] = (6.0 * dp - 3.0 * dv * h + 0.5 * da * h**2) / h**5


@kernel
def swarm_path_time_kernel(q: np.ndarray, velocities: np.ndarray, a_start: np.ndarray,
                           a_end: np.ndarray, durations: np.ndarray, tau: np.ndarray,
                           vmax: np.ndarray, a0: np.ndarray, kd: np.ndarray,
                           start_moving: bool, end_moving: bool, position_min: np.ndarray,
                           position_max: np.ndarray, penalty: float) -> np.ndarray:
    """(P,) :func:`path_time_kernel` from waypoints q (M+1, n), velocities (P, M+1, n) and
    durations (P, M): the quintic coefficients are built in the same loop."""
    P, M, n = durations.shape[0], durations.shape[1], q.shape[1]
    c = np.empty((P, M, 6, n))
    for p in range(P):
        _quintic_segments(q, velocities[p], a_start, a_end, durations[p], c[p])
    return path_time_kernel(c, durations, tau, vmax, a0, kd, start_moving, end_moving,
                            position_min, position_max, penalty)


@kernel
def path_time_kernel(c: np.ndarray, durations: np.ndarray, tau: np.ndarray,
                     vmax: np.ndarray, a0: np.ndarray, kd: np.ndarray, start_moving: bool,
                     end_moving: bool, position_min: np.ndarray, position_max: np.ndarray,
                     penalty: float) -> np.ndarray:
    """(P,) estimated traversal times of the swarm's references (coefficients (P, M, 6, n)).

    Same figure as :func:`ctc.planners.improved.reference.path_time_estimates`.
    """
    P, M, _, n = c.shape
    K = M * tau.size
    out = np.empty(P)
    q, dq, ddq = np.empty((K, n)), np.empty((K, n)), np.empty((K, n))
    t, raw, mvc, budget = np.empty(K), np.empty(K), np.empty(K), np.empty(K)
    for p in range(P):
        _sample_geometry(c[p], durations[p], tau, q, dq, ddq, t)
        for i in range(K):
            raw[i] = _norm(dq[i])
        _rest_end_geometry(dq, ddq)
        _speed_limits(dq, ddq, vmax, a0, kd, mvc, budget)
        if not start_moving:
            mvc[0] = min(mvc[0], 0.0)
        if not end_moving:
            mvc[K - 1] = min(mvc[K - 1], 0.0)
        total = _traversal_time(t, raw, mvc, budget)
        excess = _position_excess(q, position_min, position_max)
        out[p] = total * (1.0 + penalty * excess)
    return out


def warm_up() -> None:
    """Compile the objective kernel on a two-particle, two-segment swarm."""
    rng = np.random.default_rng(0)
    ones = np.ones(6)
    ones.flags.writeable = False  # the spec's limit vectors are read-only
    swarm_path_time_kernel(rng.standard_normal((3, 6)), rng.standard_normal((2, 3, 6)),
                           np.zeros(6), np.zeros(6), np.ones((2, 2)),
                           np.linspace(0.0, 1.0, 4), ones, ones, ones, False, False,
                           -2.0 * ones, 2.0 * ones, 1e3)
