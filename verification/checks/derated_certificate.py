"""A certificate for the seed's Eq. 9 demand ``g_i(t) = |qdd_i(t)| + k_i ||qd(t)||`` on a
piecewise polynomial: every instant proven within ``a_i,0`` (plus slack), or a violation
found, by adaptive subdivision with a second-order bound.

The candidates of :func:`verification.checks.derated_acceleration.exact_worst_points` (the
real roots of the squared stationarity condition) are exact in exact arithmetic, but where
qdd_i's and the speed's stationary points coincide (a joint turning at rest) the condition
has a root of high multiplicity, and its computed roots move by ~eps^(1/4): the demand can
then be under-reported by ~1e-5 relative. The certificate closes that gap.

On ``|t - m| <= r`` (m the midpoint of a sub-interval), Taylor's theorem for the
polynomials gives ``qdd_i(m + s) = c0 + c1 s + e_i(s)`` and ``qd(m + s) = v0 + v1 s + E(s)``
with ``|e_i| <= sum_{k>=2} |qdd_i^(k)(m)| r^k / k!`` and ``||E|| <= ||(sum_{k>=2}
|qd_j^(k)(m)| r^k / k!)_j||``. Both ``|c0 + c1 s|`` and ``||v0 + v1 s||`` are convex in s,
so their sum is largest at ``s = +-r``; hence

    g_i <= max_{s = +-r} (|c0 + c1 s| + k_i ||v0 + v1 s||) + |e_i| + k_i ||E||,

an upper bound that overestimates the maximum by O(r^2). Intervals whose bound exceeds the
allowed demand (and where no sample breaks it yet) are halved; each segment starts as one
interval, so the work follows the content, and past a budget the check raises an error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ctc.core.trajectory import JointTrajectory
from ur5e.torque_certificate import local_derivatives
from verification.errors import VerificationError


@dataclass
class DemandRecord:
    """Per joint (n,): the worst demand attained [rad/s^2], its time [s], qdd_i there
    [rad/s^2] and ``||qd||`` there [rad/s]; updated in place."""

    demand: np.ndarray
    time_s: np.ndarray
    acceleration: np.ndarray
    speed: np.ndarray

    def offer(self, demand: np.ndarray, times_s: np.ndarray, acceleration: np.ndarray,
              speed: np.ndarray) -> None:
        """Take the rows (K, n) of ``demand`` that beat the record (times (K,), speed (K,))."""
        if demand.shape[0] == 0:
            return
        k = np.argmax(demand, axis=0)
        joints = np.arange(demand.shape[1])
        better = demand[k, joints] > self.demand
        self.demand = np.where(better, demand[k, joints], self.demand)
        self.time_s = np.where(better, times_s[k], self.time_s)
        self.acceleration = np.where(better, acceleration[k, joints], self.acceleration)
        self.speed = np.where(better, speed[k], self.speed)


def _remainder(d: np.ndarray, err: np.ndarray, order: int, r: np.ndarray) -> np.ndarray:
    """(K, n) bound on the Taylor remainder after the linear term of derivative ``order``."""
    out = err[order] + err[order + 1] * r
    for k in range(2, d.shape[0] - order):
        out = out + (np.abs(d[order + k]) + err[order + k]) * r**k / math.factorial(k)
    return out


def demand_bounds(trajectory: JointTrajectory, k_per_s: np.ndarray, seg: np.ndarray,
                  a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, n) upper bounds of the Eq. 9 demand over ``[a, b]`` of segment ``seg`` (local
    times [s]), and (K, n) the demand at the midpoints (attained values)."""
    m = 0.5 * (a + b)
    # the radius from the rounded midpoint to both ends, so [m - r, m + r] covers [a, b]
    r = (np.maximum(b - m, m - a) * (1.0 + 1e-12))[:, None]
    d, err = local_derivatives(trajectory, seg, m, max(trajectory.degree + 1, 4))
    speed_remainder = np.linalg.norm(_remainder(d, err, 1, r), axis=1)[:, None]
    acc_remainder = _remainder(d, err, 2, r)
    upper = np.full(d[2].shape, -np.inf)
    for sign in (-1.0, 1.0):
        acc = np.abs(d[2] + sign * d[3] * r)
        speed = np.linalg.norm(d[1] + sign * d[2] * r, axis=1)[:, None]
        upper = np.maximum(upper, acc + k_per_s[None, :] * speed)
    upper = upper + acc_remainder + k_per_s[None, :] * speed_remainder
    # the roundings of the few operations above, relative to their terms
    upper = upper * (1.0 + 1e-14) + 1e-300
    mid_demand = np.abs(d[2]) + k_per_s[None, :] * np.linalg.norm(d[1], axis=1)[:, None]
    return upper, mid_demand


def certify_demand(trajectory: JointTrajectory, k_per_s: np.ndarray, allowed: np.ndarray,
                   gap: np.ndarray, record: DemandRecord, max_intervals: int) -> int:
    """Prove ``g_i(t) <= allowed[i]`` at every instant, or find a violation, refining
    ``record`` (the worst demand found) on the way; returns the intervals used.

    An interval is settled for joint i when its bound is within ``allowed[i]``, or when the
    record already breaks it and the bound is within ``gap[i]`` of the record. Raises
    :class:`VerificationError` past ``max_intervals``.
    """
    h = np.diff(trajectory.breaks_s)
    seg, a, b = np.arange(trajectory.num_segments), np.zeros(h.size), h.copy()
    processed = 0
    while seg.size:
        processed += seg.size
        upper, mid_demand = demand_bounds(trajectory, k_per_s, seg, a, b)
        mid = 0.5 * (a + b)
        d, _ = local_derivatives(trajectory, seg, mid, 3)
        record.offer(mid_demand, trajectory.breaks_s[seg] + mid, d[2],
                     np.linalg.norm(d[1], axis=1))
        settled = (upper <= allowed) | ((record.demand > allowed) & (upper <= record.demand + gap))
        open_ = ~settled.all(axis=1)
        if processed + 2 * int(open_.sum()) > max_intervals:
            k, i = np.unravel_index(int(np.argmax(np.where(settled, -np.inf, upper - allowed))),
                                    upper.shape)
            t = float(trajectory.breaks_s[seg[k]] + a[k])
            raise VerificationError(
                f"Eq. 9 demand not certified within {max_intervals} intervals: "
                f"{int(open_.sum())} still open, e.g. joint {int(i) + 1} near t = {t:.9g} s "
                f"(bound {upper[k, i]:.9g} rad/s^2 vs {allowed[i]:.9g} allowed)",
                name="acceleration_derated", value=t,
                expected=f"at most {max_intervals} intervals")
        seg, a, b, mid = seg[open_], a[open_], b[open_], mid[open_]
        if np.any((mid <= a) | (mid >= b)):
            raise VerificationError(
                "Eq. 9 demand cannot be certified: an interval cannot be split further (the "
                "demand touches the limit within rounding)", name="acceleration_derated",
                value=float(trajectory.breaks_s[seg[0]] + a[0]))
        seg, a, b = np.concatenate([seg, seg]), np.concatenate([a, mid]), np.concatenate([mid, b])
    return processed
