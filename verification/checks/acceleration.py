"""Joint acceleration against the rated limit: ``|qdd_i(t)| <= a_i,0`` (the seed's Eq. 3)."""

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

UNIT = "rad/s^2"


class AccelerationCheck(Check):
    """Each joint's |qdd| stays within ``acceleration_max`` (the static, rated limit).

    The velocity-derated limit of Eq. 9 is its own check (``acceleration_derated``).
    """

    name = "acceleration"

    def check_exact(self, trajectory: JointTrajectory,
                    context: CheckContext) -> list[CheckResult]:
        ext = piecewise_extrema(trajectory.derivative_coefficients(2), trajectory.breaks_s)
        values, times = ext.signed_peak()
        spec = context.spec
        return bound_results(self.name, context, values, times, spec.acceleration_max_rad_s2,
                             spec.tolerance.acceleration_rad_s2, CheckMethod.EXACT, UNIT)

    def check_sampled(self, samples: SampledKinematics,
                      context: CheckContext) -> list[CheckResult]:
        values, times = sampled_peaks(samples.acceleration_rad_s2, samples.time_s)
        spec = context.spec
        method, details = sampled_method(samples, "acceleration")
        return bound_results(self.name, context, values, times, spec.acceleration_max_rad_s2,
                             spec.tolerance.acceleration_rad_s2, method, UNIT, details)
