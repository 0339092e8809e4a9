"""Smooth time laws: a moving-average (box FIR) filter on s(t), and its composition with a path.

The time-optimal law from :mod:`ctc.topp.retiming` switches the path acceleration abruptly
(bang-bang), so joint accelerations jump. Averaging s(t) over a sliding window of ``w``
seconds makes the path acceleration continuous and bounds the path jerk by the largest
change of acceleration within a window divided by ``w``. Averaging preserves convex bounds:
on a straight joint-space line every velocity, acceleration and derated-acceleration bound
of the filtered law is an average of values that kept it. On curved paths it holds up to the
path's curvature over one window; the planner checks the result exactly and slows it to its
critical scale if anything overshoots.

Boundary states that are not rest are kept exactly: the raw law starts at
``sigma0 = v0 w/2 + a0 w^2/12`` with speed ``v0 + a0 w/2`` and is extended before t = 0 by
a parabola of acceleration ``a0``; then the filtered law starts at s = 0 with speed v0 and
acceleration a0 (and symmetrically at the end).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ctc.core import polynomial
from ctc.core.path import JointPath
from ctc.core.trajectory import JointTrajectory
from ctc.topp.retiming import TimeOptimalLaw


@dataclass(frozen=True)
class PolynomialTimeLaw:
    """s(t) as a piecewise polynomial: ``breaks_s`` (B+1,) [s], ``coefficients`` (B, K+1)."""

    breaks_s: np.ndarray
    coefficients: np.ndarray

    @property
    def duration_s(self) -> float:
        return float(self.breaks_s[-1] - self.breaks_s[0])

    def evaluate(self, t: np.ndarray, order: int = 0) -> np.ndarray:
        """d^order s / dt^order at times t (K,), clipped to the law's domain."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), self.breaks_s[0],
                    self.breaks_s[-1])
        return polynomial.evaluate(self.breaks_s, self.coefficients[:, :, None], t, order)[:, 0]


@dataclass(frozen=True)
class BoundaryMotion:
    """Path speed [unit/s] and path acceleration [unit/s^2] at one end of the law."""

    speed: float = 0.0
    acceleration: float = 0.0


def window_offsets(window_s: float, start: BoundaryMotion, end: BoundaryMotion,
                   s_end: float) -> tuple[float, float, float, float]:
    """Where the raw law must start and end so the filtered one meets the boundary states.

    Returns (sigma_start, speed_start, sigma_end, speed_end) of the raw law.
    """
    w = window_s
    speed_0 = start.speed + start.acceleration * w / 2.0
    sigma_0 = start.speed * w / 2.0 + start.acceleration * w * w / 12.0
    speed_e = end.speed - end.acceleration * w / 2.0
    sigma_e = s_end - end.speed * w / 2.0 + end.acceleration * w * w / 12.0
    return sigma_0, speed_0, sigma_e, speed_e


def time_law_from_grid(grid: TimeOptimalLaw) -> PolynomialTimeLaw:
    """The piecewise-quadratic s(t) of a grid solution (constant sddot per interval)."""
    speed = np.sqrt(np.maximum(grid.b, 0.0))
    coefficients = np.stack([grid.s[:-1], speed[:-1], 0.5 * grid.sdd], axis=1)
    return PolynomialTimeLaw(grid.t.copy(), coefficients)


def _raw_state(law: PolynomialTimeLaw, t: np.ndarray, before: float, after: float,
               select: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
    """s, sdot, sddot and the running integral P(t) of the extended raw law at times t.

    Before the start the law continues as a parabola of acceleration ``before``; after the
    end, as one of acceleration ``after``. ``select`` (same shape as t) picks which piece's
    polynomial is used, so that a time that should sit exactly on a break (t = break + w - w
    in floating point) still uses the piece the caller means.
    """
    t0, t1 = law.breaks_s[0], law.breaks_s[-1]
    c = law.coefficients
    h = np.diff(law.breaks_s)
    # integral of each piece over its own length: sum c_k h^(k+1)/(k+1)
    powers = np.arange(c.shape[1])
    piece_integrals = np.sum(c * h[:, None] ** (powers + 1) / (powers + 1), axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(piece_integrals)])
    s0 = law.evaluate(np.array([t0]))[0]
    v0 = law.evaluate(np.array([t0]), 1)[0]
    s1 = law.evaluate(np.array([t1]))[0]
    v1 = law.evaluate(np.array([t1]), 1)[0]

    s = np.empty_like(t)
    v = np.empty_like(t)
    a = np.empty_like(t)
    P = np.empty_like(t)
    chooser = t if select is None else select
    pre = chooser < t0
    post = chooser >= t1
    mid = ~pre & ~post
    if np.any(mid):
        tm = t[mid]
        idx = polynomial.segment_index(law.breaks_s, chooser[mid])
        x = tm - law.breaks_s[idx]
        cc = c[idx]
        s[mid] = sum(cc[:, k] * x**k for k in range(c.shape[1]))
        v[mid] = sum(k * cc[:, k] * x ** (k - 1) for k in range(1, c.shape[1]))
        a[mid] = sum(k * (k - 1) * cc[:, k] * x ** (k - 2) for k in range(2, c.shape[1]))
        P[mid] = cumulative[idx] + sum(cc[:, k] * x ** (k + 1) / (k + 1)
                                       for k in range(c.shape[1]))
    if np.any(pre):
        x = t[pre] - t0
        s[pre] = s0 + v0 * x + 0.5 * before * x**2
        v[pre] = v0 + before * x
        a[pre] = before
        P[pre] = s0 * x + 0.5 * v0 * x**2 + before * x**3 / 6.0
    if np.any(post):
        x = t[post] - t1
        s[post] = s1 + v1 * x + 0.5 * after * x**2
        v[post] = v1 + after * x
        a[post] = after
        P[post] = cumulative[-1] + s1 * x + 0.5 * v1 * x**2 + after * x**3 / 6.0
    return s, v, a, P


def box_filtered(law: PolynomialTimeLaw, window_s: float, start_acceleration: float = 0.0,
                 end_acceleration: float = 0.0) -> PolynomialTimeLaw:
    """s_f(t) = (1/w) * integral of s over [t - w, t], on [t0, t1 + w], piecewise cubic.

    The result's breaks are the raw breaks and those shifted by w; its path acceleration
    is continuous and its path jerk is (sddot(t) - sddot(t - w)) / w.
    """
    w = float(window_s)
    if w <= 0.0:
        return law
    t0, t1 = law.breaks_s[0], law.breaks_s[-1]
    breaks = np.union1d(law.breaks_s, law.breaks_s + w)
    breaks = breaks[(breaks >= t0 - 1e-15) & (breaks <= t1 + w + 1e-15)]
    breaks = _dedupe(breaks)
    left = breaks[:-1]
    middle = 0.5 * (breaks[:-1] + breaks[1:])
    ext = (start_acceleration, end_acceleration)
    s_now, v_now, a_now, P_now = _raw_state(law, left, *ext, select=middle)
    s_back, v_back, a_back, P_back = _raw_state(law, left - w, *ext, select=middle - w)
    coefficients = np.stack([
        (P_now - P_back) / w,
        (s_now - s_back) / w,
        0.5 * (v_now - v_back) / w,
        (a_now - a_back) / (6.0 * w),
    ], axis=1)
    return PolynomialTimeLaw(breaks, coefficients)


def _dedupe(breaks: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Sorted breaks with any closer than ``tol`` to the previous kept one dropped
    (compiled, :func:`ctc.topp.kernels.kept_breaks`; :func:`dedupe_reference` is the loop
    it is tested against)."""
    from ctc.topp.kernels import kept_breaks

    values = np.ascontiguousarray(breaks, dtype=float)
    return values[kept_breaks(values, float(tol))]


def dedupe_reference(breaks: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Plain loop of :func:`_dedupe`."""
    keep = [0]
    for i in range(1, breaks.size):
        if breaks[i] - breaks[keep[-1]] > tol:
            keep.append(i)
    if keep[-1] != breaks.size - 1:
        keep[-1] = breaks.size - 1  # the end always stays
    return breaks[keep]


def crossing_times(law: PolynomialTimeLaw, levels: np.ndarray) -> np.ndarray:
    """Times at which a nondecreasing s(t) reaches each level.

    The piece is found from the values at the breaks; inside it, Newton steps on the
    piece's polynomial from a linear guess (the law is increasing there).
    """
    levels = np.atleast_1d(np.asarray(levels, dtype=float))
    if levels.size == 0:
        return levels
    at_breaks = np.concatenate([law.coefficients[:, 0], [law.evaluate(law.breaks_s[-1:])[0]]])
    idx = np.clip(np.searchsorted(at_breaks, levels, side="right") - 1, 0,
                  law.coefficients.shape[0] - 1)
    c = law.coefficients[idx]
    h = np.diff(law.breaks_s)[idx]
    span = at_breaks[idx + 1] - at_breaks[idx]
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(span > 0.0, (levels - at_breaks[idx]) / span * h, 0.0)
    powers = np.arange(c.shape[1])
    for _ in range(8):
        value = np.sum(c * x[:, None] ** powers, axis=1) - levels
        slope = np.sum(c[:, 1:] * powers[1:] * x[:, None] ** (powers[1:] - 1), axis=1)
        step = np.where(slope > 0.0, value / np.where(slope > 0.0, slope, 1.0), 0.0)
        x = np.clip(x - step, 0.0, h)
        if np.max(np.abs(step)) < 1e-15:
            break
    return law.breaks_s[idx] + x


MIN_KNOT_GAP_S = 2e-4

Geometry = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


def compose_quintic(geometry: Geometry, law: PolynomialTimeLaw, max_knot_spacing_s: float,
                    joint_names: tuple[str, ...] = (),
                    extra_knots_s: np.ndarray | None = None) -> JointTrajectory:
    """q(s(t)) as a C2 quintic-Hermite trajectory on the law's breaks and finer knots.

    ``geometry(s)`` returns q, q' and q'' (each (K, n)) at path coordinates s (K,). At every
    knot q, qd = q' sdot and qdd = q'' sdot^2 + q' sddot are exact; between knots the
    quintic follows the composite to O(h^6). ``extra_knots_s`` (e.g. the instants the
    waypoints are passed) are included so the trajectory is exact there.
    """
    # A quintic over a sliver of time amplifies rounding in its knot data by 1/h^3 in jerk:
    # keep knots at least MIN_KNOT_GAP_S apart (the composite is smooth across a dropped
    # break), keeping the extra knots (waypoint passages) and dropping breaks next to them.
    knots = _dedupe(law.breaks_s, MIN_KNOT_GAP_S)
    if extra_knots_s is not None and extra_knots_s.size:
        near = np.min(np.abs(knots[:, None] - extra_knots_s[None, :]), axis=1) < MIN_KNOT_GAP_S
        near[0] = near[-1] = False
        knots = np.union1d(knots[~near], extra_knots_s)
    knots = _subdivide(knots, max_knot_spacing_s)
    s = law.evaluate(knots)
    sd = law.evaluate(knots, 1)
    sdd = law.evaluate(knots, 2)
    q, dq, ddq = geometry(s)
    qd = dq * sd[:, None]
    qdd = ddq * sd[:, None] ** 2 + dq * sdd[:, None]
    return JointTrajectory.from_quintic_hermite(knots - knots[0], q, qd, qdd, joint_names)


def path_geometry(path: JointPath) -> Geometry:
    """The geometry function of a path in its own coordinate."""
    def geometry(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = np.clip(s, path.breaks[0], path.s_end)
        return path.evaluate(s, 0), path.evaluate(s, 1), path.evaluate(s, 2)

    return geometry


def _subdivide(knots: np.ndarray, max_spacing: float) -> np.ndarray:
    """Knots with every gap wider than ``max_spacing`` split evenly."""
    gaps = np.diff(knots)
    pieces = np.maximum(1, np.ceil(gaps / max_spacing - 1e-9)).astype(int)
    if np.all(pieces == 1):
        return knots
    owner = np.repeat(np.arange(gaps.size), pieces)
    step = np.arange(owner.size) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    inner = knots[owner] + gaps[owner] * step / pieces[owner]
    return np.append(inner, knots[-1])
