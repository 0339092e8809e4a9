"""The toolkit's root exception and the robot-level errors.

Every error the toolkit raises on purpose derives from :class:`ToolkitError`, so a caller
(and the ``ctc`` command line) can tell a refused input or an unreachable goal from a bug.
The root lives here, in the lowest layer, because ``ctc`` and ``verification`` build on
``ur5e`` and nothing may import upward.
"""

from __future__ import annotations


class ToolkitError(Exception):
    """Root of every error the toolkit raises deliberately."""


class ModelError(ToolkitError):
    """A robot model was asked for with invalid parameters (e.g. a negative payload)."""

    def __init__(self, message: str, *, name: str, value: object) -> None:
        super().__init__(message)
        self.name = name
        self.value = value


class JointVectorError(ToolkitError):
    """A joint-space vector has the wrong shape or non-finite entries."""

    def __init__(self, message: str, *, name: str, value: object) -> None:
        super().__init__(message)
        self.name = name
        self.value = value


class InverseKinematicsError(ToolkitError):
    """Inverse kinematics did not converge to the requested tool pose."""

    def __init__(
        self,
        message: str,
        *,
        position_error_m: float,
        rotation_error_rad: float,
        iterations: int,
    ) -> None:
        super().__init__(message)
        self.position_error_m = position_error_m
        self.rotation_error_rad = rotation_error_rad
        self.iterations = iterations


class TorqueCertificateError(ToolkitError):
    """Joint torque along a trajectory could not be certified (the work budget ran out, or
    an interval touching the limit within rounding cannot be split): ``time_s`` is where,
    ``budget`` the intervals allowed (None when the budget was not the cause)."""

    def __init__(self, message: str, *, time_s: float, budget: int | None = None) -> None:
        super().__init__(message)
        self.time_s = time_s
        self.budget = budget
