"""The checks every verification runs, in the order reports list them."""

from __future__ import annotations

from verification.checks.acceleration import AccelerationCheck
from verification.checks.base import Check
from verification.checks.consistency import (
    AccelerationConsistencyCheck,
    VelocityConsistencyCheck,
    VelocityFromPositionCheck,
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
    return (PositionCheck(), VelocityCheck(), VelocityFromPositionCheck(), AccelerationCheck(),
            DeratedAccelerationCheck(), JerkCheck(), TorqueCheck(), RestCheck(),
            ContinuityCheck(), VelocityConsistencyCheck(), AccelerationConsistencyCheck(),
            WaypointCheck())
