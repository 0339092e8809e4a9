"""The checks of a trajectory against a spec: one small :class:`Check` per file."""

from verification.checks.acceleration import AccelerationCheck
from verification.checks.base import (
    Check,
    CheckContext,
    CheckMethod,
    CheckResult,
    SkippedCheck,
    relative_margin,
)
from verification.checks.continuity import ContinuityCheck
from verification.checks.derated_acceleration import DeratedAccelerationCheck
from verification.checks.jerk import JerkCheck
from verification.checks.position import PositionCheck
from verification.checks.rest import RestCheck
from verification.checks.torque import TorqueCheck
from verification.checks.velocity import VelocityCheck
from verification.checks.waypoints import WaypointCheck


def default_checks() -> tuple[Check, ...]:
    """Every check, in the order reports list them."""
    return (PositionCheck(), VelocityCheck(), AccelerationCheck(), DeratedAccelerationCheck(),
            JerkCheck(), TorqueCheck(), RestCheck(), ContinuityCheck(), WaypointCheck())


__all__ = [
    "AccelerationCheck",
    "Check",
    "CheckContext",
    "CheckMethod",
    "CheckResult",
    "ContinuityCheck",
    "DeratedAccelerationCheck",
    "JerkCheck",
    "PositionCheck",
    "RestCheck",
    "SkippedCheck",
    "TorqueCheck",
    "VelocityCheck",
    "WaypointCheck",
    "default_checks",
    "relative_margin",
]
