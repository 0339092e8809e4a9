"""The filter H(s) and the adaptation of its parameters theta by Eq. 15 of the paper.

**The filter H(s)** is a first-order rate filter from a commanded rate r to the rate,
sigma_dot' = w (r - sigma_dot), H(s) = w / (s + w), sampled exactly at the control period:
rho = exp(-w dt), sigma_dot_(k+1) = r + (sigma_dot_k - r) rho. Its parameters are
theta = (r, w).

**Adaptation (Eq. 15)**: every cycle theta_(m+1) = theta_m - alpha * grad J(theta_m)
(``alpha`` diagonal, one step per parameter since they have different units; then projected
on their boxes). J penalises the limit violations predicted over a short horizon by the
filter's own response from the current state, and rewards progress:

    J = w_v mean_(j,rows) relu(g_row,j)^2 + w_c mean_j relu(sigma_dot_j - sqrt(cap_j))^2
        + w_p (r_max - r)^2 + w_b ((w - w0) / w0)^2

with g the normalised excess of each acceleration row and of each velocity limit at the
predicted rate sigma_dot_j and path acceleration sigma_ddot_j, and cap the controllable
set. The rows of the horizon are taken at the points the reference would reach at the
current rate (they do not move with theta); b, sigma_dot and sigma_ddot do. The gradient
is analytic (checked against finite differences in the tests).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ctc.core.spec import ConstraintSpec
from ctc.online.scaling_filter.config import FilterConfig
from ctc.online.scaling_filter.limits import LimitsInForce
from ctc.online.scaling_filter.reference import PiecewiseEvaluator


@dataclass(frozen=True)
class ObjectiveValue:
    """J(theta) and its gradient (dJ/dr, dJ/dw) at the filter's current state."""

    cost: float
    gradient: np.ndarray


class Horizon(NamedTuple):
    """The reference where the current rate takes it after each horizon step: q_ref' and
    q_ref'' (H, n) and the controllable b there (H,)."""

    velocity: np.ndarray
    acceleration: np.ndarray
    capacity_b: np.ndarray


class ThetaAdaptation:
    """theta = (r, w [1/s]) of H(s), and its projected gradient descent on J (Eq. 15).

    ``horizon_cycles`` (H,) are the cycles ahead at which J predicts the motion.
    """

    def __init__(self, config: FilterConfig, spec: ConstraintSpec,
                 initial_rate: float) -> None:
        self.config = config
        self._dt = config.period_s
        self.horizon_cycles = config.horizon_stride * np.arange(1, config.horizon_points + 1,
                                                                dtype=float)
        self._theta_lo = np.array([0.0, config.bandwidth_min_per_s])
        self._theta_hi = np.array([config.rate_max, config.bandwidth_max_per_s])
        self._alpha = np.array([config.rate_step, config.bandwidth_step_per_s])
        self._derating = np.array(spec.velocity_derating_per_s, dtype=float)
        self._has_derating = bool(np.any(self._derating > 0.0))
        start_rate = min(float(initial_rate), config.rate_max) if initial_rate > 0.0 \
            else config.rate_max
        self.theta = np.array([start_rate, config.bandwidth_per_s])
        self._limits_for: LimitsInForce | None = None
        self._limit_arrays = (np.zeros(0), np.zeros(0))
        self._weights_for: FilterConfig | None = None
        self._weights = np.zeros(4)

    def retime(self, config: FilterConfig) -> None:
        """A new ``rate_max`` (in ``config``): the box of r and the progress term follow."""
        self.config = config
        self._theta_hi = np.array([config.rate_max, config.bandwidth_max_per_s])

    def at_plan(self) -> bool:
        """theta is (1, w0) and r_max is 1: with the rate at 1 under limits that keep the
        reference, every term of J and of its gradient is zero."""
        cfg = self.config
        return bool(self.theta[0] == 1.0 == cfg.rate_max
                    and self.theta[1] == cfg.bandwidth_per_s)

    def nominal_rate_dot(self, rate: float) -> float:
        """H(s)'s path acceleration for this cycle from ``rate`` at the current theta."""
        r, w = float(self.theta[0]), float(self.theta[1])
        return (r - rate) * (1.0 - math.exp(-w * self._dt)) / self._dt

    def descend(self, rate: float, horizon: Horizon, limits: LimitsInForce) -> float:
        """``gradient_steps`` projected steps of Eq. 15; returns J before the first.

        Compiled (:func:`ctc.online.scaling_filter.kernels.adaptation_descent`).
        """
        from ctc.online.scaling_filter.kernels import adaptation_descent

        r, w, first = adaptation_descent(
            self.theta, self.config.gradient_steps, self._alpha, self._theta_lo,
            self._theta_hi, float(rate), self._dt, self.horizon_cycles,
            *self._kernel_arguments(horizon, limits))
        self.theta = np.array([r, w])
        return float(first)

    def horizon_cycle(self, sigma: float, rate: float, offsets: np.ndarray,
                      evaluator: PiecewiseEvaluator, capacity: tuple, limits: LimitsInForce,
                      steady: bool, out: np.ndarray) -> tuple[float, float]:
        """The reference at sigma + rate ``offsets`` (K,) into ``out`` (K, 3n) (q, q', q''
        side by side) and, unless ``steady``, :meth:`descend` over the horizon points (rows
        2.. of ``out``) with the controllable b there from ``capacity``
        (:meth:`ControllableSet.reach_arguments`), in one compiled call
        (:func:`ctc.online.scaling_filter.kernels.horizon_cycle`). Returns (J before the
        step, H(s)'s path acceleration from ``rate`` at the new theta); (0, 0) at steady."""
        from ctc.online.scaling_filter.kernels import horizon_cycle

        cfg = self.config
        acc, vel = self._limits_arrays(limits)
        r, w, cost, nominal = horizon_cycle(
            float(sigma), float(rate), offsets, evaluator.breaks, evaluator.coefficients, out,
            bool(steady), capacity, self.theta, cfg.gradient_steps, self._alpha,
            self._theta_lo, self._theta_hi, self._dt, self.horizon_cycles, acc, vel,
            self._derating, self._has_derating, self._config_weights(), float(cfg.rate_max),
            float(cfg.bandwidth_per_s))
        if not steady:
            self.theta = np.array([r, w])
        return cost, nominal

    def cycle_arguments(self, limits: LimitsInForce) -> tuple[tuple, np.ndarray, np.ndarray]:
        """(theta, steps, step sizes, lower, upper, dt, horizon cycles, derating,
        has_derating, weights, r_max, w0) and the limits' arrays (n,), as
        :func:`~ctc.online.scaling_filter.clip_kernels.filter_cycle` takes them."""
        cfg = self.config
        acc, vel = self._limits_arrays(limits)
        return ((self.theta, cfg.gradient_steps, self._alpha, self._theta_lo, self._theta_hi,
                 self._dt, self.horizon_cycles, self._derating, self._has_derating,
                 self._config_weights(), float(cfg.rate_max), float(cfg.bandwidth_per_s)),
                acc, vel)

    def objective(self, theta: np.ndarray, rate: float, horizon: Horizon,
                  limits: LimitsInForce) -> ObjectiveValue:
        """J(theta) and its analytic gradient (dJ/dr, dJ/dw), compiled
        (:func:`ctc.online.scaling_filter.kernels.adaptation_objective`)."""
        from ctc.online.scaling_filter.kernels import adaptation_objective

        cost, g_r, g_w = adaptation_objective(float(theta[0]), float(theta[1]), float(rate),
                                              self._dt, self.horizon_cycles,
                                              *self._kernel_arguments(horizon, limits))
        return ObjectiveValue(cost, np.array([g_r, g_w]))

    def _kernel_arguments(self, horizon: Horizon, limits: LimitsInForce) -> tuple:
        """The horizon, limits and weights as the kernels take them (the limits' arrays
        and the weights made once per limits in force and per config)."""
        cfg = self.config
        v, a, cap = horizon
        return (np.ascontiguousarray(v, dtype=float), np.ascontiguousarray(a, dtype=float),
                np.ascontiguousarray(cap, dtype=float), *self._limits_arrays(limits),
                self._derating, self._has_derating, self._config_weights(),
                float(cfg.rate_max), float(cfg.bandwidth_per_s))

    def _limits_arrays(self, limits: LimitsInForce) -> tuple[np.ndarray, np.ndarray]:
        """The limits' arrays as the kernels were compiled for (writable, contiguous)."""
        if self._limits_for is not limits:
            self._limits_for = limits
            self._limit_arrays = (np.array(limits.acceleration_rad_s2, dtype=float),
                                  np.array(limits.velocity_rad_s, dtype=float))
        return self._limit_arrays

    def _config_weights(self) -> np.ndarray:
        """J's weights (violation, capacity, progress, bandwidth), made once per config."""
        cfg = self.config
        if self._weights_for is not cfg:
            self._weights_for = cfg
            self._weights = np.array([cfg.weight_violation, cfg.weight_capacity,
                                      cfg.weight_progress, cfg.weight_bandwidth])
        return self._weights

    def objective_reference(self, theta: np.ndarray, rate: float, horizon: Horizon,
                            limits: LimitsInForce) -> ObjectiveValue:
        """J(theta) and its analytic gradient (dJ/dr, dJ/dw) from ``rate`` under ``limits``
        (numpy; the reference the compiled :meth:`objective` is tested against).

        theta moves J only through the predicted rates sigma_dot_j and path accelerations
        sigma_ddot_j, so the gradient is dJ/dsigma_dot . dsigma_dot/dtheta +
        dJ/dsigma_ddot . dsigma_ddot/dtheta.
        """
        cfg = self.config
        r, w = float(theta[0]), float(theta[1])
        dt, sd0, k = self._dt, rate, self.horizon_cycles
        rho = math.exp(-w * dt)
        rk = rho ** k                                           # (H,)
        sd = r + (sd0 - r) * rk
        gain = (1.0 - rho) / dt
        sdd = (r - sd0) * gain * rk
        cost, d_sd, d_sdd = self._violation_cost(sd, sdd, horizon, limits)
        dsd_dr, dsd_dw = 1.0 - rk, -(sd0 - r) * dt * k * rk
        dsdd_dr, dsdd_dw = gain * rk, -(r - sd0) * rk * (k * (1.0 - rho) - rho)
        w0 = cfg.bandwidth_per_s
        cost += cfg.weight_progress * (cfg.rate_max - r) ** 2 \
            + cfg.weight_bandwidth * ((w - w0) / w0) ** 2
        grad = np.array([
            float(d_sd @ dsd_dr + d_sdd @ dsdd_dr) - 2.0 * cfg.weight_progress
            * (cfg.rate_max - r),
            float(d_sd @ dsd_dw + d_sdd @ dsdd_dw) + 2.0 * cfg.weight_bandwidth
            * (w - w0) / (w0 * w0),
        ])
        return ObjectiveValue(cost, grad)

    def _violation_cost(self, sd: np.ndarray, sdd: np.ndarray, horizon: Horizon,
                        limits: LimitsInForce) -> tuple[float, np.ndarray, np.ndarray]:
        """The violation and capacity terms of J at the predicted rates ``sd`` and path
        accelerations ``sdd`` (H,), and their derivatives dJ/dsd, dJ/dsdd (H,)."""
        cfg = self.config
        v, a, cap = horizon
        x = np.maximum(sd, 0.0)
        inv_a = 1.0 / limits.acceleration_rad_s2
        aA, vA = a * inv_a, v * inv_a
        sv = np.abs(v) * (1.0 / limits.velocity_rad_s)
        value = aA * (x * x)[:, None] + vA * sdd[:, None]       # qdd / a_0, (H, n)
        xc = x[:, None]
        if self._has_derating:
            kap = (self._derating * inv_a)[None, :] * np.linalg.norm(v, axis=1)[:, None]
            kx = kap * xc
        else:
            kap, kx = None, 0.0
        up = np.maximum(value + kx - 1.0, 0.0)
        dn = np.maximum(kx - value - 1.0, 0.0)
        sp = np.maximum(sv * xc - 1.0, 0.0)
        over_cap = np.maximum(sd - np.sqrt(np.maximum(cap, 0.0)), 0.0)
        # means over the horizon (and joints), so the step alpha does not depend on its size
        wv = cfg.weight_violation / up.size
        wc = cfg.weight_capacity / over_cap.size
        cost = wv * float(np.vdot(up, up) + np.vdot(dn, dn) + np.vdot(sp, sp)) \
            + wc * float(over_cap @ over_cap)
        d_value = 2.0 * wv * (up - dn)                          # dJ/d(value)
        d_sdd = np.einsum("hn,hn->h", d_value, vA)
        d_x = 2.0 * x * np.einsum("hn,hn->h", d_value, aA) \
            + 2.0 * wv * np.einsum("hn,hn->h", sp, sv)
        if kap is not None:
            d_x = d_x + 2.0 * wv * np.einsum("hn,hn->h", up + dn, kap)
        d_sd = np.where(sd > 0.0, d_x, 0.0) + 2.0 * wc * over_cap
        return cost, d_sd, d_sdd
