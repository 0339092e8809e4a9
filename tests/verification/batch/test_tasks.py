"""Tests of a campaign's seeded tasks: seeds, the one random-task generator, near limits."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.errors import ConfigError
from verification.batch.tasks import (
    CampaignSettings,
    campaign_tasks,
    is_near_limits,
    task_problem,
    task_seed,
)
from verification.bench.problems import random_task


def test_task_seed_depends_on_campaign_seed_and_index_only():
    """The same (S, i) gives the same seed; other S or i give others (no overlap in 1,000)."""
    assert task_seed(7, 3) == task_seed(7, 3)
    seeds = {task_seed(s, i) for s in (0, 1) for i in range(500)}
    assert len(seeds) == 1000


def test_skipped_seeds_are_left_out_in_index_order():
    """campaign_tasks yields indices in order and leaves out the seeds it is told to skip."""
    settings = CampaignSettings(tasks=6, seed=3)
    every = list(campaign_tasks(settings))
    rest = list(campaign_tasks(settings, frozenset({every[1].seed, every[4].seed})))
    assert [t.index for t in every] == list(range(6))
    assert [t.index for t in rest] == [0, 2, 3, 5]


@pytest.mark.parametrize("near", [0.0, 1.0])
def test_default_campaign_task_is_the_bench_random_task(near):
    """Under the random spec with 2..8 waypoints a campaign task is exactly the bench's
    random task of that seed (one generator), near-limit or not."""
    for seed in (5, 123456, 4000000000):
        problem, is_near = task_problem(CampaignSettings(tasks=1, near_limits_fraction=near),
                                        seed)
        bench = random_task(seed, near_limits=is_near).problem
        assert is_near is (near == 1.0)
        np.testing.assert_array_equal(problem.waypoints.positions_rad,
                                      bench.waypoints.positions_rad)
        np.testing.assert_array_equal(problem.spec.acceleration_max_rad_s2,
                                      bench.spec.acceleration_max_rad_s2)


def test_near_limit_tasks_hug_the_range_ends():
    """A near-limit task has two or three joints of every waypoint within 1-8% of a range
    end; the share of near-limit tasks follows the fraction."""
    settings = CampaignSettings(tasks=1, spec="table2", near_limits_fraction=1.0)
    for seed in range(20):
        problem, near = task_problem(settings, seed)
        spec = problem.spec
        span = spec.position_max_rad - spec.position_min_rad
        gap = np.minimum(problem.waypoints.positions_rad - spec.position_min_rad,
                         spec.position_max_rad - problem.waypoints.positions_rad) / span
        close = np.sum((gap >= 0.01 - 1e-12) & (gap <= 0.08 + 1e-12), axis=1)
        # the other joints stay in the inner 80% (gap >= 10%), so exactly two or three
        assert near and np.all((close >= 2) & (close <= 3)), (seed, gap)
    share = np.mean([is_near_limits(task_seed(0, i), 0.5) for i in range(2000)])
    assert 0.45 < share < 0.55


def test_waypoint_counts_stay_in_the_asked_range():
    """Every task has between waypoints_min and waypoints_max waypoints, both reached."""
    settings = CampaignSettings(tasks=1, spec="table2", waypoints_min=3, waypoints_max=4)
    counts = {task_problem(settings, seed)[0].waypoints.count for seed in range(40)}
    assert counts == {3, 4}


@pytest.mark.parametrize("fields", [{"waypoints_min": 5, "waypoints_max": 3},
                                    {"waypoints_min": 1}, {"near_limits_fraction": 1.5},
                                    {"planner": "fastest"}, {"tasks": 0}, {"seed": -1}])
def test_bad_settings_are_refused(fields):
    """Settings out of range are refused when built, naming the field."""
    with pytest.raises(ConfigError, match=next(iter(fields))):
        CampaignSettings(**{"tasks": 3, **fields})
