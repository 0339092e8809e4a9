"""Joint torque through the UR5e's inverse dynamics with the spec's payload:
``|tau_i(q, qd, qdd)| <= tau_max_i``.

Torque is not a polynomial in time. On the exact form it is certified
(:mod:`ur5e.torque_certificate`): every segment, however short, is covered
by intervals on which a rigorous bound from the end samples and an enclosure of
d^2 tau / dt^2 proves the limit holds, or a sample breaks it; the worst point is then
refined. The result carries the worst attained torque and the certified bound on |tau|.
On samples it is evaluated at the sample instants from the recorded or estimated
derivatives.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, cast

import numpy as np

from ctc.core.trajectory import JointTrajectory
from ctc.core.validate import check_range
from ur5e.errors import TorqueCertificateError
from ur5e.parameters import NUM_JOINTS
from ur5e.torque_certificate import certify_torque
from verification.checks.base import Check, CheckContext, CheckMethod, CheckResult, bound_results
from verification.checks.sampled import sampled_method, sampled_peaks
from verification.errors import VerificationError
from verification.inputs.derivatives import SampledKinematics

if TYPE_CHECKING:
    from ur5e.model import UR5eModel

UNIT = "N m"
# how close the certified bound on |tau| must come to the worst attained torque, as a
# fraction of each limit (the reported worst value is then refined further)
BOUND_GAP_REL = 1e-4
# subdivision work allowed per segment before the check gives up with an error
MAX_INTERVALS_PER_SEGMENT = 2000
MIN_INTERVALS = 200_000


class TorqueCheck(Check):
    """Each joint's |tau| within ``torque_max``, with the spec's flange payload."""

    name = "torque"

    def __init__(self, max_intervals_per_segment: int = MAX_INTERVALS_PER_SEGMENT) -> None:
        self.max_intervals_per_segment = max_intervals_per_segment
        check_range(self, "max_intervals_per_segment", 1, math.inf)
        self.max_intervals_per_segment = int(max_intervals_per_segment)

    def skip_reason(self, context: CheckContext) -> str | None:
        if context.spec.torque_max_Nm is None:
            return "spec sets no torque_max"
        return None

    def check_exact(self, trajectory: JointTrajectory,
                    context: CheckContext) -> list[CheckResult]:
        model = robot_model(context)
        limits = _torque_limits(context)
        tolerance = context.spec.tolerance
        allowed = np.array([lim + tolerance.slack(tolerance.torque_Nm, lim) for lim in limits])
        budget = max(MIN_INTERVALS, self.max_intervals_per_segment * trajectory.num_segments)
        try:
            cert = certify_torque(trajectory, model, allowed, BOUND_GAP_REL * limits, budget)
        except TorqueCertificateError as exc:
            expected = None if exc.budget is None else f"at most {exc.budget} intervals"
            raise VerificationError(str(exc), name="torque", value=exc.time_s,
                                    expected=expected) from exc
        details = {"intervals": cert.intervals, "samples": cert.samples,
                   "subdivision_depth": cert.depth, "payload_kg": model.payload_kg}
        per_joint = [{"certified_bound_Nm": float(b), "allowed_Nm": float(a)}
                     for b, a in zip(cert.bound_Nm, allowed)]
        return bound_results(self.name, context, cert.worst_Nm, cert.worst_time_s, limits,
                             tolerance.torque_Nm, CheckMethod.CERTIFIED, UNIT, details,
                             per_joint)

    def check_sampled(self, samples: SampledKinematics,
                      context: CheckContext) -> list[CheckResult]:
        from ur5e.newton_euler import inverse_dynamics_points

        payload_kg, payload_p_TP_m = _payload(context)
        # the vectorised Newton-Euler recursion: Drake's inverse dynamics to 1e-9 N m (tested),
        # without one Drake call per sample of a long log, nor Drake at all
        tau = inverse_dynamics_points(samples.position_rad, samples.velocity_rad_s,
                                      samples.acceleration_rad_s2, payload_kg, payload_p_TP_m)
        values, times = sampled_peaks(tau, samples.time_s)
        method, details = sampled_method(samples, "velocity", "acceleration")
        details["payload_kg"] = payload_kg
        return bound_results(self.name, context, values, times, _torque_limits(context),
                             context.spec.tolerance.torque_Nm, method, UNIT, details)


def _torque_limits(context: CheckContext) -> np.ndarray:
    """The spec's torque_max (n,) [N m]; the check is skipped when the spec has none."""
    limits = context.spec.torque_max_Nm
    if limits is None:
        raise VerificationError("cannot check torque: the spec sets no torque_max",
                                name="torque_max")
    return limits


def _payload(context: CheckContext) -> tuple[float, tuple[float, float, float]]:
    """The payload [kg] and where it sits in tool0 [m]: the context's model's, else the
    spec's at the flange origin (as :func:`robot_model` would build it)."""
    if context.model is not None:
        handles = cast("UR5eModel", context.model).handles
        return handles.payload_kg, handles.payload_p_TP_m
    return context.spec.payload_kg, (0.0, 0.0, 0.0)


def robot_model(context: CheckContext):
    """The context's UR5e model, or a new one with the spec's payload."""
    if context.model is not None:
        return context.model
    from ur5e.model import load_model

    return load_model(context.spec.payload_kg)


def check_model_joints(num_joints: int) -> str | None:
    """Why a torque check cannot run on ``num_joints`` joints (None: it can)."""
    if num_joints != NUM_JOINTS:
        return (f"the torque model is the {NUM_JOINTS}-joint UR5e; the spec has "
                f"{num_joints} joints")
    return None
