"""Verification speed: the suite timed on 10,000 samples x 6 joints and on an exact
trajectory of 1,000 quintic segments (in memory and from its files), with the kinematic
checks, and the torque check for comparison, also on the improved CTC's Table 1 plans
under table2 and payload5 (where the certified torque check works closest to the limit)."""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from ctc.core.problem import PlanningProblem
from ctc.core.samples import TrajectorySamples
from ctc.core.spec import ConstraintSpec, builtin_spec
from ctc.core.trajectory import JointTrajectory
from ctc.core.waypoints import TABLE1
from ctc.planners.base import PlannerKind
from verification.bench.session import BenchSession
from verification.bench.timing import TimingStats, time_calls
from verification.checks.base import Check
from verification.checks.catalogue import default_checks
from verification.checks.torque import TorqueCheck
from verification.inputs.readers import load_trajectory
from verification.suite import VerificationReport, verify

VERIFY_SPEED_SPEC = "table2-derated"
VERIFY_SPEED_JERK_RAD_S3 = 1000.0
VERIFY_SPEED_DURATION_S = 20.0
# the specs of the Table 1 plans whose torque check is timed
TABLE1_TORQUE_SPECS = ("table2", "payload5")

# What a case verifies: made (or read from its file) inside the timed call.
Subject = Callable[[], JointTrajectory | TrajectorySamples]


@dataclass(frozen=True)
class VerifySpeedCase:
    """One verification speed measurement: what was verified, with which checks, how fast."""

    label: str
    checks: str
    timing: TimingStats
    passed: bool
    input_size: int
    input_unit: str
    failed_checks: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return {"label": self.label, "checks": self.checks, "timing": self.timing.to_dict(),
                "passed": self.passed, "failed_checks": list(self.failed_checks),
                "input_size": self.input_size, "input_unit": self.input_unit}


def verification_speed_spec() -> ConstraintSpec:
    """table2-derated with a jerk limit, so that every kinematic check runs."""
    return builtin_spec(VERIFY_SPEED_SPEC).with_overrides(
        jerk_max_rad_s3=VERIFY_SPEED_JERK_RAD_S3)


def synthetic_trajectory(segments: int, spec: ConstraintSpec,
                         duration_s: float = VERIFY_SPEED_DURATION_S) -> JointTrajectory:
    """A C2 quintic trajectory of ``segments`` segments that keeps ``spec``, rest to rest.

    Joint j follows q = lo + 0.1 span + 0.8 span sin^2(pi (j+1) t / T): inside the range,
    at rest at both ends, well inside the Table 2 speed, acceleration and jerk limits; the
    knots carry its exact q, qd and qdd.
    """
    lo, hi = spec.position_min_rad, spec.position_max_rad
    span = hi - lo
    n = span.size
    t = np.linspace(0.0, duration_s, segments + 1)
    w = np.pi * np.arange(1, n + 1) / duration_s
    phase = t[:, None] * w[None, :]
    amp = 0.8 * span
    q = lo + 0.1 * span + amp * np.sin(phase) ** 2
    qd = amp * w * np.sin(2.0 * phase)
    qdd = 2.0 * amp * w**2 * np.cos(2.0 * phase)
    return JointTrajectory.from_quintic_hermite(t, q, qd, qdd, spec.joint_names)


def _failed_checks(report: VerificationReport) -> tuple[str, ...]:
    return tuple(sorted({f"{r.check} ({r.method.value})" for r in report.violations}))


def _kinematic_call(subject: Subject, spec: ConstraintSpec, waypoints: np.ndarray,
                    checks: Sequence[Check]) -> Callable[[], VerificationReport]:
    return lambda: verify(subject(), spec, waypoints=waypoints, require_rest=True,
                          checks=checks)


def _torque_call(subject: Subject, spec: ConstraintSpec,
                 model: object) -> Callable[[], VerificationReport]:
    return lambda: verify(subject(), spec, model=model, checks=(TorqueCheck(),))


def verification_speed(session: BenchSession) -> tuple[VerifySpeedCase, ...]:
    """Time the suite on 10,000 samples x 6 joints and on a 1,000-segment exact trajectory."""
    config = session.config
    spec = verification_speed_spec()
    trajectory = synthetic_trajectory(config.verify_segments, spec)
    t = np.linspace(trajectory.start_time_s, trajectory.end_time_s, config.verify_samples)
    recorded = TrajectorySamples(t, trajectory.position(t), trajectory.velocity(t),
                                 trajectory.acceleration(t), spec.joint_names)
    positions = TrajectorySamples(t, trajectory.position(t), joint_names=spec.joint_names)
    waypoints = trajectory.position(np.linspace(0.0, trajectory.end_time_s, 10))
    kinematic = tuple(c for c in default_checks() if not isinstance(c, TorqueCheck))
    model = session.model(spec.payload_kg)
    cases = []
    with tempfile.TemporaryDirectory(prefix="ctc-bench-") as tmp:
        json_path, csv_path = Path(tmp) / "exact.json", Path(tmp) / "samples.csv"
        trajectory.save_json(json_path)
        recorded.save_csv(csv_path)
        n, m = config.verify_samples, config.verify_segments
        subjects: tuple[tuple[str, str, int, Subject], ...] = (
            (f"{n} samples x 6, recorded qd/qdd", "samples", n, lambda: recorded),
            (f"{n} samples x 6, qd/qdd estimated", "samples", n, lambda: positions),
            (f"CSV file, {n} samples: read + verify", "samples", n,
             lambda: load_trajectory(csv_path)),
            (f"exact, {m} quintic segments", "segments", m, lambda: trajectory),
            (f"exact JSON file, {m} segments: read + verify", "segments", m,
             lambda: load_trajectory(json_path)),
        )
        for label, unit, size, subject in subjects:
            timing, report = time_calls(_kinematic_call(subject, spec, waypoints, kinematic),
                                        config.verify_repeats)
            cases.append(VerifySpeedCase(label, "kinematic", timing, report.passed, size, unit,
                                         _failed_checks(report)))
        for label, unit, size, subject in (subjects[0], subjects[3]):
            timing, report = time_calls(_torque_call(subject, spec, model),
                                        config.verify_repeats)
            cases.append(VerifySpeedCase(label, "torque", timing, report.passed, size, unit,
                                         _failed_checks(report)))
    cases.extend(_table1_torque_cases(session))
    return tuple(cases)


def _same(trajectory: JointTrajectory) -> JointTrajectory:
    return trajectory


def _table1_torque_cases(session: BenchSession) -> list[VerifySpeedCase]:
    """The torque check timed on the improved CTC's Table 1 plan under each of
    :data:`TABLE1_TORQUE_SPECS` (planned once, outside the timing)."""
    cases = []
    for name in TABLE1_TORQUE_SPECS:
        spec = builtin_spec(name)
        planner = session.planners[PlannerKind.IMPROVED.value]
        plan = planner.plan(PlanningProblem(TABLE1, spec)).trajectory
        subject: Subject = partial(_same, plan)
        timing, report = time_calls(_torque_call(subject, spec, session.model(spec.payload_kg)),
                                    session.config.verify_repeats)
        cases.append(VerifySpeedCase(f"Table 1 improved plan under {name}", "torque", timing,
                                     report.passed, plan.num_segments, "segments",
                                     _failed_checks(report)))
    return cases


__all__ = [
    "VERIFY_SPEED_SPEC",
    "VerifySpeedCase",
    "synthetic_trajectory",
    "verification_speed",
    "verification_speed_spec",
]
