"""Geometric paths in joint space: q(s) for a path coordinate s in [0, s_end].

A path fixes where the arm goes; a time law s(t) then says when. Path-following planners
(the improved CTC's retiming, the Drake and toppra baselines) all take a :class:`JointPath`.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
from scipy.interpolate import CubicSpline

from ctc import polynomial
from ctc.errors import TrajectoryError


class SplineBoundary(Enum):
    """End conditions of a cubic spline path through waypoints."""

    NOT_A_KNOT = "not-a-knot"   # toppra's SplineInterpolator default
    CLAMPED = "clamped"         # zero path derivative at both ends
    NATURAL = "natural"         # zero second derivative at both ends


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
