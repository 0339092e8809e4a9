"""The limit rows at one point of the reference: the Eq. 14 interval of the paper.

With the reference played as q(t) = q_ref(sigma(t)) and b = sigma_dot^2, every acceleration
limit (Eq. 3, and the velocity-derated Eq. 9) and every torque limit is a row
``lo + kappa sqrt(b) <= alpha sigma_ddot + beta b <= hi - kappa sqrt(b)`` (the rows of
:mod:`ctc.topp.retiming`, along the reference in its own time), so at the current sigma and
b they give the path-acceleration bounds of Eq. 14,

    r_lb(sigma, b) <= sigma_ddot <= r_ub(sigma, b),

which need not have opposite signs: right after a limit drop in a braking phase both are
positive (the arm must speed up along the reference to keep its deceleration inside the new
limit), in an accelerating phase both are negative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ctc.core.spec import ConstraintSpec
from ctc.errors import ProblemError
from ctc.online.scaling_filter.limits import LimitsInForce
from ctc.topp.retiming import ALPHA_EPS
from ur5e.model import UR5eModel


@dataclass(frozen=True)
class PointRows:
    """The limit rows at one reference point: each (R,); ``scale`` normalises each row."""

    alpha: np.ndarray
    beta: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    kappa: np.ndarray
    scale: np.ndarray
    b_max: float


def rate_interval(rows: PointRows, b: float, slack: np.ndarray) -> tuple[float, float, float]:
    """Eq. 14 at b: (r_lb, r_ub, still_excess) for sigma_ddot.

    ``slack`` (R,) widens each row (the spec's tolerance). Rows with alpha = 0 do not bound
    sigma_ddot; ``still_excess`` is how far (normalised) they are broken at b already.
    """
    x = math.sqrt(b) if b > 0.0 else 0.0
    common = rows.beta * b + rows.kappa * x
    low = rows.lo - slack + 2.0 * rows.kappa * x - common     # alpha*sdd >= low
    high = rows.hi + slack - common                           # alpha*sdd <= high
    alpha = rows.alpha
    if float(np.min(np.abs(alpha))) > ALPHA_EPS:
        pos = alpha > 0.0
        lower = np.where(pos, low, high) / alpha
        upper = np.where(pos, high, low) / alpha
        return float(lower.max()), float(upper.min()), 0.0
    moving = np.abs(alpha) > ALPHA_EPS
    a = np.where(moving, alpha, 1.0)
    pos = a > 0.0
    lower = np.where(moving, np.where(pos, low, high) / a, -np.inf)
    upper = np.where(moving, np.where(pos, high, low) / a, np.inf)
    broken = np.where(moving, 0.0, np.maximum(low, -high) / rows.scale)
    return float(lower.max()), float(upper.min()), float(max(broken.max(), 0.0))


def row_excess(rows: PointRows, b: float, sdd: float) -> float:
    """Worst normalised excess of every row and the velocity limit at (b, sigma_ddot)."""
    x = math.sqrt(max(b, 0.0))
    value = rows.alpha * sdd + rows.beta * b
    over = np.maximum(value + rows.kappa * x - rows.hi, rows.lo + rows.kappa * x - value)
    worst = float(np.max(over / rows.scale))
    if math.isfinite(rows.b_max) and b > rows.b_max:
        worst = max(worst, math.sqrt(b / rows.b_max) - 1.0)
    return max(worst, 0.0)


def least_excess_rate(rows: PointRows, b: float) -> float:
    """The sigma_ddot with the smallest worst normalised row excess at b (1-D minimax).

    Each row's normalised excess is linear in sigma_ddot; the worst is convex piecewise
    linear and its minimum lies where a rising and a falling line cross.
    """
    x = math.sqrt(max(b, 0.0))
    moving = np.abs(rows.alpha) > ALPHA_EPS
    if not np.any(moving):
        return 0.0
    al, be = rows.alpha[moving], rows.beta[moving]
    hi, lo, ka, sc = rows.hi[moving], rows.lo[moving], rows.kappa[moving], rows.scale[moving]
    # upper side: (al sdd + be b + ka x - hi)/sc ; lower side: (lo + ka x - al sdd - be b)/sc
    slope = np.concatenate([al / sc, -al / sc])
    offset = np.concatenate([(be * b + ka * x - hi) / sc, (lo + ka * x - be * b) / sc])
    rising, falling = slope > 0.0, slope < 0.0
    s_r, o_r = slope[rising], offset[rising]
    s_f, o_f = slope[falling], offset[falling]
    cross = (o_f[None, :] - o_r[:, None]) / (s_r[:, None] - s_f[None, :])
    candidates = cross.reshape(-1)
    worst = np.max(slope[None, :] * candidates[:, None] + offset[None, :], axis=1)
    return float(candidates[int(np.argmin(worst))])


class PointRowBuilder:
    """The rows at one reference point under the limits in force, from the spec's static
    parts (derating, torque limits, tolerances) and the arm ``model`` (None: kinematic).

    ``slack`` (R,) is half the spec's tolerance on each row, so that rounding never carries
    a setpoint past it. The rows' ``scale`` is the rated accelerations in force without a
    model, the spec's rated accelerations and torque limits with one.
    """

    def __init__(self, spec: ConstraintSpec, model: UR5eModel | None) -> None:
        n = spec.num_joints
        self._n = n
        self._derating = np.array(spec.velocity_derating_per_s, dtype=float)
        self._has_derating = bool(np.any(self._derating > 0.0))
        self._zeros = np.zeros(n)
        tol = spec.tolerance
        self._velocity_tolerance = tol.velocity_rad_s
        slack = [np.full(n, 0.5 * tol.acceleration_rad_s2)]
        self._torque: tuple[UR5eModel, np.ndarray] | None = None
        self._newton_euler_payload: tuple[float, np.ndarray] = (0.0, np.zeros(3))
        if model is not None:
            if spec.torque_max_Nm is None:
                raise ProblemError("an arm model was given but the spec limits no torque",
                                   name="model", value=model)
            self._torque = (model, spec.torque_max_Nm)
            self._newton_euler_payload = (float(model.handles.payload_kg),
                                          np.array(model.handles.payload_p_TP_m, dtype=float))
            slack.append(np.full(n, 0.5 * tol.torque_Nm))
            self._row_scale = np.concatenate([
                np.array(spec.acceleration_max_rad_s2, dtype=float), spec.torque_max_Nm])
        self.slack = np.concatenate(slack)
        self._acceleration_slack = 0.5 * tol.acceleration_rad_s2

    def kernel_static(self) -> tuple:
        """The static parts of the rows as :func:`~ctc.online.scaling_filter.clip_kernels.
        clip_cycle` takes them: (derating (n,), has_derating, velocity tolerance, slack
        (R,), torque limits (n,) or empty, row scale (R,) or empty, acceleration slack,
        the Newton-Euler constants of the arm with its payload)."""
        from ur5e.newton_euler import link_arrays
        from ur5e.parameters import GRAVITY_M_S2

        empty = np.zeros(0)
        torque, scale = (empty, empty) if self._torque is None \
            else (np.array(self._torque[1], dtype=float), self._row_scale.copy())
        payload_kg, payload_r = self._newton_euler_payload
        return (self._derating.copy(), self._has_derating, float(self._velocity_tolerance),
                self.slack.copy(), torque, scale, float(self._acceleration_slack),
                (*link_arrays(), payload_kg, payload_r.copy(), float(GRAVITY_M_S2)))

    def at(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, limits: LimitsInForce,
           factor: float = 1.0) -> PointRows:
        """Every acceleration (and torque) row and the velocity bound at q_ref = ``q``,
        q_ref' = ``v``, q_ref'' = ``a`` (each (n,)), with the accelerations and torques
        allowed ``factor`` times their limits."""
        n = self._n
        rated = limits.acceleration_rad_s2
        acc = rated * factor if factor != 1.0 else rated
        kappa = self._derating * math.sqrt(float(v @ v)) if self._has_derating \
            else self._zeros
        av = np.abs(v)
        b_max = math.inf
        if float(av.max()) > ALPHA_EPS:
            with np.errstate(divide="ignore"):
                b_max = float(np.min((limits.velocity_rad_s + self._velocity_tolerance)
                                     / av)) ** 2
        if self._torque is None:
            return PointRows(v, a, -acc, acc, kappa, rated, b_max)
        model, tau = self._torque
        m, c, g = model.path_torque_coefficients_batch(q[None], v[None], a[None])
        tau_f = tau * factor if factor != 1.0 else tau
        alpha, beta = np.empty(2 * n), np.empty(2 * n)
        lo, hi, kap = np.empty(2 * n), np.empty(2 * n), np.zeros(2 * n)
        alpha[:n], alpha[n:] = v, m[0]
        beta[:n], beta[n:] = a, c[0]
        lo[:n], lo[n:] = -acc, -tau_f - g[0]
        hi[:n], hi[n:] = acc, tau_f - g[0]
        kap[:n] = kappa
        return PointRows(alpha, beta, lo, hi, kap, self._row_scale, b_max)
