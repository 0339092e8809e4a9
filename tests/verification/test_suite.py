"""Tests of ``verify`` and its report: the must-show toppra gate, the RTDE log, the API."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ctc.core.spec import ConstraintSpec, load_spec
from ctc.core.trajectory import JointTrajectory
from ctc.core.waypoints import TABLE1
from tests.helpers.rtde_fixture import write_rtde_log
from tests.helpers.toppra_reference import table1_toppra, toppra_motion, toppra_samples
from verification.checks.base import CheckMethod, CheckResult
from verification.errors import VerificationError
from verification.inputs.readers import RtdeSignal, read_rtde_csv
from verification.suite import VerificationReport, verify


@pytest.fixture(scope="module")
def toppra_500hz():
    return toppra_samples(500.0)


def test_toppra_table1_passes_table2(toppra_500hz):
    """toppra's Table 1 trajectory sampled at 500 Hz keeps Table 2 (incl. torque)."""
    report = verify(toppra_500hz, load_spec("table2"), waypoints=TABLE1)
    assert isinstance(report, VerificationReport)
    assert report.passed, report.violations
    util = report.utilisation()
    print("toppra utilisation:", util)
    assert 0.99 < util["velocity"] <= 1.0
    assert util["acceleration"] == pytest.approx(1.0, abs=1e-9)


def test_toppra_three_percent_faster_fails_on_velocity_and_acceleration():
    """The same motion 3% faster fails velocity and acceleration on joints 1 and 4, at the
    instants of the peaks (mid-motion for velocity)."""
    report = verify(toppra_samples(500.0, speedup=1.03), load_spec("table2"))
    assert not report.passed
    failed = {(r.check, r.joint) for r in report.violations}
    assert failed == {("velocity", 0), ("velocity", 3), ("acceleration", 0),
                      ("acceleration", 3), ("velocity_from_position", 0),
                      ("velocity_from_position", 3)}
    velocity = report.results_for("velocity")[0]
    assert velocity.worst_value == pytest.approx(3.1249 * 1.03, abs=2e-3)
    assert 0.45 < velocity.time_s < 0.53
    worst = report.worst_violation
    assert worst.check == "acceleration" and worst.margin == pytest.approx(1 - 1.03**2,
                                                                          abs=1e-9)


def test_toppra_exact_limits_reached():
    """toppra at 100 grid points peaks at 6.28 rad/s^2 + O(1e-13) (inside the tolerance)."""
    traj = table1_toppra()
    t = np.linspace(0.0, traj.duration, 100001)
    peak = np.abs(traj(t, 2)).max()
    print(f"toppra: duration {traj.duration:.6f} s, peak |qd| {np.abs(traj(t, 1)).max():.6f},"
          f" peak |qdd| - 6.28 = {peak - 6.28:.3e}")
    assert 0.0 <= peak - 6.28 < 1e-9


def test_rtde_log_target_passes_and_actual_is_an_estimate(tmp_path):
    """An RTDE log of the toppra motion at 80% speed passes on the target signal (recorded
    qdd) and on the actual signal, whose acceleration results say they are estimates."""
    motion, duration = toppra_motion(slowdown=1.25)
    path = tmp_path / "robot_data.csv"
    write_rtde_log(path, motion, duration, seed=3)
    spec = load_spec("table2")
    target = verify(read_rtde_csv(path, RtdeSignal.TARGET), spec, require_rest=True)
    assert target.passed, target.violations
    assert target.results_for("acceleration")[0].method is CheckMethod.SAMPLED
    actual = verify(read_rtde_csv(path, RtdeSignal.ACTUAL), spec)
    assert actual.passed, actual.violations
    acc = actual.results_for("acceleration")[0]
    assert acc.method is CheckMethod.ESTIMATED_DERIVATIVES
    assert "estimate" in acc.details["acceleration_source"]
    assert actual.results_for("velocity")[0].method is CheckMethod.SAMPLED


def test_rtde_log_of_a_too_fast_motion_fails(tmp_path):
    """The motion 3% faster than toppra's fails velocity on the target signal."""
    motion, duration = toppra_motion(slowdown=1 / 1.03)
    path = tmp_path / "fast.csv"
    write_rtde_log(path, motion, duration)
    report = verify(read_rtde_csv(path), load_spec("table2"))
    assert {r.check for r in report.violations} >= {"velocity", "acceleration"}


def test_report_api_fields_and_json():
    """Report: passed, results, violations, worst_violation, utilisation, impact, to_dict."""
    c = np.zeros((1, 3, 6))
    c[0, 0, :] = [0.0, 0.0, -0.5, -1.0, 0.0, 0.0]
    c[0, 1, 0] = 3.2
    traj = JointTrajectory(np.array([0.0, 0.1]), c)
    report = verify(traj, load_spec("table2"))
    assert not report.passed
    assert report.violations == (report.worst_violation,)
    worst = report.worst_violation
    assert isinstance(worst, CheckResult)
    assert (worst.check, worst.joint, worst.joint_name) == ("velocity", 0, "shoulder_pan_joint")
    assert worst.margin == pytest.approx((3.14 - 3.2) / 3.14)
    assert "velocity shoulder_pan_joint FAIL" in repr(worst)
    assert report.utilisation()["velocity"] == pytest.approx(3.2 / 3.14)
    data = json.loads(json.dumps(report.to_dict(), allow_nan=False))
    assert data["passed"] is False and len(data["results"]) == len(report.results)
    assert {s["check"] for s in data["skipped"]} == {"acceleration_derated", "jerk", "rest",
                                                     "waypoint", "velocity_from_position",
                                                     "velocity_consistency",
                                                     "acceleration_consistency"}
    assert len(report.impact.peak_jerk_rad_s3) == 6


def test_every_result_names_check_joint_and_method():
    """One result per check and joint for the per-joint checks, each with a method."""
    report = verify(toppra_samples(250.0), load_spec("table2-derated"))
    per_joint = [c for c in report.check_names]
    for name in per_joint:
        joints = [r.joint for r in report.results_for(name)]
        assert joints == list(range(6)), name
    assert all(isinstance(r.method, CheckMethod) for r in report.results)


def test_joint_count_mismatch_is_an_error():
    """A 5-joint trajectory against a 6-joint spec raises VerificationError."""
    traj = JointTrajectory(np.array([0.0, 1.0]), np.zeros((1, 2, 5)))
    with pytest.raises(VerificationError, match="trajectory has 5 joints"):
        verify(traj, load_spec("table2"))


def test_joint_name_mismatch_is_an_error():
    """Named joints that differ from the spec's raise; generic q1..qn names are accepted."""
    names = ("a", "b", "c", "d", "e", "f")
    traj = JointTrajectory(np.array([0.0, 1.0]), np.zeros((1, 2, 6)) - 0.1, names)
    with pytest.raises(VerificationError, match="joint 1 of the trajectory is 'a'"):
        verify(traj, load_spec("table2"))
    generic = JointTrajectory(np.array([0.0, 1.0]), np.zeros((1, 2, 6)) - 0.1)
    assert verify(generic, load_spec("table2")).joint_names == load_spec("table2").joint_names


def test_torque_limits_on_a_non_ur5e_spec_are_an_error():
    """torque_max on a 7-joint spec cannot be checked with the UR5e model: an error, not a
    silent skip."""
    spec = ConstraintSpec(position_min_rad=-1, position_max_rad=1, velocity_max_rad_s=1,
                          acceleration_max_rad_s2=1, torque_max_Nm=10.0,
                          joint_names=tuple(f"j{i}" for i in range(7)))
    traj = JointTrajectory(np.array([0.0, 1.0]), np.zeros((1, 1, 7)))
    with pytest.raises(VerificationError, match="torque model"):
        verify(traj, spec)


def test_model_with_another_payload_is_an_error(ur5e_model_5kg):
    """A model carrying 5 kg against a 0 kg spec is refused."""
    traj = JointTrajectory(np.array([0.0, 1.0]), np.zeros((1, 1, 6)) - 0.1)
    with pytest.raises(VerificationError, match=r"5\.0 kg"):
        verify(traj, load_spec("table2"), model=ur5e_model_5kg)


def test_waypoints_of_the_wrong_width_are_an_error():
    """Waypoints with 5 columns for a 6-joint trajectory raise VerificationError."""
    traj = JointTrajectory(np.array([0.0, 1.0]), np.zeros((1, 1, 6)) - 0.1)
    with pytest.raises(VerificationError, match="waypoints"):
        verify(traj, load_spec("table2"), waypoints=np.zeros((2, 5)))


@pytest.mark.parametrize("seed", range(8))
def test_sampling_never_finds_more_than_the_exact_check(seed):
    """On seeded random quintic trajectories, every kinematic utilisation from 2 kHz samples
    (exact values at the samples) is at most the exact one, and an exact pass implies a
    sampled pass."""
    from tests.helpers.trajectories import random_trajectory

    traj = random_trajectory(seed, scale=0.5)
    spec = load_spec("table2-derated")
    exact = verify(traj, spec)
    sampled = verify(traj.sample(2000.0), spec)
    for name in ("position", "velocity", "acceleration", "acceleration_derated"):
        assert sampled.utilisation()[name] <= exact.utilisation()[name] + 1e-12, \
            f"seed {seed} check {name}"
    if exact.passed:
        assert sampled.passed, f"seed {seed}"
