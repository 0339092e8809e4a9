"""Verification: checks of trajectories against a spec, reports, visualisation, the CLI.

May use ``ctc`` and ``ur5e``; nothing imports it.
"""

from verification.checks import CheckMethod, CheckResult
from verification.impact import JointImpact
from verification.readers import RtdeSignal, TrajectoryFormat, load_trajectory
from verification.suite import VerificationError, VerificationReport, verify

__all__: list[str] = [
    "CheckMethod",
    "CheckResult",
    "JointImpact",
    "RtdeSignal",
    "TrajectoryFormat",
    "VerificationError",
    "VerificationReport",
    "load_trajectory",
    "verify",
]
