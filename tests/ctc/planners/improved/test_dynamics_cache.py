"""The improved CTC with Drake's terms kept across plans (a replan loop's cache)."""

from __future__ import annotations

import dataclasses

import numpy as np

from ctc.planners.improved.config import ImprovedCtcConfig
from ctc.planners.improved.planner import ImprovedCtcPlanner
from ctc.topp.torque_rows import PathDynamicsCache, PathDynamicsSource


def test_planner_with_a_kept_cache_plans_the_same(table1_problem, improved_table1) -> None:
    """A planner keeping Drake's terms across plans returns the same trajectory, from cache."""
    cache = PathDynamicsCache()
    config = dataclasses.replace(ImprovedCtcConfig(), path_dynamics=PathDynamicsSource.DRAKE)
    planner = ImprovedCtcPlanner(config, dynamics_cache=cache)
    first = planner.plan(table1_problem).trajectory
    misses = cache.misses
    second = planner.plan(table1_problem).trajectory
    assert misses > 0 and cache.misses == misses
    for trajectory in (first, second):
        assert trajectory.duration_s == improved_table1.duration_s
        np.testing.assert_array_equal(trajectory.breaks_s, improved_table1.breaks_s)


def test_drake_and_newton_euler_rows_plan_the_same(table1_problem, improved_table1) -> None:
    """Torque rows from Drake instead of the compiled Newton-Euler recursion give the same
    Table 1 plan to 1e-9 (the two agree on the coefficients to rounding)."""
    config = dataclasses.replace(ImprovedCtcConfig(), path_dynamics=PathDynamicsSource.DRAKE)
    drake = ImprovedCtcPlanner(config).plan(table1_problem).trajectory
    assert ImprovedCtcConfig().path_dynamics is PathDynamicsSource.NEWTON_EULER
    np.testing.assert_allclose(drake.duration_s, improved_table1.duration_s, rtol=1e-9)
    np.testing.assert_allclose(drake.breaks_s, improved_table1.breaks_s, rtol=1e-9,
                               atol=1e-12)
