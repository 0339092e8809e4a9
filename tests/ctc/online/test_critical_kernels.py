"""The compiled critical durations of candidate references against the numpy reference."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ctc.core.spec import load_spec
from ctc.core.waypoints import TABLE1
from ctc.online.critical_kernels import critical_durations_compiled
from ctc.planners.improved.reference import (
    POSITION_PENALTY,
    ReferenceTask,
    critical_durations,
    segment_coefficients,
)

TABLE2 = load_spec("table2")


def candidates(seed: int, count: int = 24):
    """Seeded random moving starts, durations and interior velocities through Table 1."""
    rng = np.random.default_rng(seed)
    q = TABLE1.positions_rad + rng.normal(0.0, 0.05, TABLE1.positions_rad.shape)
    n = q.shape[1]
    task = ReferenceTask(q, rng.normal(0.0, 1.0, n), np.zeros(n), rng.normal(0.0, 3.0, n),
                         np.zeros(n))
    durations = rng.uniform(0.05, 2.0, (count, q.shape[0] - 1))
    inner = rng.normal(0.0, 1.0, (count, q.shape[0] - 2, n))
    velocities = np.concatenate([np.broadcast_to(task.start_velocity_rad_s, (count, 1, n)),
                                 inner, np.zeros((count, 1, n))], axis=1)
    return task, durations, velocities


@pytest.mark.parametrize("spec", [TABLE2, load_spec("table2-derated"),
                                  replace(TABLE2, jerk_max_rad_s3=np.full(6, 40.0))],
                         ids=["table2", "derated", "jerk"])
@pytest.mark.parametrize("seed", range(3))
def test_compiled_critical_durations_equal_the_reference(spec, seed):
    """On seeded random candidates (moving starts, some leaving the position range) the
    compiled critical durations equal critical_durations' to 1e-12 relative."""
    task, durations, velocities = candidates(seed)
    reference = critical_durations(task, durations, velocities, spec, 16)
    c = segment_coefficients(task, durations, velocities)
    compiled = critical_durations_compiled(c, durations, spec, 16, POSITION_PENALTY)
    assert np.allclose(compiled, reference, rtol=1e-12, atol=0.0)
