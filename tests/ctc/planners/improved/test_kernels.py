"""The compiled swarm objective against the numpy path-time estimate on seeded swarms."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.spec import ConstraintSpec
from ctc.core.waypoints import TABLE1
from ctc.planners.improved.reference import (
    ReferenceTask,
    path_time_estimates,
    path_time_estimates_compiled,
)
from ctc.planners.improved.search import SearchBox, heuristic_reference


def swarm(task: ReferenceTask, spec: ConstraintSpec, seed: int, particles: int = 12,
          ) -> tuple[np.ndarray, np.ndarray]:
    """Durations and velocities of a uniform random swarm over the search box."""
    durations0, _ = heuristic_reference(task, spec)
    box = SearchBox.around(task, durations0, spec)
    rng = np.random.default_rng(seed)
    X = box.lower + (box.upper - box.lower) * rng.random((particles, box.lower.size))
    return box.decode(X)


@pytest.mark.parametrize("seed", (1, 9, 40))
@pytest.mark.parametrize("moving_ends", (False, True))
def test_path_time_kernel_matches_numpy(table2_derated: ConstraintSpec, seed: int,
                                        moving_ends: bool) -> None:
    """Compiled and numpy path-time estimates agree to 1e-9 (rest or moving ends)."""
    rng = np.random.default_rng(seed)
    waypoints = TABLE1.positions_rad + 0.3 * rng.standard_normal(TABLE1.positions_rad.shape)
    end_velocity = 0.2 * rng.standard_normal(6) if moving_ends else np.zeros(6)
    end_acceleration = 0.5 * rng.standard_normal(6) if moving_ends else np.zeros(6)
    task = ReferenceTask(waypoints, end_velocity, -end_velocity, end_acceleration,
                         -end_acceleration)
    durations, velocities = swarm(task, table2_derated, seed)
    expected = path_time_estimates(task, durations, velocities, table2_derated, 16)
    got = path_time_estimates_compiled(task, durations, velocities, table2_derated, 16)
    assert np.all(np.isfinite(expected))
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=0.0)
