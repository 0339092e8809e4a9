"""Consistency of sampled input: do the recorded derivatives belong to the recorded signal?

A sample file's ``qd``/``qdd`` columns are not trusted on their own. Over every interval
``[t_k, t_k+1]`` of length ``h`` the integral of the derivative must reproduce the change
of the signal: by the trapezoid rule ``x_k+1 - x_k = h (x'_k + x'_k+1) / 2 + e_k``.

Tolerances (stated in each result's details) come from the data's own sampling:

- velocity against position: a motion whose acceleration stays within ``A`` has
  ``|e_k| <= h^2 A / 4`` (the trapezoid error of a function with Lipschitz constant ``A``),
  ``A`` the larger of the spec's acceleration limit (with its tolerance) and the largest
  acceleration at the samples;
- acceleration against velocity: with the spec's ``jerk_max`` ``J``, ``|e_k| <= h^2 J / 4``
  likewise; without one the acceleration may jump anywhere between samples (a bang-bang
  plan has segments shorter than a sample step), so only ``|e_k| <= h (A + |qdd_k +
  qdd_k+1| / 2)`` holds: the change of qd cannot exceed what the acceleration bound allows;
- plus the noise the recording carries: six standard deviations of ``e_k`` for noise of
  the size the signals show (estimated robustly from the median of their third
  differences, which cancel any quadratic motion; none below 19 samples); the resolution
  of the time stamps (1 ns, that of ROS stamps, or 1e-12 relative: a step may be off by
  up to 4 ns, which moves the integral by ``4 ns |x'|``); and a floor of 1e-12 relative
  for the decimal digits written.

The velocity the positions imply, the chord ``(q_k+1 - q_k) / h``, is a lower bound on the
largest speed in the interval (mean value theorem): it is held against the velocity limit
too, less the same noise allowance.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ctc.core.samples import RECORDED
from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from verification.checks.base import (
    Check,
    CheckContext,
    CheckMethod,
    CheckResult,
    bound_results,
    relative_margin,
)
from verification.inputs.derivatives import SampledKinematics

NOISE_SIGMAS = 6.0
# A jump spoils three third differences: the median of at least 16 ignores a few jumps.
MIN_NOISE_DIFFERENCES = 16
# 1.4826 * median(|x|) estimates the standard deviation of normal noise; a third difference
# of white noise of deviation s has deviation sqrt(20) s.
_MAD_TO_SIGMA = 1.4826
_THIRD_DIFFERENCE_GAIN = float(np.sqrt(20.0))
_ROUNDING_REL = 1e-12
_TIME_RESOLUTION_S = 1e-9
_STEP_ERROR_RESOLUTIONS = 4.0
_EXACT_INPUT = "exact input: the derivatives are the polynomial's own"


def noise_sigma(values: np.ndarray) -> np.ndarray:
    """(n,) robust estimate of the white noise on each column of ``values`` (K, n), from
    the median of its third differences; 0 (no noise allowed) with fewer than
    :data:`MIN_NOISE_DIFFERENCES` of them, too few for a jump not to pass for noise."""
    if values.shape[0] < MIN_NOISE_DIFFERENCES + 3:
        return np.zeros(values.shape[1])
    third = np.diff(values, n=3, axis=0)
    return _MAD_TO_SIGMA * np.median(np.abs(third), axis=0) / _THIRD_DIFFERENCE_GAIN


def trapezoid_residual(signal: np.ndarray, derivative: np.ndarray,
                       time_s: np.ndarray) -> np.ndarray:
    """(K-1, n) ``x_k+1 - x_k - h (x'_k + x'_k+1) / 2`` over each interval."""
    h = np.diff(time_s)[:, None]
    return np.diff(signal, axis=0) - 0.5 * h * (derivative[1:] + derivative[:-1])


def _rounding_floor(signal: np.ndarray, derivative: np.ndarray,
                    time_s: np.ndarray) -> np.ndarray:
    """(K-1, n) what the digits written and the time stamps' resolution can move."""
    digits = _ROUNDING_REL * (1.0 + np.maximum(np.abs(signal[1:]), np.abs(signal[:-1])))
    resolution = np.maximum(_TIME_RESOLUTION_S, _ROUNDING_REL * np.abs(time_s[1:]))[:, None]
    rate = np.maximum(np.abs(derivative[1:]), np.abs(derivative[:-1]))
    return digits + _STEP_ERROR_RESOLUTIONS * resolution * rate


def _noise_allowance(h: np.ndarray, signal: np.ndarray, derivative: np.ndarray) -> np.ndarray:
    """(K-1, n) six deviations of the residual's noise: ``sqrt(2 s_x^2 + h^2 s_d^2 / 2)``."""
    s_x, s_d = noise_sigma(signal), noise_sigma(derivative)
    return NOISE_SIGMAS * np.sqrt(2.0 * s_x**2 + 0.5 * h**2 * s_d**2)


def _acceleration_bound(samples: SampledKinematics, spec: ConstraintSpec) -> np.ndarray:
    """(n,) the acceleration limit with its tolerance, or the largest sampled acceleration
    where that is larger (the acceleration check reports it)."""
    limit = spec.acceleration_max_rad_s2
    slack = np.array([spec.tolerance.slack(spec.tolerance.acceleration_rad_s2, a)
                      for a in limit])
    return np.maximum(limit + slack, np.max(np.abs(samples.acceleration_rad_s2), axis=0))


def _recorded(samples: SampledKinematics, quantity: str) -> bool:
    return samples.sources.get(quantity) == RECORDED


class _ConsistencyCheck(Check):
    """Shared shape: the worst interval of each joint, residual against its tolerance."""

    signal: ClassVar[str]
    derivative: ClassVar[str]
    columns: ClassVar[str]
    rule: ClassVar[str]
    needs: ClassVar[tuple[str, ...]]

    def skip_reason(self, context: CheckContext) -> str | None:
        if context.samples is None:
            return _EXACT_INPUT
        missing = [q for q in self.needs if not _recorded(context.samples, q)]
        if missing:
            return f"no recorded {' and '.join(missing)} to compare"
        return None

    def check_exact(self, trajectory: JointTrajectory,
                    context: CheckContext) -> list[CheckResult]:
        return []  # skipped: see skip_reason

    def tolerance_band(self, samples: SampledKinematics, spec: ConstraintSpec,
                       h: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def check_sampled(self, samples: SampledKinematics,
                      context: CheckContext) -> list[CheckResult]:
        t = samples.time_s
        x, dx = getattr(samples, self.signal), getattr(samples, self.derivative)
        h = np.diff(t)[:, None]
        residual = trapezoid_residual(x, dx, t)
        band = (self.tolerance_band(samples, context.spec, h) + _noise_allowance(h, x, dx)
                + _rounding_floor(x, dx, t))
        excess = np.abs(residual) - band
        out = []
        for i, name in enumerate(context.joint_names):
            k = int(np.argmax(excess[:, i]))
            value, limit = float(abs(residual[k, i])), float(band[k, i])
            out.append(CheckResult(
                check=self.name, joint=i, joint_name=name, passed=value <= limit,
                worst_value=value, limit=limit, margin=relative_margin(value, limit),
                time_s=float(t[k]), method=CheckMethod.SAMPLED, unit=self.unit,
                details={"columns": self.columns, "interval": [float(t[k]), float(t[k + 1])],
                         "rows": [k + 1, k + 2], "residual": float(residual[k, i]),
                         "tolerance": self.rule,
                         "noise_sigma": [float(noise_sigma(x)[i]),
                                         float(noise_sigma(dx)[i])]}))
        return out

    unit: ClassVar[str]


class VelocityConsistencyCheck(_ConsistencyCheck):
    """Recorded qd against the change of q (trapezoid rule over every interval)."""

    name = "velocity_consistency"
    signal = "position_rad"
    derivative = "velocity_rad_s"
    columns = "qd vs q"
    unit = "rad"
    needs = ("velocity",)
    rule = ("|dq - h (qd_k + qd_k+1)/2| <= h^2 A/4 (A: acceleration limit or the largest "
            "sampled, whichever is larger) + 6 noise deviations + 4 ns |qd| (time stamp "
            "resolution) + 1e-12 relative")

    def tolerance_band(self, samples: SampledKinematics, spec: ConstraintSpec,
                       h: np.ndarray) -> np.ndarray:
        return h**2 * _acceleration_bound(samples, spec) / 4.0


class AccelerationConsistencyCheck(_ConsistencyCheck):
    """Recorded qdd against the change of qd (trapezoid rule over every interval)."""

    name = "acceleration_consistency"
    signal = "velocity_rad_s"
    derivative = "acceleration_rad_s2"
    columns = "qdd vs qd"
    unit = "rad/s"
    needs = ("velocity", "acceleration")
    rule = ("|dqd - h (qdd_k + qdd_k+1)/2| <= the smaller of h^2 J/4 (J: jerk limit with "
            "its tolerance, when the spec sets one) and h (A + |qdd_k + qdd_k+1|/2) (A: "
            "acceleration limit or the largest sampled) + 6 noise deviations + 4 ns |qdd| "
            "(time stamp resolution) + 1e-12 relative")

    def tolerance_band(self, samples: SampledKinematics, spec: ConstraintSpec,
                       h: np.ndarray) -> np.ndarray:
        qdd = samples.acceleration_rad_s2
        band = h * (_acceleration_bound(samples, spec) + 0.5 * np.abs(qdd[1:] + qdd[:-1]))
        if spec.jerk_max_rad_s3 is not None:
            jerk = spec.jerk_max_rad_s3
            slack = np.array([spec.tolerance.slack(spec.tolerance.jerk_rad_s3, j) for j in jerk])
            band = np.minimum(band, h**2 * (jerk + slack) / 4.0)
        return band


class VelocityFromPositionCheck(Check):
    """The chord ``|q_k+1 - q_k| / h`` (less the noise allowance) within velocity_max: the
    positions' own evidence of speed, whatever the recorded qd says."""

    name = "velocity_from_position"
    unit = "rad/s"

    def skip_reason(self, context: CheckContext) -> str | None:
        if context.samples is None:
            return _EXACT_INPUT
        if not _recorded(context.samples, "velocity"):
            return "the velocity check already uses the positions (no recorded qd)"
        return None

    def check_exact(self, trajectory: JointTrajectory,
                    context: CheckContext) -> list[CheckResult]:
        return []  # skipped: see skip_reason

    def check_sampled(self, samples: SampledKinematics,
                      context: CheckContext) -> list[CheckResult]:
        t, q = samples.time_s, samples.position_rad
        h = np.diff(t)[:, None]
        chord = np.diff(q, axis=0) / h
        noise = NOISE_SIGMAS * np.sqrt(2.0) * noise_sigma(q) / h
        evidence = np.sign(chord) * np.maximum(np.abs(chord) - noise, 0.0)
        k = np.argmax(np.abs(evidence), axis=0)
        joints = np.arange(q.shape[1])
        spec = context.spec
        details = {"method": "chord slope between consecutive samples, a lower bound on the "
                             "peak speed in each interval (mean value theorem), less six "
                             "deviations of the position noise"}
        return bound_results(self.name, context, evidence[k, joints], t[k],
                             spec.velocity_max_rad_s, spec.tolerance.velocity_rad_s,
                             CheckMethod.SAMPLED, self.unit, details)


def consistency_tolerances(results: list[CheckResult] | tuple[CheckResult, ...]) -> list[str]:
    """One line per consistency check that ran: its columns and its tolerance rule."""
    rules = {r.check: (r.details.get("columns"), r.details.get("tolerance")) for r in results
             if r.check in (VelocityConsistencyCheck.name, AccelerationConsistencyCheck.name)}
    return [f"{check} ({columns}): {rule}" for check, (columns, rule) in rules.items()]


__all__ = [
    "AccelerationConsistencyCheck",
    "VelocityConsistencyCheck",
    "VelocityFromPositionCheck",
    "consistency_tolerances",
    "noise_sigma",
    "trapezoid_residual",
]
