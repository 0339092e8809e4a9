"""Geometric paths in joint space: q(s) for a path coordinate s in [0, s_end].

A path fixes where the arm goes; a time law s(t) then says when. Path-following planners
(the improved CTC's retiming, the Drake and toppra baselines) all take a :class:`JointPath`.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING

import numpy as np
from scipy.interpolate import CubicSpline

from ctc.core import polynomial
from ctc.errors import TrajectoryError

if TYPE_CHECKING:
    from ctc.core.spec import ConstraintSpec


class SplineBoundary(Enum):
    """End conditions of a cubic spline path through waypoints."""

    NOT_A_KNOT = "not-a-knot"   # toppra's SplineInterpolator default
    CLAMPED = "clamped"         # zero path derivative at both ends
    NATURAL = "natural"         # zero second derivative at both ends


class SplineKnots(Enum):
    """Where a spline through waypoints puts its knots on s in [0, 1]."""

    UNIFORM = "uniform"   # evenly spaced (toppra's SplineInterpolator examples)
    CHORD = "chord"       # by cumulative joint-space distance between waypoints


@dataclass(frozen=True)
class UserSpline:
    """A cubic spline as a toppra user builds it: end condition and knot placement."""

    boundary: SplineBoundary
    knots: SplineKnots

    @property
    def label(self) -> str:
        return f"{self.boundary.value}/{self.knots.value}"


# The four splines a toppra user picks from for rest-to-rest motion (scipy CubicSpline
# bc_type "clamped" or "not-a-knot", knots uniform or by chord length).
USER_SPLINES = tuple(UserSpline(b, k) for b in (SplineBoundary.CLAMPED,
                                                SplineBoundary.NOT_A_KNOT)
                     for k in (SplineKnots.UNIFORM, SplineKnots.CHORD))


def knot_positions(waypoints_rad: np.ndarray, knots: SplineKnots) -> np.ndarray:
    """(N,) path coordinates in [0, 1] of the waypoints (N, n) [rad] under ``knots``."""
    q = np.asarray(waypoints_rad, dtype=float)
    if knots is SplineKnots.UNIFORM:
        return np.linspace(0.0, 1.0, q.shape[0])
    chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    return chord / chord[-1]


@dataclass(frozen=True, eq=False)
class JointPath:
    """Piecewise polynomial q(s): ``breaks`` (M+1,) in s, ``coefficients`` (M, K+1, n).

    ``waypoint_s`` (N,) are the path coordinates at which the path passes the waypoints.
    """

    breaks: np.ndarray
    coefficients: np.ndarray
    waypoint_s: np.ndarray

    def __post_init__(self) -> None:
        breaks = polynomial.validate_breaks(self.breaks)
        object.__setattr__(self, "breaks", breaks)
        object.__setattr__(self, "coefficients",
                           polynomial.validate_coefficients(self.coefficients, breaks.size - 1))
        ws = np.array(self.waypoint_s, dtype=float)
        ws.flags.writeable = False
        object.__setattr__(self, "waypoint_s", ws)

    @property
    def s_end(self) -> float:
        return float(self.breaks[-1])

    @property
    def num_joints(self) -> int:
        return int(self.coefficients.shape[2])

    def __repr__(self) -> str:
        return (f"JointPath(s_end={self.s_end:.6g}, segments={self.coefficients.shape[0]}, "
                f"degree={self.coefficients.shape[1] - 1}, waypoints={self.waypoint_s.size})")

    def evaluate(self, s: np.ndarray, order: int = 0) -> np.ndarray:
        """(K, n) values of d^order q / ds^order at path coordinates s (K,)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if s.size and (s.min() < self.breaks[0] - 1e-12 or s.max() > self.s_end + 1e-12):
            raise TrajectoryError(f"path coordinate outside [0, {self.s_end}]", value=s)
        return polynomial.evaluate(self.breaks, self.coefficients,
                                   np.clip(s, self.breaks[0], self.s_end), order)

    def derivatives(self, s: np.ndarray, max_order: int = 3) -> list[np.ndarray]:
        """[q, q', q'', ...] up to ``max_order``, each (K, n), at path coordinates s."""
        return [self.evaluate(s, k) for k in range(max_order + 1)]


def segment_range_excess(path: JointPath, spec: ConstraintSpec) -> np.ndarray:
    """(M, n) how far [rad] each segment of each joint of ``path`` leaves ``spec``'s
    position range (<= 0 inside; exact: each segment's extrema are its end values and the
    real roots of its derivative)."""
    q_lo, q_hi = polynomial.segment_extrema(path.breaks, path.coefficients)
    return np.maximum(spec.position_min_rad[None, :] - q_lo,
                      q_hi - spec.position_max_rad[None, :])


def path_range_excess(path: JointPath, spec: ConstraintSpec) -> float:
    """How far [rad] ``path`` leaves ``spec``'s position range at worst (<= 0 inside,
    exact)."""
    return float(np.max(segment_range_excess(path, spec)))


def spline_path(waypoints_rad: np.ndarray, boundary: SplineBoundary = SplineBoundary.NOT_A_KNOT,
                waypoint_s: np.ndarray | None = None) -> JointPath:
    """A C2 cubic spline through waypoints (N, n); by default at uniform s in [0, 1].

    With the default end condition this is the path toppra's SplineInterpolator builds.
    """
    q = np.asarray(waypoints_rad, dtype=float)
    s = np.linspace(0.0, 1.0, q.shape[0]) if waypoint_s is None else np.asarray(waypoint_s)
    bc = boundary.value if q.shape[0] > 2 or boundary is not SplineBoundary.NOT_A_KNOT \
        else "clamped"
    spline = CubicSpline(s, q, bc_type=bc, axis=0)
    # scipy stores (4, M, n) in descending powers of the local coordinate.
    coefficients = np.transpose(spline.c[::-1], (1, 0, 2))
    return JointPath(s, coefficients, s)


def user_spline_path(waypoints_rad: np.ndarray, spline: UserSpline) -> JointPath:
    """The cubic spline ``spline`` through distinct waypoints (N, n) [rad]."""
    return spline_path(waypoints_rad, spline.boundary,
                       knot_positions(waypoints_rad, spline.knots))


def path_from_hermite(waypoint_s: np.ndarray, q: np.ndarray, dq: np.ndarray,
                      ddq: np.ndarray | None = None) -> JointPath:
    """Quintic (or cubic, without ``ddq``) Hermite path through waypoints (N, n).

    ``dq``/``ddq`` are the path derivatives at the waypoints, per unit of s.
    """
    s = polynomial.validate_breaks(waypoint_s)
    h = np.diff(s)
    if ddq is None:
        c = polynomial.cubic_hermite(h, q[:-1], dq[:-1], q[1:], dq[1:])
    else:
        c = polynomial.quintic_hermite(h, q[:-1], dq[:-1], ddq[:-1], q[1:], dq[1:], ddq[1:])
    return JointPath(s, c, s)


_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(8)
# Newton on sigma(s) = target: relative tolerance (times max(1, total)) and step limit.
NEWTON_TOLERANCE = 1e-14
NEWTON_STEPS = 12


class ArcLength:
    """Joint-space arc length sigma(s) = integral of ||q'(s)|| ds along a path, and back.

    Re-timing in arc length makes the constraint rows independent of how unevenly the
    path's own parameter runs (a straight joint-space line has q_sigma constant and
    q_sigma_sigma = 0 whatever its parameterisation), which keeps grid discretisation
    errors small. The path's tangent must not vanish inside (split it at stops first).
    """

    def __init__(self, path: JointPath, subdivisions: int = 16) -> None:
        self.path = path
        edges = [np.linspace(a, b, subdivisions + 1)[:-1]
                 for a, b in zip(path.breaks[:-1], path.breaks[1:])]
        self._edges = np.append(np.concatenate(edges), path.s_end)
        pieces = self._integrate(self._edges[:-1], self._edges[1:])
        self._cumulative = np.concatenate([[0.0], np.cumsum(pieces)])
        self._edge_speed = np.maximum(self._speed(self._edges), 1e-300)
        # tangent profiles by probe count: a pure function of the table, asked once per grid
        self._profiles: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    @property
    def total(self) -> float:
        """Arc length of the whole path [rad]."""
        return float(self._cumulative[-1])

    def _speed(self, s: np.ndarray) -> np.ndarray:
        """||q'(s)|| (K,) at path coordinates s inside the path (compiled)."""
        return polynomial.speed(self.path.breaks, self.path.coefficients,
                                np.clip(s, self.path.breaks[0], self.path.s_end))

    def _integrate(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Arc length (K,) on each [a_k, b_k] (8-point Gauss; the node speeds compiled)."""
        from ctc.core.kernels import node_speeds_kernel

        half = 0.5 * (b - a)
        speeds = node_speeds_kernel(
            np.ascontiguousarray(self.path.breaks), np.ascontiguousarray(self.path.coefficients),
            np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(b, dtype=float),
            _GAUSS_X)
        return half * (speeds @ _GAUSS_W)

    def integrate_reference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """numpy reference of the compiled arc length pieces (:meth:`_integrate`)."""
        half = 0.5 * (b - a)
        nodes = (0.5 * (a + b))[:, None] + half[:, None] * _GAUSS_X[None, :]
        speeds = np.linalg.norm(self.path.evaluate(nodes.reshape(-1), 1),
                                axis=1).reshape(nodes.shape)
        return half * (speeds @ _GAUSS_W)

    def sigma(self, s: np.ndarray) -> np.ndarray:
        """Arc length [rad] at path coordinates s (K,)."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.path.s_end)
        idx = np.clip(np.searchsorted(self._edges, s, side="right") - 1, 0,
                      self._edges.size - 2)
        return self._cumulative[idx] + self._integrate(self._edges[idx], s)

    def s_at(self, sigma: np.ndarray) -> np.ndarray:
        """Path coordinates (K,) at arc lengths sigma (Newton, to ~1e-13 rad; compiled,
        :meth:`s_at_reference` is the numpy form it is tested against)."""
        from ctc.core.kernels import arc_inverse_kernel

        sigma = np.clip(np.atleast_1d(np.asarray(sigma, dtype=float)), 0.0, self.total)
        return arc_inverse_kernel(
            np.ascontiguousarray(self.path.breaks), np.ascontiguousarray(self.path.coefficients),
            self._edges, self._cumulative, self._edge_speed, np.ascontiguousarray(sigma),
            _GAUSS_X, _GAUSS_W, NEWTON_TOLERANCE * max(1.0, self.total), NEWTON_STEPS)

    def s_at_reference(self, sigma: np.ndarray) -> np.ndarray:
        """numpy reference of :meth:`s_at`."""
        sigma = np.clip(np.atleast_1d(np.asarray(sigma, dtype=float)), 0.0, self.total)
        idx = np.clip(np.searchsorted(self._cumulative, sigma, side="right") - 1, 0,
                      self._edges.size - 2)
        lo, hi = self._edges[idx], self._edges[idx + 1]
        span = self._cumulative[idx + 1] - self._cumulative[idx]
        s = lo + _hermite_inverse_fraction(sigma - self._cumulative[idx], span, hi - lo,
                                           self._edge_speed[idx], self._edge_speed[idx + 1])
        s = np.clip(s, lo, hi)
        # Newton from the Hermite guess converges quadratically; where the speed varies
        # steeply inside a table interval it needs more steps, so iterate to tolerance.
        tolerance = NEWTON_TOLERANCE * max(1.0, self.total)
        for _ in range(NEWTON_STEPS):
            error = self._cumulative[idx] + self._integrate(lo, s) - sigma
            if np.max(np.abs(error)) <= tolerance:
                break
            speed = self._speed(s)
            step = np.where(speed > 0.0, error / np.where(speed > 0.0, speed, 1.0), 0.0)
            s = np.clip(s - step, lo, hi)
        return s

    def tangent_profile(self, probes_per_edge: int = 4) -> tuple[np.ndarray, np.ndarray]:
        """Arc length (K,) and unit tangent (K, n) on a fine sampling of the path (computed
        once per probe count; read-only)."""
        if probes_per_edge not in self._profiles:
            profile = self._tangent_profile(probes_per_edge)
            for x in profile:
                x.flags.writeable = False
            self._profiles[probes_per_edge] = profile
        return self._profiles[probes_per_edge]

    def _tangent_profile(self, probes_per_edge: int) -> tuple[np.ndarray, np.ndarray]:
        """Arc length (K,) and unit tangent (K, n) on a fine sampling of the path."""
        fractions = np.arange(probes_per_edge) / probes_per_edge
        widths = np.diff(self._edges)
        s = np.append((self._edges[:-1, None] + widths[:, None] * fractions).reshape(-1),
                      self.path.s_end)
        d1 = self.path.evaluate(s, 1)
        norm = np.maximum(np.linalg.norm(d1, axis=1, keepdims=True), 1e-300)
        return self.sigma(s), d1 / norm

    def geometry(self, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q (K, n), dq/dsigma and d2q/dsigma2 at arc lengths sigma (compiled;
        :meth:`geometry_reference` is the numpy form it is tested against)."""
        from ctc.core.kernels import arc_geometry_kernel

        s = self.s_at(sigma)
        return arc_geometry_kernel(np.ascontiguousarray(self.path.breaks),
                                   np.ascontiguousarray(self.path.coefficients),
                                   np.clip(s, self.path.breaks[0], self.path.s_end))

    def geometry_reference(self, sigma: np.ndarray
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """numpy reference of :meth:`geometry` (on :meth:`s_at_reference`)."""
        s = self.s_at_reference(sigma)
        q, d1, d2 = self.path.evaluate(s, 0), self.path.evaluate(s, 1), self.path.evaluate(s, 2)
        speed_sq = np.sum(d1 * d1, axis=1, keepdims=True)
        speed = np.sqrt(speed_sq)
        q_sigma = d1 / speed
        along = np.sum(d1 * d2, axis=1, keepdims=True) / speed_sq
        q_sigma_sigma = (d2 - d1 * along) / speed_sq
        return q, q_sigma, q_sigma_sigma


def _hermite_inverse_fraction(d_sigma: np.ndarray, span: np.ndarray, width: np.ndarray,
                              speed_lo: np.ndarray, speed_hi: np.ndarray) -> np.ndarray:
    """s - s_lo on one table interval from a cubic Hermite of s(sigma).

    ds/dsigma = 1/||q'|| at both ends, so the guess is accurate to O(h^4) and two Newton
    steps reach machine precision.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(span > 0.0, d_sigma / span, 0.0)
        m0 = span / speed_lo / np.where(width > 0.0, width, 1.0)
        m1 = span / speed_hi / np.where(width > 0.0, width, 1.0)
    x2, x3 = x * x, x * x * x
    frac = (x3 - 2 * x2 + x) * m0 + (-2 * x3 + 3 * x2) + (x3 - x2) * m1
    return np.nan_to_num(frac) * width


def arc_third_derivative(path: JointPath, s: np.ndarray) -> np.ndarray:
    """d3q/dsigma3 (K, n) at path coordinates s, from the path's first three derivatives.

    With L = ||dq/ds||: q_sigma = (dq/ds)/L, q_sigma_sigma = (d2q/ds2 - (dq/ds) L_s/L)/L^2,
    and one more derivative d/dsigma = (1/L) d/ds.
    """
    d1, d2, d3 = path.evaluate(s, 1), path.evaluate(s, 2), path.evaluate(s, 3)
    L = np.maximum(np.linalg.norm(d1, axis=1, keepdims=True), 1e-300)
    Lp = np.sum(d1 * d2, axis=1, keepdims=True) / L
    Lpp = (np.sum(d2 * d2, axis=1, keepdims=True) + np.sum(d1 * d3, axis=1, keepdims=True)) / L \
        - Lp**2 / L
    inner = d2 - d1 * Lp / L  # numerator of q_sigma_sigma
    d_inner = d3 - d2 * Lp / L - d1 * (Lpp / L - Lp**2 / L**2)
    derivative = d_inner / L**2 - 2.0 * inner * Lp / L**3  # d/ds of q_sigma_sigma
    return derivative / L
