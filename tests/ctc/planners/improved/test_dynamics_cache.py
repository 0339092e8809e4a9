"""The improved CTC with Drake's terms kept across plans (a replan loop's cache)."""

from __future__ import annotations

import numpy as np

from ctc.planners.improved.planner import ImprovedCtcPlanner
from ctc.topp.torque_rows import PathDynamicsCache


def test_planner_with_a_kept_cache_plans_the_same(table1_problem, improved_table1) -> None:
    """A planner keeping Drake's terms across plans returns the same trajectory, from cache."""
    cache = PathDynamicsCache()
    planner = ImprovedCtcPlanner(dynamics_cache=cache)
    first = planner.plan(table1_problem).trajectory
    misses = cache.misses
    second = planner.plan(table1_problem).trajectory
    assert misses > 0 and cache.misses == misses
    for trajectory in (first, second):
        assert trajectory.duration_s == improved_table1.duration_s
        np.testing.assert_array_equal(trajectory.breaks_s, improved_table1.breaks_s)
