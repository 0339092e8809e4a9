"""Benchmark (not a test): kinematic checks on 10,000 samples x 6 joints, and on an exact
trajectory of 10,000 quintic segments. Run: ``python -m tests.verification.bench_verify_speed``.

Prints the best of several runs of ``verify`` with every check but torque, for samples
with recorded derivatives, with estimated derivatives, and for the exact form.
"""

from __future__ import annotations

import time

import numpy as np

import ur5e
from ctc import JointTrajectory, TrajectorySamples, load_spec
from verification.checks import (
    AccelerationCheck,
    ContinuityCheck,
    DeratedAccelerationCheck,
    JerkCheck,
    PositionCheck,
    RestCheck,
    TorqueCheck,
    VelocityCheck,
    WaypointCheck,
)
from verification.suite import verify

SAMPLES = 10_000
REPEATS = 5


def kinematic_checks():
    return (PositionCheck(), VelocityCheck(), AccelerationCheck(), DeratedAccelerationCheck(),
            JerkCheck(), RestCheck(), ContinuityCheck(), WaypointCheck())


def best_time(fn) -> float:
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    rng = np.random.default_rng(0)
    knots = 1 + SAMPLES // 10
    t_knots = np.linspace(0.0, 20.0, knots)
    q = np.cumsum(rng.normal(0.0, 0.01, (knots, 6)), axis=0) + np.array([0, 0, -0.7, -1.5, 0,
                                                                        0])
    traj = JointTrajectory.from_quintic_hermite(t_knots, q, np.zeros_like(q), np.zeros_like(q))
    t = np.linspace(0.0, 20.0, SAMPLES)
    recorded = TrajectorySamples(t, traj.position(t), traj.velocity(t), traj.acceleration(t))
    positions_only = TrajectorySamples(t, traj.position(t))
    spec = load_spec("table2-derated").with_overrides(jerk_max_rad_s3=1e4)
    waypoints = traj.position(t_knots[::250])
    cases = {
        f"{SAMPLES} samples x 6, recorded qd/qdd": recorded,
        f"{SAMPLES} samples x 6, qd/qdd estimated": positions_only,
        f"exact, {traj.num_segments} quintic segments": traj,
    }
    for label, subject in cases.items():
        plain = best_time(lambda s=subject: verify(s, spec, require_rest=True,
                                                   checks=kinematic_checks()[:-1]))
        with_wp = best_time(lambda s=subject: verify(s, spec, waypoints=waypoints,
                                                     checks=kinematic_checks()))
        print(f"{label}: {plain * 1e3:.1f} ms (kinematic checks, rest, continuity, impact); "
              f"{with_wp * 1e3:.1f} ms with {waypoints.shape[0]} waypoints")
    model = ur5e.load_model(spec.payload_kg)
    torque_only = (TorqueCheck(),)
    for label, subject in ((f"{SAMPLES} samples", recorded),
                           (f"exact, {traj.duration_s:.0f} s at 2 kHz", traj)):
        seconds = best_time(lambda s=subject: verify(s, spec, model=model,
                                                     checks=torque_only))
        print(f"torque check, {label}: {seconds * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
