"""A certificate for joint torque on a piecewise polynomial trajectory: every instant of
every segment proven inside ``|tau_i| <= limit_i`` (or a violation found), by adaptive
subdivision with a rigorous curvature bound between samples.

On a sub-interval ``[a, b]`` of one segment (``h = b - a``) the torque ``f = tau_i(t)`` is
smooth, and the interpolation error formula gives, for every t in [a, b],

    f(t) = l(t) - f''(xi) (t - a)(b - t) / 2,   l the line through (a, f(a)), (b, f(b)),

so with ``[c_lo, c_hi]`` enclosing f'' on [a, b]:
``l(t) - max(c_hi, 0) (t-a)(b-t)/2 <= f(t) <= l(t) + max(-c_lo, 0) (t-a)(b-t)/2``.
The ends f(a), f(b) are the UR5e model's inverse dynamics (Drake) on the segment's own
polynomial (one-sided at breaks); the enclosure of f'' comes from the Newton-Euler
equations on interval jets (:mod:`ur5e.interval_dynamics`) fed with enclosures of q, qd,
qdd, jerk and snap over [a, b] (:func:`derivative_enclosures`: the polynomial's exact
Taylor expansion at the midpoint, so the enclosure is rigorous). The bound is second order
in h: near a maximum that touches the limit an interval of width ~ sqrt(8 slack / |f''|)
is proven.

What the proof rests on: IEEE-754 arithmetic (the enclosures are rounded outward, Horner
evaluations carry a bound on their rounding); Drake's end values, exact up to its own
rounding (~1e-13 N m, far below the 1e-6 N m tolerance); and the interval model computing
the same dynamics as the Drake plant, which the tests hold to 1e-9 N m at random states.

An interval is finished for joint i when its bound W on |tau_i| is within ``gap`` of the
largest |tau_i| attained at any sample so far and either ``W <= limit + slack`` (proven)
or a sample already breaks the limit (a violation; the bound then says how far the worst
can go). Otherwise it is halved (one new sample at the midpoint). Each segment starts as
one interval, so the work follows the trajectory's content (segments, curvature, closeness
to the limits), not its duration. When the work exceeds a budget the check raises an error
rather than pass. Finally the intervals that may still hold a larger |tau_i| than attained
are searched by a bounded scalar maximiser, for the worst value and its time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from ur5e.errors import TorqueCertificateError
from ur5e.interval_dynamics import torque_jets
from ur5e.intervals import Interval, Jet

if TYPE_CHECKING:
    from ur5e.model import UR5eModel

# Taylor orders needed: q .. qdd and their first two time derivatives (up to snap)
JET_ORDERS = 5
# floating-point rounding of a Horner evaluation, relative to sum |c_k| |s|^k, with room
HORNER_ROUNDING = 1e-14
# how many intervals are searched for the worst value per joint at the end
REFINED_INTERVALS_PER_JOINT = 4
REFINE_XATOL_S = 1e-10


class PiecewisePolynomial(Protocol):
    """A joint trajectory q(t) as polynomial segments (what the certificate reads of it):
    breaks (M+1,) [s] and, per derivative order o, coefficients (M, degree+1-o, n) in the
    local time of each segment, lowest power first."""

    @property
    def breaks_s(self) -> np.ndarray: ...

    @property
    def num_segments(self) -> int: ...

    @property
    def num_joints(self) -> int: ...

    @property
    def degree(self) -> int: ...

    def derivative_coefficients(self, order: int) -> np.ndarray: ...


@dataclass(frozen=True)
class TorqueCertificate:
    """Per joint (n,): the worst attained torque [N m] (signed) and its time [s], the
    certified bound on |tau| over the whole trajectory [N m], and the work done."""

    worst_Nm: np.ndarray
    worst_time_s: np.ndarray
    bound_Nm: np.ndarray
    intervals: int
    samples: int
    depth: int


@dataclass
class Subintervals:
    """Active sub-intervals: segment index, local ends [s] and the torques there (K, n)."""

    seg: np.ndarray
    a: np.ndarray
    b: np.ndarray
    tau_a: np.ndarray
    tau_b: np.ndarray

    def take(self, keep: np.ndarray) -> Subintervals:
        return Subintervals(self.seg[keep], self.a[keep], self.b[keep], self.tau_a[keep],
                          self.tau_b[keep])


def local_derivatives(trajectory: PiecewisePolynomial, seg: np.ndarray, s: np.ndarray,
                      orders: int) -> tuple[np.ndarray, np.ndarray]:
    """Derivatives 0..orders-1 (orders, K, n) of each segment ``seg`` (K,) at local time
    ``s`` (K,) [s], and a bound (orders, K, n) on their floating-point rounding (compiled,
    :func:`ur5e.derivative_kernels.horner_with_rounding`; bit for bit
    :func:`local_derivatives_reference`)."""
    from ur5e.derivative_kernels import horner_with_rounding

    K, n = seg.size, trajectory.num_joints
    out = np.zeros((orders, K, n))
    err = np.zeros((orders, K, n))
    seg = np.ascontiguousarray(seg, dtype=np.int64)
    s = np.ascontiguousarray(s, dtype=float)
    for o in range(min(orders, trajectory.degree + 1)):
        c = trajectory.derivative_coefficients(o)
        horner_with_rounding(c, seg, s, HORNER_ROUNDING * (c.shape[1] + 1), out[o], err[o])
    return out, err


def local_derivatives_reference(trajectory: PiecewisePolynomial, seg: np.ndarray,
                                s: np.ndarray, orders: int) -> tuple[np.ndarray, np.ndarray]:
    """The plain numpy form of :func:`local_derivatives`."""
    K, n = seg.size, trajectory.num_joints
    out = np.zeros((orders, K, n))
    err = np.zeros((orders, K, n))
    for o in range(min(orders, trajectory.degree + 1)):
        c = trajectory.derivative_coefficients(o)[seg]  # (K, deg+1-o, n)
        value = c[:, -1, :].copy()
        size = np.abs(value)
        for k in range(c.shape[1] - 2, -1, -1):
            value = value * s[:, None] + c[:, k, :]
            size = size * np.abs(s)[:, None] + np.abs(c[:, k, :])
        out[o], err[o] = value, HORNER_ROUNDING * (c.shape[1] + 1) * size
    return out, err


def derivative_enclosures(trajectory: PiecewisePolynomial, seg: np.ndarray, a: np.ndarray,
                          b: np.ndarray) -> list[Interval]:
    """Enclosures (orders 0..4, each (K, n)) of q .. snap over ``[a, b]`` of segment ``seg``.

    A polynomial equals its Taylor expansion at the midpoint m: over ``|t - m| <= r``,
    ``p^(o)(t)`` lies within ``p^(o)(m) +- sum_{k>=1} |p^(o+k)(m)| r^k / k!`` (the sums
    compiled, :func:`ur5e.derivative_kernels.taylor_radius`; bit for bit
    :func:`derivative_enclosures_reference`).
    """
    from ur5e.derivative_kernels import taylor_radius

    m, r = _midpoints_radii(a, b)
    orders = max(trajectory.degree + 1, JET_ORDERS)
    d, err = local_derivatives(trajectory, seg, m, orders)
    # r^k as numpy's power computes it, k! exactly: the kernel only multiplies and sums
    r_powers = np.stack([np.ones(r.shape[0]), *(r[:, 0] ** k for k in range(1, orders))])
    factorials = np.array([float(math.factorial(k)) for k in range(orders)])
    return [Interval.around(d[o], taylor_radius(d, err, r_powers, factorials, o))
            for o in range(JET_ORDERS)]


def derivative_enclosures_reference(trajectory: PiecewisePolynomial, seg: np.ndarray,
                                    a: np.ndarray, b: np.ndarray) -> list[Interval]:
    """The plain numpy form of :func:`derivative_enclosures`."""
    m, r = _midpoints_radii(a, b)
    orders = trajectory.degree + 1
    d, err = local_derivatives_reference(trajectory, seg, m, max(orders, JET_ORDERS))
    out = []
    for o in range(JET_ORDERS):
        radius = err[o].copy()
        for k in range(1, d.shape[0] - o):
            radius += (np.abs(d[o + k]) + err[o + k]) * r**k / math.factorial(k)
        out.append(Interval.around(d[o], radius))
    return out


def _midpoints_radii(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Midpoints (K,) of ``[a, b]`` and radii (K, 1) from the rounded midpoint to both
    ends, widened so that ``[m - r, m + r]`` covers ``[a, b]``."""
    m = 0.5 * (a + b)
    return m, (np.maximum(b - m, m - a) * (1.0 + 1e-12))[:, None]


def curvature_enclosure(trajectory: PiecewisePolynomial, ivs: Subintervals, payload_kg: float,
                        payload_p_TP_m: tuple[float, float, float],
                        ) -> tuple[np.ndarray, np.ndarray]:
    """(K, n) lower and upper bounds of d^2 tau / dt^2 over each interval [N m/s^2]."""
    e = derivative_enclosures(trajectory, ivs.seg, ivs.a, ivs.b)

    def column(x: Interval, i: int) -> Interval:
        return Interval(x.lo[:, i], x.hi[:, i])

    n = trajectory.num_joints
    q = [Jet(column(e[0], i), column(e[1], i), column(e[2], i)) for i in range(n)]
    qd = [Jet(column(e[1], i), column(e[2], i), column(e[3], i)) for i in range(n)]
    qdd = [Jet(column(e[2], i), column(e[3], i), column(e[4], i)) for i in range(n)]
    tau = torque_jets(q, qd, qdd, payload_kg, payload_p_TP_m)
    lo = np.zeros((ivs.seg.size, n))
    hi = np.zeros((ivs.seg.size, n))
    for i, t in enumerate(tau):
        if isinstance(t, Jet):
            lo[:, i], hi[:, i] = t.d2.lo, t.d2.hi
    return lo, hi


def envelope(tau_a: np.ndarray, tau_b: np.ndarray, h: np.ndarray, c_lo: np.ndarray,
             c_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, n) upper and lower bounds of tau on each interval from its end values and its
    curvature enclosure: the extremes of ``l(x) +- c h^2 x (1 - x) / 2`` over x in [0, 1]."""
    h2 = (h * h)[:, None]
    return (_quadratic_max(tau_a, tau_b, np.maximum(-c_lo, 0.0) * h2),
            -_quadratic_max(-tau_a, -tau_b, np.maximum(c_hi, 0.0) * h2))


def _quadratic_max(fa: np.ndarray, fb: np.ndarray, bulge: np.ndarray) -> np.ndarray:
    """max over x in [0, 1] of ``fa + (fb - fa) x + bulge x (1 - x) / 2`` (bulge >= 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(bulge > 0.0, np.clip(0.5 + (fb - fa) / bulge, 0.0, 1.0), 0.0)
    value = fa + (fb - fa) * x + 0.5 * bulge * x * (1.0 - x)
    top = np.maximum(np.maximum(fa, fb), value)
    # the few roundings of this formula, relative to its terms
    return top + 1e-15 * (np.abs(fa) + np.abs(fb) + bulge)


class _Attained:
    """The largest |tau_i| seen at any sample, per joint: signed value and time [s]."""

    def __init__(self, n: int) -> None:
        self.value = np.zeros(n)
        self.time_s = np.zeros(n)
        self.magnitude = np.full(n, -np.inf)

    def offer(self, tau: np.ndarray, times_s: np.ndarray) -> None:
        if tau.shape[0] == 0:
            return
        k = np.argmax(np.abs(tau), axis=0)
        joints = np.arange(tau.shape[1])
        best = np.abs(tau[k, joints])
        better = best > self.magnitude
        self.magnitude = np.where(better, best, self.magnitude)
        self.value = np.where(better, tau[k, joints], self.value)
        self.time_s = np.where(better, times_s[k], self.time_s)


def certify_torque(trajectory: PiecewisePolynomial, model: UR5eModel,
                   allowed_Nm: np.ndarray, gap_Nm: np.ndarray, max_intervals: int,
                   segments: np.ndarray | None = None, refine: bool = True,
                   ) -> TorqueCertificate:
    """Prove ``|tau_i(t)| <= allowed_Nm[i]`` at every instant, or find where it fails.

    ``allowed_Nm`` (n,) is each limit with its tolerance, ``gap_Nm`` (n,) how close the
    certified bound must come to the worst attained value; ``model`` a ``UR5eModel``.
    Only ``segments`` (indices; default all) are certified; ``refine=False`` skips the final
    search for the worst value (the verdict and bound do not need it). Raises
    :class:`TorqueCertificateError` when more than ``max_intervals`` intervals are needed.
    """
    n = trajectory.num_joints
    x, y, z = model.handles.payload_p_TP_m
    payload_p = (float(x), float(y), float(z))
    seg = np.arange(trajectory.num_segments) if segments is None else np.asarray(segments)
    M = seg.size
    h = np.diff(trajectory.breaks_s)[seg]
    zeros = np.zeros(M)
    ivs = Subintervals(seg, zeros, h.copy(), _torques(trajectory, model, seg, zeros),
                     _torques(trajectory, model, seg, h))
    attained = _Attained(n)
    breaks = trajectory.breaks_s
    attained.offer(np.vstack([ivs.tau_a, ivs.tau_b]),
                   np.concatenate([breaks[seg], breaks[seg + 1]]))
    bound = np.full(n, -np.inf)
    done: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    processed, samples, depth = 0, 2 * M, 0
    while ivs.seg.size:
        processed += ivs.seg.size
        c_lo, c_hi = curvature_enclosure(trajectory, ivs, model.payload_kg, payload_p)
        upper, lower = envelope(ivs.tau_a, ivs.tau_b, ivs.b - ivs.a, c_lo, c_hi)
        bound_w = np.maximum(upper, -lower)
        settled = ((bound_w <= attained.magnitude + gap_Nm)
                   & ((bound_w <= allowed_Nm) | (attained.magnitude > allowed_Nm)))
        finished = settled.all(axis=1)
        if processed + 2 * int((~finished).sum()) > max_intervals:
            _over_budget(trajectory, ivs.take(~finished), bound_w[~finished], allowed_Nm,
                         max_intervals)
        if finished.any():
            bound = np.maximum(bound, bound_w[finished].max(axis=0))
            done.append((ivs.seg[finished], ivs.a[finished], ivs.b[finished],
                         bound_w[finished]))
        ivs = _halve(trajectory, model, ivs.take(~finished), attained)
        samples += ivs.seg.size // 2
        depth += 1
    if refine and done:
        seg_d, a_d, b_d, w_d = (np.concatenate(x) for x in zip(*done))
        _refine_worst(trajectory, model, attained, seg_d, a_d, b_d, w_d)
    return TorqueCertificate(attained.value, attained.time_s, np.maximum(bound,
                             attained.magnitude), processed, samples, depth)


def coarse_torque_bound(trajectory: PiecewisePolynomial, model: UR5eModel,
                        starts: np.ndarray) -> np.ndarray:
    """(G, n) bound on |tau| [N m] over each group of segments ``starts[g]`` ..
    ``starts[g+1] - 1`` (the last group runs to the end): the Newton-Euler equations on the
    hull of each group's enclosures of q, qd and qdd (values only, zeroth order; the
    compiled :func:`ur5e.interval_kernels.torque_magnitude_bound`). Rigorous
    at any smoothness; loose where qdd sweeps a wide range within a group."""
    seg = np.arange(trajectory.num_segments)
    e = derivative_enclosures(trajectory, seg, np.zeros(seg.size), np.diff(trajectory.breaks_s))
    hulls = [(np.minimum.reduceat(x.lo, starts, axis=0), np.maximum.reduceat(x.hi, starts,
                                                                             axis=0))
             for x in e[:3]]
    q, qd, qdd = (Interval(lo, hi) for lo, hi in hulls)
    x, y, z = model.handles.payload_p_TP_m
    # compiled; torque_magnitude_bound_reference is the same bound in numpy, bit for bit
    # imported here: numba (and with it scipy) loads only when a bound is computed
    from ur5e.interval_kernels import torque_magnitude_bound

    return torque_magnitude_bound(q, qd, qdd, model.payload_kg, (float(x), float(y), float(z)))


def _halve(trajectory: PiecewisePolynomial, model: UR5eModel, ivs: Subintervals,
           attained: _Attained) -> Subintervals:
    """Each interval split at its midpoint (one new torque sample each)."""
    if ivs.seg.size == 0:
        return ivs
    mid = 0.5 * (ivs.a + ivs.b)
    if np.any((mid <= ivs.a) | (mid >= ivs.b)):
        k = int(np.flatnonzero((mid <= ivs.a) | (mid >= ivs.b))[0])
        raise TorqueCertificateError(
            f"torque cannot be certified on segment {int(ivs.seg[k])} near t = "
            f"{trajectory.breaks_s[ivs.seg[k]] + ivs.a[k]:.17g} s: the interval cannot be "
            "split further (the torque touches the limit within rounding)",
            time_s=float(trajectory.breaks_s[ivs.seg[k]] + ivs.a[k]))
    tau_m = _torques(trajectory, model, ivs.seg, mid)
    attained.offer(tau_m, trajectory.breaks_s[ivs.seg] + mid)
    return Subintervals(np.concatenate([ivs.seg, ivs.seg]), np.concatenate([ivs.a, mid]),
                      np.concatenate([mid, ivs.b]), np.vstack([ivs.tau_a, tau_m]),
                      np.vstack([tau_m, ivs.tau_b]))


def _torques(trajectory: PiecewisePolynomial, model: UR5eModel, seg: np.ndarray,
             s: np.ndarray) -> np.ndarray:
    """(K, n) inverse dynamics on segment ``seg`` (K,) at local time ``s`` (K,) [s]."""
    d, _ = local_derivatives(trajectory, seg, s, 3)
    return model.inverse_dynamics_batch(d[0], d[1], d[2])


def _refine_worst(trajectory: PiecewisePolynomial, model: UR5eModel, attained: _Attained,
                  seg: np.ndarray, a: np.ndarray, b: np.ndarray, w: np.ndarray) -> None:
    """Search the intervals that may hold a larger |tau_i| than attained, largest bound first."""
    from scipy.optimize import minimize_scalar

    for i in range(trajectory.num_joints):
        order = np.argsort(w[:, i])[::-1][:REFINED_INTERVALS_PER_JOINT]
        for k in order:
            if w[k, i] <= attained.magnitude[i] or b[k] - a[k] <= 2.0 * REFINE_XATOL_S:
                continue
            torque_at = _segment_torque(trajectory, model, int(seg[k]))
            found = minimize_scalar(lambda s, f=torque_at, i=i: -abs(float(f(s)[i])),
                                    bounds=(a[k], b[k]), method="bounded",
                                    options={"xatol": REFINE_XATOL_S})
            s = float(found.x)
            attained.offer(torque_at(s)[None, :],
                           np.array([trajectory.breaks_s[seg[k]] + s]))


def _segment_torque(trajectory: PiecewisePolynomial, model: UR5eModel, seg: int):
    """tau(s) (n,) [N m] on segment ``seg`` at local time s [s], for a scalar search."""
    coefficients = [trajectory.derivative_coefficients(o)[seg] for o in range(3)]

    def torque_at(s: float) -> np.ndarray:
        q, qd, qdd = (np.polynomial.polynomial.polyval(s, c)[None, :] for c in coefficients)
        return model.inverse_dynamics_batch(q, qd, qdd)[0]

    return torque_at


def _over_budget(trajectory: PiecewisePolynomial, ivs: Subintervals, bound_w: np.ndarray,
                 allowed_Nm: np.ndarray, max_intervals: int) -> None:
    k, i = np.unravel_index(int(np.argmax(bound_w - allowed_Nm)), bound_w.shape)
    t = float(trajectory.breaks_s[ivs.seg[k]] + ivs.a[k])
    raise TorqueCertificateError(
        f"torque not certified within {max_intervals} intervals: {ivs.seg.size} still open, "
        f"e.g. joint {int(i) + 1} near t = {t:.9g} s (bound {bound_w[k, i]:.9g} N m vs "
        f"{allowed_Nm[i]:.9g} N m allowed)", time_s=t, budget=max_intervals)
