"""The kinematic critical scales solved on the candidate segments only equal those solved
on every segment."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.spec import builtin_spec
from ctc.planners.improved.scales import (
    candidate_segments,
    kinematic_scales,
    kinematic_scales_reference,
)
from tests.helpers.trajectories import random_trajectory


@pytest.mark.parametrize("spec_name", ["table2", "table2-derated"])
def test_pruned_scales_equal_the_scales_over_every_segment(spec_name):
    """On 40 seeded random quintic trajectories (and each played 3x faster), the velocity
    and (derated) acceleration scales equal the all-segment figures bit for bit."""
    spec = builtin_spec(spec_name)
    for seed in range(40):
        trajectory = random_trajectory(seed, segments=30, scale=1.5)
        for played in (trajectory, trajectory.time_scaled(1.0 / 3.0)):
            assert kinematic_scales(played, spec) == kinematic_scales_reference(played, spec)


def test_the_segment_attaining_the_largest_start_value_is_a_candidate():
    """A segment is dropped only when its bound is below a value another attains."""
    upper = np.array([[1.0, 0.2], [0.5, 0.4], [2.0, 0.1]])
    attained = np.array([[0.9, 0.1], [0.3, 0.3], [0.6, 0.0]])
    assert candidate_segments(upper, attained).tolist() == [True, False, True]
