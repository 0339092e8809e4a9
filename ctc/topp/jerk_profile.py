"""The time-optimal jerk-limited rest-to-rest motion along one coordinate, in closed form.

Along a coordinate x from rest at 0 to rest at ``distance`` D under |xd| <= V, |xdd| <= A,
|xddd| <= J, the time-optimal motion is the symmetric seven-phase profile (jerk +J, 0, -J,
cruise, -J, 0, +J). Accelerating from rest to a peak speed v takes T(v) = v/A + A/J when v
reaches A^2/J (the acceleration saturates) and 2 sqrt(v/J) otherwise, covering
d(v) = v T(v) / 2. Time falls as v rises, so the optimum takes the largest v <= V with
2 d(v) <= D:

* 2 d(V) <= D: v = V, with a cruise of (D - 2 d(V)) / V;
* otherwise 2 d(v) = D: v^2/A + v A/J = D when v >= A^2/J, else v = (D sqrt(J) / 2)^(2/3).

For a straight line in joint space q = q0 + x u (unit u) with per-joint limits v_i, a_i,
j_i, the limits along x are V = min v_i/|u_i|, A = min a_i/|u_i|, J = min j_i/|u_i|, and
this profile is the line's time-optimal jerk-limited motion: the phase-synchronised
optimum of Berscheid and Kroeger's ruckig.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ctc.core.validate import Rule, check_fields
from ctc.errors import ProblemError
from ctc.topp.smoothing import PolynomialTimeLaw


@dataclass(frozen=True)
class LineLimits:
    """Limits along one coordinate: speed [unit/s], acceleration [unit/s^2], jerk [unit/s^3]."""

    speed: float
    acceleration: float
    jerk: float

    def __post_init__(self) -> None:
        check_fields(self, Rule.POSITIVE, "speed", "acceleration", "jerk")


def acceleration_phase_s(peak_speed: float, limits: LineLimits) -> float:
    """Time [s] to accelerate from rest to ``peak_speed`` (and back to rest at the end)."""
    A, J = limits.acceleration, limits.jerk
    if peak_speed >= A * A / J:
        return peak_speed / A + A / J
    return 2.0 * np.sqrt(peak_speed / J)


def peak_speed(distance: float, limits: LineLimits) -> float:
    """The optimal profile's peak speed: the largest v <= V with 2 d(v) <= ``distance``."""
    V, A, J = limits.speed, limits.acceleration, limits.jerk
    if V * acceleration_phase_s(V, limits) <= distance:
        return V
    # With the acceleration saturating: v^2 / A + v A / J = D.
    ratio = A / J
    v = 0.5 * A * (-ratio + np.sqrt(ratio * ratio + 4.0 * distance / A))
    if v >= A * A / J:
        return float(v)
    # Without: 2 v sqrt(v / J) = D.
    return float((0.5 * distance * np.sqrt(J)) ** (2.0 / 3.0))


def jerk_phases(distance: float, limits: LineLimits) -> list[tuple[float, float]]:
    """(duration [s], jerk [unit/s^3]) of the seven phases, zero-length phases dropped."""
    v = peak_speed(distance, limits)
    A, J = limits.acceleration, limits.jerk
    ramp = min(A / J, np.sqrt(v / J))
    hold = max(v / A - A / J, 0.0) if v >= A * A / J else 0.0
    cruise = max(distance / v - acceleration_phase_s(v, limits), 0.0)
    phases = [(ramp, J), (hold, 0.0), (ramp, -J), (cruise, 0.0), (ramp, -J), (hold, 0.0),
              (ramp, J)]
    return [(h, j) for h, j in phases if h > 0.0]


def rest_to_rest_law(distance: float, limits: LineLimits) -> PolynomialTimeLaw:
    """The time-optimal jerk-limited law x(t) from rest at 0 to rest at ``distance``.

    Piecewise cubic; each phase's coefficients come from the exact state (x, xd, xdd) at
    its start, so the law is C2 and ends at ``distance`` up to rounding.
    """
    if not distance > 0.0:
        raise ProblemError(f"a rest-to-rest distance must be > 0, got {distance!r}",
                           name="distance", value=distance, limit=0.0)
    phases = jerk_phases(distance, limits)
    x = xd = xdd = 0.0
    coefficients, breaks = [], [0.0]
    for h, j in phases:
        coefficients.append([x, xd, 0.5 * xdd, j / 6.0])
        x, xd, xdd = (x + xd * h + 0.5 * xdd * h * h + j * h**3 / 6.0,
                      xd + xdd * h + 0.5 * j * h * h, xdd + j * h)
        breaks.append(breaks[-1] + h)
    return PolynomialTimeLaw(np.array(breaks), np.array(coefficients))


__all__ = ["LineLimits", "jerk_phases", "peak_speed", "rest_to_rest_law"]
