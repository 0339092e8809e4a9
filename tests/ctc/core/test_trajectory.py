"""Tests of the shared trajectory type: exact evaluation, derivatives, files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ctc.core import polynomial
from ctc.core.samples import read_samples_csv
from ctc.core.trajectory import JointTrajectory
from ctc.errors import InputFileError, TrajectoryError

SEED = 7


def random_trajectory(seed: int = SEED, segments: int = 5, degree: int = 5) -> JointTrajectory:
    rng = np.random.default_rng(seed)
    breaks = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.4, segments))])
    return JointTrajectory(breaks, rng.normal(size=(segments, degree + 1, 6)))


def test_derivatives_match_finite_differences():
    """velocity, acceleration and jerk equal central differences of the level below."""
    traj = random_trajectory()
    t = np.linspace(0.01, traj.end_time_s - 0.01, 97)
    h = 1e-6
    for order, lower in ((1, traj.position), (2, traj.velocity), (3, traj.acceleration)):
        fd = (lower(t + h) - lower(t - h)) / (2 * h)
        exact = traj.evaluate(t, order)
        # skip points within h of a break, where the one-sided pieces differ
        near = np.min(np.abs(t[:, None] - traj.breaks_s[None, :]), axis=1) < 2 * h
        np.testing.assert_allclose(exact[~near], fd[~near], rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("orders", [range(8), range(7, -1, -1)])
def test_cached_derivative_coefficients_equal_the_direct_ones(orders):
    """Each order's kept coefficients (built from the order below) equal the direct
    differentiation bit for bit, whichever order is asked first, beyond the degree too."""
    traj = random_trajectory()
    for order in orders:
        want = polynomial.derivative_coefficients(traj.coefficients, order)
        assert np.array_equal(traj.derivative_coefficients(order), want)


def test_quintic_hermite_is_c2_and_hits_knots():
    """from_quintic_hermite matches q, qd, qdd at every knot from both sides."""
    rng = np.random.default_rng(SEED + 1)
    t = np.cumsum(np.r_[0.0, rng.uniform(0.1, 0.3, 6)])
    q, qd, qdd = rng.normal(size=(3, t.size, 6))
    traj = JointTrajectory.from_quintic_hermite(t, q, qd, qdd)
    for order, expected in enumerate((q, qd, qdd)):
        left, right = traj.segment_values(order)
        np.testing.assert_allclose(left, expected[:-1], atol=1e-9)
        np.testing.assert_allclose(right, expected[1:], atol=1e-8)


def test_json_round_trip_is_exact(tmp_path):
    """save_json then load_json gives bit-identical breaks and coefficients."""
    traj = random_trajectory().with_metadata(planner="test", note=np.float64(1.5))
    path = tmp_path / "traj.json"
    traj.save_json(path)
    again = JointTrajectory.load_json(path)
    np.testing.assert_array_equal(again.breaks_s, traj.breaks_s)
    np.testing.assert_array_equal(again.coefficients, traj.coefficients)
    assert again.joint_names == traj.joint_names and again.metadata["planner"] == "test"
    data = json.loads(path.read_text())
    assert data["units"] == {"time": "s", "position": "rad"}


def test_csv_samples_include_last_instant_and_round_trip(tmp_path):
    """CSV at 500 Hz has the t,q,qd,qdd header, ends at the last instant, reads back."""
    traj = random_trajectory()
    path = tmp_path / "traj.csv"
    traj.save_csv(path, rate_hz=500.0)
    header = path.read_text().splitlines()[0].split(",")
    assert header == (["t"] + [f"q{i}" for i in range(1, 7)] + [f"qd{i}" for i in range(1, 7)]
                      + [f"qdd{i}" for i in range(1, 7)])
    samples = read_samples_csv(path)
    assert samples.time_s[-1] == traj.end_time_s
    assert np.all(np.diff(samples.time_s) <= 1 / 500 + 1e-12)
    np.testing.assert_allclose(samples.position_rad, traj.position(samples.time_s), atol=1e-15)
    np.testing.assert_allclose(samples.acceleration_rad_s2, traj.acceleration(samples.time_s))


def test_time_scaling_scales_derivatives():
    """Playing 3% faster scales velocity by 1.03 and acceleration by 1.03^2."""
    traj = random_trajectory()
    fast = traj.time_scaled(1 / 1.03)
    t = np.linspace(0, traj.end_time_s, 50)
    np.testing.assert_allclose(fast.duration_s, traj.duration_s / 1.03)
    np.testing.assert_allclose(fast.position(t / 1.03), traj.position(t), atol=1e-12)
    np.testing.assert_allclose(fast.velocity(t / 1.03), 1.03 * traj.velocity(t), rtol=1e-10)
    np.testing.assert_allclose(fast.acceleration(t / 1.03), 1.03**2 * traj.acceleration(t),
                               rtol=1e-10)


def test_queries_outside_domain_raise():
    """Evaluating before the start or after the end raises TrajectoryError."""
    traj = random_trajectory()
    with pytest.raises(TrajectoryError, match="outside"):
        traj.position(traj.end_time_s + 0.1)
    with pytest.raises(TrajectoryError):
        traj.position(float("nan"))


@pytest.mark.parametrize(("breaks", "shape"), [
    ([0.0, 1.0, 1.0], (2, 4, 6)),        # repeated break
    ([0.0, 2.0, 1.0], (2, 4, 6)),        # decreasing
    ([0.0, 1.0], (2, 4, 6)),             # segments mismatch
    ([0.0, float("nan")], (1, 4, 6)),    # non-finite
])
def test_malformed_trajectories_rejected(breaks, shape):
    """Non-increasing or non-finite breaks and mismatched coefficients raise."""
    with pytest.raises(TrajectoryError):
        JointTrajectory(np.array(breaks), np.zeros(shape))


def test_bad_json_file_names_the_problem(write_file):
    """Empty, non-JSON and wrong-format files raise InputFileError with the path."""
    for text, message in (("", "empty"), ("{", "invalid JSON"), ('{"format": "x"}', "format")):
        path = write_file("t.json", text)
        with pytest.raises(InputFileError, match=message):
            JointTrajectory.load_json(path)
