"""Tests of the consistency of sampled input: recorded velocities against the change of the
positions, recorded accelerations against the change of the velocities, and the velocity
the positions themselves imply against the limit."""

from __future__ import annotations

import numpy as np

from ctc.core.samples import RECORDED, TrajectorySamples
from ctc.core.spec import builtin_spec
from tests.helpers.rtde_fixture import write_rtde_log
from tests.helpers.toppra_reference import toppra_motion, toppra_samples
from verification.inputs.readers import RtdeSignal, read_rtde_csv
from verification.suite import verify

TABLE2 = builtin_spec("table2")


def _failed_checks(report) -> set[str]:
    return {r.check for r in report.violations}


def test_positions_at_twice_speed_with_the_old_velocity_column_fail():
    """Positions replayed at twice the speed with the original qd/qdd columns fail the
    velocity consistency check, naming the joint, the time and the size of the mismatch."""
    honest = toppra_samples(500.0)
    t = honest.time_s / 2.0  # the same positions, twice as fast
    faked = TrajectorySamples(t, honest.position_rad, honest.velocity_rad_s,
                              honest.acceleration_rad_s2, (),
                              {"velocity": RECORDED, "acceleration": RECORDED})
    report = verify(faked, TABLE2)
    failed = [r for r in report.violations if r.check == "velocity_consistency"]
    assert failed, report
    worst = min(failed, key=lambda r: r.margin)
    assert worst.worst_value > 10 * worst.limit  # by far more than the stated tolerance
    assert worst.time_s is not None
    assert "velocity_from_position" in _failed_checks(report)


def test_a_position_jump_between_rows_fails():
    """A 0.2 rad jump in q between two rows 2 ms apart (qd recorded as smooth) fails."""
    honest = toppra_samples(500.0)
    q = honest.position_rad.copy()
    k = q.shape[0] // 2
    q[k:, 0] += 0.2
    faked = TrajectorySamples(honest.time_s, q, honest.velocity_rad_s,
                              honest.acceleration_rad_s2, (),
                              {"velocity": RECORDED, "acceleration": RECORDED})
    report = verify(faked, TABLE2)
    jumps = [r for r in report.violations if r.check == "velocity_consistency"]
    assert [r.joint for r in jumps] == [0]
    assert abs(jumps[0].time_s - honest.time_s[k - 1]) < 1e-9
    assert abs(jumps[0].worst_value - 0.2) < 0.01
    assert "velocity_from_position" in _failed_checks(report)


def _jerk_limited_spec(samples: TrajectorySamples):
    """table2 with a jerk limit twice the largest jerk of the samples' own acceleration."""
    qdd = samples.acceleration_rad_s2
    jerk = np.abs(np.diff(qdd, axis=0)) / np.diff(samples.time_s)[:, None]
    return TABLE2.with_overrides(jerk_max_rad_s3=2.0 * float(jerk.max()))


def test_acceleration_column_inconsistent_with_velocity_fails_under_a_jerk_limit():
    """With a jerk limit, a qdd column scaled by 1/3 disagrees with the change of qd:
    acceleration_consistency fails; the honest column passes."""
    honest = toppra_samples(500.0)
    spec = _jerk_limited_spec(honest)
    assert "acceleration_consistency" not in _failed_checks(verify(honest, spec))
    faked = TrajectorySamples(honest.time_s, honest.position_rad, honest.velocity_rad_s,
                              honest.acceleration_rad_s2 / 3.0, (),
                              {"velocity": RECORDED, "acceleration": RECORDED})
    assert "acceleration_consistency" in _failed_checks(verify(faked, spec))


def test_acceleration_column_far_from_the_change_of_velocity_fails_without_a_jerk_limit():
    """Without a jerk limit only what the acceleration bound allows is held: a qdd column
    of zeros while qd changes at more than the limit fails."""
    honest = toppra_samples(500.0)
    t = honest.time_s / 2.0  # qd changes four times as fast per second as recorded qdd
    faked = TrajectorySamples(t, honest.position_rad, 2.0 * honest.velocity_rad_s,
                              np.zeros_like(honest.acceleration_rad_s2), (),
                              {"velocity": RECORDED, "acceleration": RECORDED})
    assert "acceleration_consistency" in _failed_checks(verify(faked, TABLE2))


def test_bang_bang_plan_with_segments_shorter_than_a_step_is_consistent(improved_table1):
    """The improved CTC plan (acceleration jumps, segments shorter than 2 ms) sampled at
    500 Hz with its exact derivatives passes every consistency check."""
    samples = improved_table1.sample(500.0)
    recorded = TrajectorySamples(samples.time_s, samples.position_rad, samples.velocity_rad_s,
                                 samples.acceleration_rad_s2, (),
                                 {"velocity": RECORDED, "acceleration": RECORDED})
    report = verify(recorded, TABLE2)
    for name in ("velocity_consistency", "acceleration_consistency"):
        assert all(r.passed for r in report.results_for(name)), report.results_for(name)


def test_honest_toppra_samples_are_consistent():
    """toppra's plan sampled at 500 Hz with its exact derivatives passes every consistency
    check."""
    report = verify(toppra_samples(500.0), TABLE2)
    for name in ("velocity_consistency", "acceleration_consistency", "velocity_from_position"):
        results = report.results_for(name)
        assert results and all(r.passed for r in results), results


def test_honest_rtde_log_is_consistent_for_both_signals(tmp_path):
    """A realistic RTDE log (target, and the measured signal with encoder noise) passes the
    consistency checks; the tolerance comes from the log's own sampling and noise."""
    motion, duration = toppra_motion(slowdown=1.2)
    path = tmp_path / "log.csv"
    write_rtde_log(path, motion, duration)
    for signal in (RtdeSignal.TARGET, RtdeSignal.ACTUAL):
        report = verify(read_rtde_csv(path, signal), TABLE2)
        checked = [r for r in report.results
                   if r.check.endswith("consistency") or r.check == "velocity_from_position"]
        assert checked, report.skipped
        assert all(r.passed for r in checked), (signal, checked)


def test_consistency_tolerance_is_stated():
    """Each consistency result states its tolerance rule and the noise it allowed for."""
    report = verify(toppra_samples(500.0), TABLE2)
    result = report.results_for("velocity_consistency")[0]
    assert "tolerance" in result.details
    assert result.unit == "rad"


def test_estimated_velocities_get_no_consistency_check():
    """Without a recorded qd column there is nothing to compare: the check is skipped."""
    report = verify(toppra_samples(500.0, derivatives=False), TABLE2)
    assert "velocity_consistency" in {s.check for s in report.skipped}
    assert not np.any([r.check == "velocity_consistency" for r in report.results])
