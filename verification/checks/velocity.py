"""Joint velocity: ``|qd_i(t)| <= qd_max_i`` (the seed's Eq. 2)."""

from __future__ import annotations

from ctc.trajectory import JointTrajectory
from verification.checks.base import (
    Check,
    CheckContext,
    CheckMethod,
    CheckResult,
    bound_results,
)
from verification.checks.extrema import piecewise_extrema
from verification.checks.sampled import sampled_method, sampled_peaks
from verification.derivatives import SampledKinematics

UNIT = "rad/s"


class VelocityCheck(Check):
    """Each joint's speed stays within ``velocity_max`` (+ ``tolerance.velocity_rad_s``)."""

    name = "velocity"

    def check_exact(self, trajectory: JointTrajectory,
                    context: CheckContext) -> list[CheckResult]:
        ext = piecewise_extrema(trajectory.derivative_coefficients(1), trajectory.breaks_s)
        values, times = ext.signed_peak()
        spec = context.spec
        return bound_results(self.name, context, values, times, spec.velocity_max_rad_s,
                             spec.tolerance.velocity_rad_s, CheckMethod.EXACT, UNIT)

    def check_sampled(self, samples: SampledKinematics,
                      context: CheckContext) -> list[CheckResult]:
        values, times = sampled_peaks(samples.velocity_rad_s, samples.time_s)
        spec = context.spec
        method, details = sampled_method(samples, "velocity")
        return bound_results(self.name, context, values, times, spec.velocity_max_rad_s,
                             spec.tolerance.velocity_rad_s, method, UNIT, details)
