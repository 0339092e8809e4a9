"""Compiled critical durations of candidate quintic references (the replan's hot loop).

:func:`critical_durations_kernel` is :func:`ctc.planners.improved.reference.critical_durations`
(its tested reference) for coefficients already formed: each candidate's critical scale
from the dynamic critical function of Eq. 12 (with Eq. 9's derating) and its velocity and
jerk counterparts, sampled ``tau`` (S,) of each segment, times its length, penalised by how
far it leaves the position range. One loop over candidates, segments, samples and joints,
without the (P, M, S, 6) power tables of the numpy version: the critical reference of a
replan evaluates 32 candidates with it.
"""

from __future__ import annotations

import math

import numpy as np

from ctc.core.jit import kernel
from ctc.core.spec import ConstraintSpec


@kernel
def critical_durations_kernel(c: np.ndarray, durations_s: np.ndarray, tau: np.ndarray,
                              velocity_max: np.ndarray, acceleration_max: np.ndarray,
                              derating: np.ndarray, jerk_max: np.ndarray,
                              position_min: np.ndarray, position_max: np.ndarray,
                              penalty: float) -> np.ndarray:
    """(P,) critical durations of candidates with quintic coefficients c (P, M, 6, n) and
    segment durations (P, M) [s]; ``jerk_max`` (n,) empty when jerk is not limited. NaN
    where a candidate's figures are not finite."""
    P, M, _, n = c.shape
    out = np.empty(P)
    jerk = jerk_max.size > 0
    for p in range(P):
        lam = 0.0
        excess = 0.0
        finite = True
        total = 0.0
        for m in range(M):
            h = durations_s[p, m]
            total += h
            for s in range(tau.size):
                x = tau[s] * h
                speed2 = 0.0
                for d in range(n):
                    v = 5.0 * c[p, m, 5, d]
                    for j in range(4, 0, -1):
                        v = v * x + j * c[p, m, j, d]
                    speed2 += v * v
                speed = math.sqrt(speed2)
                for d in range(n):
                    q = c[p, m, 5, d]
                    v = 5.0 * c[p, m, 5, d]
                    a = 20.0 * c[p, m, 5, d]
                    for j in range(4, -1, -1):
                        q = q * x + c[p, m, j, d]
                    for j in range(4, 0, -1):
                        v = v * x + j * c[p, m, j, d]
                    for j in range(4, 1, -1):
                        a = a * x + j * (j - 1) * c[p, m, j, d]
                    ks = derating[d] * speed
                    A = acceleration_max[d]
                    scale = (ks + math.sqrt(ks * ks + 4.0 * A * abs(a))) / (2.0 * A)
                    scale = max(scale, abs(v) / velocity_max[d])
                    if jerk:
                        r = 60.0 * c[p, m, 5, d]
                        for j in range(4, 2, -1):
                            r = r * x + j * (j - 1) * (j - 2) * c[p, m, j, d]
                        scale = max(scale, math.pow(abs(r) / jerk_max[d], 1.0 / 3.0))
                    if not math.isfinite(scale) or not math.isfinite(q):
                        finite = False
                    lam = max(lam, scale)
                    span = position_max[d] - position_min[d]
                    excess = max(excess, (position_min[d] - q) / span, (q - position_max[d]) / span)
        out[p] = lam * total * (1.0 + penalty * excess) if finite else np.nan
    return out


def critical_durations_compiled(c: np.ndarray, durations_s: np.ndarray, spec: ConstraintSpec,
                                samples_per_segment: int, penalty: float) -> np.ndarray:
    """:func:`critical_durations_kernel` with ``spec``'s limits and ``samples_per_segment``
    samples of each segment (tau evenly in [0, 1])."""
    jerk = np.zeros(0) if spec.jerk_max_rad_s3 is None \
        else np.asarray(spec.jerk_max_rad_s3, dtype=float)
    return critical_durations_kernel(
        np.ascontiguousarray(c, dtype=float), np.ascontiguousarray(durations_s, dtype=float),
        np.linspace(0.0, 1.0, samples_per_segment),
        np.asarray(spec.velocity_max_rad_s, dtype=float),
        np.asarray(spec.acceleration_max_rad_s2, dtype=float),
        np.asarray(spec.velocity_derating_per_s, dtype=float), jerk,
        np.asarray(spec.position_min_rad, dtype=float),
        np.asarray(spec.position_max_rad, dtype=float), float(penalty))


def warm_up() -> None:
    """Compile the kernel for the arrays it is called with (with and without jerk)."""
    n = 2
    c = np.zeros((1, 1, 6, n))
    d = np.ones((1, 1))
    ones = np.ones(n)
    for jerk in (np.zeros(0), ones):
        critical_durations_kernel(c, d, np.linspace(0.0, 1.0, 4), ones, ones, ones * 0.0,
                                  jerk, -ones, ones, 1e3)


__all__ = ["critical_durations_compiled", "critical_durations_kernel", "warm_up"]
