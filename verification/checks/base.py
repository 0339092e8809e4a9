"""The one check type: a small unit that looks at a trajectory and returns typed results.

A check reads a :class:`CheckContext` (the exact piecewise polynomial, or samples with
their derivatives, the spec and what was asked) and returns one :class:`CheckResult` per
joint (or per waypoint). It never asks how the trajectory was made.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from types import MappingProxyType
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.core.validate import check_type, require

if TYPE_CHECKING:  # the samples' kinematics live one level up, with their estimators
    from verification.inputs.derivatives import SampledKinematics


class CheckMethod(Enum):
    """How a check found its worst point."""

    EXACT = "exact"
    CERTIFIED = "certified"
    SAMPLED = "sampled"
    ESTIMATED_DERIVATIVES = "estimated"
    INTERPOLATED = "interpolated"

    @property
    def description(self) -> str:
        return _METHOD_DESCRIPTIONS[self]


_METHOD_DESCRIPTIONS = MappingProxyType({
    CheckMethod.EXACT: "exact: polynomial extrema from segment ends and real roots of the "
                       "next derivative",
    CheckMethod.CERTIFIED: "certified: every instant proven by adaptive subdivision with a "
                           "rigorous curvature bound between samples, worst point refined",
    CheckMethod.SAMPLED: "at the sample instants only (recorded or exact values); nothing "
                         "is known between samples",
    CheckMethod.ESTIMATED_DERIVATIVES: "at the sample instants, from derivatives estimated "
                                       "by finite differences (an estimate)",
    CheckMethod.INTERPOLATED: "on a cubic Hermite interpolation of the samples",
})


def relative_margin(value: float, limit: float) -> float:
    """``(limit - |value|) / limit``: 1 unused, 0 at the limit, negative past it.

    A zero limit (a zero tolerance) gives 0 for a zero value and -inf otherwise.
    """
    excess = limit - abs(value)
    if limit > 0.0:
        return excess / limit
    return 0.0 if value == 0.0 else -math.inf


def _finite_or_none(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return float(x)


@dataclass(frozen=True, eq=False)
class CheckResult:
    """The verdict of one check on one joint (``joint`` None: the whole trajectory).

    ``worst_value`` is the value at the worst point (time ``time_s`` [s]) in ``unit``;
    ``limit`` what it is held against; ``margin`` the unused fraction of the allowed band
    (negative when violated: -0.03 is 3% past the limit); ``passed`` says whether it keeps
    the limit within the spec's tolerance. ``method`` says how the worst point was found.
    """

    check: str
    joint: int | None
    joint_name: str | None
    passed: bool
    worst_value: float
    limit: float
    margin: float
    time_s: float | None
    method: CheckMethod
    details: Mapping[str, object] = field(default_factory=dict)
    unit: str = ""

    def __post_init__(self) -> None:
        check_type(self, "method", CheckMethod)
        object.__setattr__(self, "passed", bool(self.passed))
        object.__setattr__(self, "worst_value", float(self.worst_value))
        object.__setattr__(self, "limit", float(self.limit))
        object.__setattr__(self, "margin", float(self.margin))
        if self.time_s is not None:
            object.__setattr__(self, "time_s", float(self.time_s))
        object.__setattr__(self, "details", MappingProxyType(dict(self.details)))

    @property
    def utilisation(self) -> float:
        """Fraction of the allowed band in use: ``1 - margin`` (above 1 when violated)."""
        return 1.0 - self.margin

    @property
    def subject(self) -> str:
        """What the result is about: the joint name, or the check's own subject."""
        if self.joint_name is not None:
            return self.joint_name
        return str(self.details.get("subject", "-"))

    def __repr__(self) -> str:
        verdict = "PASS" if self.passed else "FAIL"
        when = "" if self.time_s is None else f" at t={self.time_s:.6g} s"
        unit = f" {self.unit}" if self.unit else ""
        return (f"CheckResult({self.check} {self.subject} {verdict}: worst {self.worst_value:.6g}"
                f" vs limit {self.limit:.6g}{unit}, margin {100 * self.margin:.4g}%{when}, "
                f"{self.method.value})")

    def to_dict(self) -> dict:
        """JSON-able form; non-finite numbers become null."""
        return {
            "check": self.check,
            "joint": self.joint,
            "joint_name": self.joint_name,
            "passed": self.passed,
            "worst_value": _finite_or_none(self.worst_value),
            "limit": _finite_or_none(self.limit),
            "margin": _finite_or_none(self.margin),
            "utilisation": _finite_or_none(self.utilisation),
            "time_s": _finite_or_none(self.time_s),
            "unit": self.unit,
            "method": self.method.value,
            "method_description": self.method.description,
            "details": jsonable(dict(self.details)),
        }


@dataclass(frozen=True)
class SkippedCheck:
    """A check that did not run, and why (no limit in the spec, not asked, no breaks)."""

    check: str
    reason: str

    def to_dict(self) -> dict:
        return {"check": self.check, "reason": self.reason}


@dataclass(frozen=True, eq=False)
class CheckContext:
    """What every check reads: exactly one of ``trajectory`` and ``samples`` is set.

    ``waypoints_rad`` (N, n) or None; ``model`` a ``ur5e.UR5eModel`` with the spec's payload,
    or None to let the torque check load one.
    """

    spec: ConstraintSpec
    joint_names: tuple[str, ...]
    trajectory: JointTrajectory | None = None
    samples: SampledKinematics | None = None
    waypoints_rad: np.ndarray | None = None
    require_rest: bool = False
    model: object | None = None

    def __post_init__(self) -> None:
        require((self.trajectory is None) != (self.samples is None), self, "trajectory",
                "given exactly when samples is not (exactly one of the two)")

    @property
    def exact(self) -> bool:
        return self.trajectory is not None

    @property
    def num_joints(self) -> int:
        return len(self.joint_names)


class Check(ABC):
    """One property of a trajectory, checked against the spec.

    Subclasses set ``name`` and implement :meth:`check_exact` (piecewise polynomial input)
    and :meth:`check_sampled`; :meth:`skip_reason` says when the check does not apply.
    """

    name: ClassVar[str]

    def skip_reason(self, context: CheckContext) -> str | None:
        """Why the check does not apply to ``context`` (None: it applies)."""
        return None

    def run(self, context: CheckContext) -> tuple[CheckResult, ...]:
        if context.trajectory is not None:
            return tuple(self.check_exact(context.trajectory, context))
        assert context.samples is not None  # guaranteed by CheckContext
        return tuple(self.check_sampled(context.samples, context))

    @abstractmethod
    def check_exact(self, trajectory: JointTrajectory,
                    context: CheckContext) -> list[CheckResult]:
        """Results on the exact piecewise polynomial."""

    @abstractmethod
    def check_sampled(self, samples: SampledKinematics,
                      context: CheckContext) -> list[CheckResult]:
        """Results on samples (derivatives recorded or estimated)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


def bound_results(check: str, context: CheckContext, values: np.ndarray, times: np.ndarray,
                  limits: np.ndarray, tolerance: float, method: CheckMethod, unit: str,
                  details: Mapping[str, object] | None = None,
                  per_joint_details: Sequence[Mapping[str, object]] | None = None,
                  ) -> list[CheckResult]:
    """One result per joint for a symmetric bound |x_i| <= limit_i (+ tolerance, the
    absolute one given, + the spec's relative tolerance times limit_i).

    ``values`` (n,) are the signed values at the worst points, ``times`` (n,) [s].
    """
    out = []
    for i, name in enumerate(context.joint_names):
        value, limit = float(values[i]), float(limits[i])
        extra = dict(details or {})
        if per_joint_details is not None:
            extra.update(per_joint_details[i])
        out.append(CheckResult(
            check=check, joint=i, joint_name=name,
            passed=abs(value) <= limit + context.spec.tolerance.slack(tolerance, limit),
            worst_value=value, limit=limit, margin=relative_margin(value, limit),
            time_s=float(times[i]), method=method, details=extra, unit=unit))
    return out


def jsonable_dict(mapping: Mapping[str, object]) -> dict[str, object]:
    """:func:`jsonable` of a mapping (a dict of JSON-safe values, keys as strings)."""
    return {str(k): jsonable(v) for k, v in mapping.items()}


def jsonable(value: object) -> object:
    """Details made JSON-safe: numpy to Python, non-finite floats to None, enums to values."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if value is None or isinstance(value, (bool, int, str)):
        return value
    return str(value)
