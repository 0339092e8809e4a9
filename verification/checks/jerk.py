"""Joint jerk, when the spec sets ``jerk_max``: ``|d3q_i/dt3| <= j_max_i``."""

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

UNIT = "rad/s^3"


class JerkCheck(Check):
    """Each joint's |jerk| within each segment stays within ``jerk_max``.

    A jump of acceleration at a break is an unbounded jerk; the continuity check
    (``acceleration_jump``) fails it when a jerk limit is set.
    """

    name = "jerk"

    def skip_reason(self, context: CheckContext) -> str | None:
        if context.spec.jerk_max_rad_s3 is None:
            return "spec sets no jerk_max"
        return None

    def check_exact(self, trajectory: JointTrajectory,
                    context: CheckContext) -> list[CheckResult]:
        ext = piecewise_extrema(trajectory.derivative_coefficients(3), trajectory.breaks_s)
        values, times = ext.signed_peak()
        spec = context.spec
        return bound_results(self.name, context, values, times, spec.jerk_max_rad_s3,
                             spec.tolerance.jerk_rad_s3, CheckMethod.EXACT, UNIT,
                             {"scope": "within segments; jumps of acceleration at breaks "
                                       "are the acceleration_jump check"})

    def check_sampled(self, samples: SampledKinematics,
                      context: CheckContext) -> list[CheckResult]:
        values, times = sampled_peaks(samples.jerk_rad_s3, samples.time_s)
        spec = context.spec
        method, details = sampled_method(samples, "jerk")
        return bound_results(self.name, context, values, times, spec.jerk_max_rad_s3,
                             spec.tolerance.jerk_rad_s3, method, UNIT, details)
