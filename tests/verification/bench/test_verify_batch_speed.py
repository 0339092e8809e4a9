"""The bench's verify-batch rows: a fleet's RTDE logs on 1 and 2 local workers, outcomes
equal, the speed-up the throughput ratio (no timing asserted); the logs as the recorder
writes them."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from verification.bench.config import BenchConfig
from verification.bench.fleet_logs import header, log_table, motion, write_fleet
from verification.bench.verify_batch_speed import batch_verify_speed
from verification.inputs.readers import RtdeSignal, read_rtde_csv


def test_rows_agree_and_give_the_speedup():
    """Three logs on 1 and 2 workers: both verified every log, each passing, with the same
    outcomes; the speed-up is the ratio of files per second."""
    session = SimpleNamespace(config=BenchConfig(verify_batch_logs=3), say=lambda line: None)
    speed = batch_verify_speed(session)
    assert speed is not None
    one, two = speed.run(1), speed.run(2)
    assert one is not None and two is not None
    assert one.files == two.files == 3 and one.passed == two.passed == 3
    assert two.same_outcomes and one.cpu_s is not None and two.cpu_s is not None
    assert speed.speedup == two.files_per_s / one.files_per_s


def test_quick_config_runs_no_batch():
    """The quick preset has no verify-batch rows."""
    session = SimpleNamespace(config=BenchConfig.quick(), say=lambda line: None)
    assert batch_verify_speed(session) is None


def test_fleet_log_reads_back_as_its_motion_at_rest_at_both_ends(tmp_path):
    """A written log has the recorder's 118 columns and 5,001 rows at 2 ms; it reads back
    to the motion's q, qd, qdd to the last digit, at rest at both ends; later logs are
    copies of the distinct ones."""
    paths = write_fleet(tmp_path, 11)
    assert len(header()) == log_table(0).shape[1] == 118
    samples = read_rtde_csv(paths[1], RtdeSignal.TARGET)
    t = samples.time_s - samples.time_s[0]
    np.testing.assert_allclose(np.diff(t), 0.002, atol=1e-9)
    q, qd, qdd = motion(1, np.round(t / 0.002) * 0.002)
    np.testing.assert_array_equal(samples.position_rad, q)
    np.testing.assert_array_equal(samples.velocity_rad_s, qd)
    np.testing.assert_array_equal(samples.acceleration_rad_s2, qdd)
    assert samples.num_samples == 5001
    np.testing.assert_allclose(samples.velocity_rad_s[[0, -1]], 0.0, atol=1e-12)
    assert open(paths[10]).read() == open(paths[0]).read()
