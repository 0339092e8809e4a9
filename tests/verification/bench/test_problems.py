"""The benchmark's problem sets: fixed by their seeds, inside the ranges, every shipped spec."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ctc.core.spec import load_spec
from ctc.core.waypoints import TABLE1, Waypoints
from verification.bench.problems import (
    collinear_deviation_rad,
    random_task,
    random_tasks,
    random_walk_waypoints,
    random_waypoints,
    single_move,
    table1_problems,
)


def test_problem_sets_are_fixed_by_their_seeds():
    """The same seed gives the same waypoints and limits; another seed differs."""
    a, b, c = random_task(8000), random_task(8000), random_task(8001)
    np.testing.assert_array_equal(a.problem.waypoints.positions_rad,
                                  b.problem.waypoints.positions_rad)
    np.testing.assert_array_equal(a.spec.acceleration_max_rad_s2,
                                  b.spec.acceleration_max_rad_s2)
    assert a.problem.waypoints.positions_rad.shape != c.problem.waypoints.positions_rad.shape \
        or not np.array_equal(a.problem.waypoints.positions_rad,
                              c.problem.waypoints.positions_rad)
    np.testing.assert_array_equal(single_move(8100).problem.waypoints.positions_rad,
                                  single_move(8100).problem.waypoints.positions_rad)


def test_random_walk_extends_and_stays_inside_the_ranges():
    """A longer walk starts with the shorter one and stays inside the inner 70% of the ranges."""
    spec = load_spec("table2")
    short, long = random_walk_waypoints(8, spec), random_walk_waypoints(64, spec)
    np.testing.assert_array_equal(long.positions_rad[:8], short.positions_rad)
    span = spec.position_max_rad - spec.position_min_rad
    assert np.all(long.positions_rad >= spec.position_min_rad + 0.15 * span - 1e-12)
    assert np.all(long.positions_rad <= spec.position_max_rad - 0.15 * span + 1e-12)


def test_table1_problems_cover_every_shipped_spec():
    """Table 1 under table2, table2-derated, payload5, plus kinematic-only and jerk 200."""
    names = [p.name for p in table1_problems()]
    assert names == ["table1/table2", "table1/table2-derated", "table1/payload5",
                     "table1/table2-kinematic", "table1/table2-jerk200"]


def test_collinear_deviation():
    """Table 1's interior waypoints lie within 1e-4 rad of the straight line (4-decimal
    table); out-of-order points on the line are infinitely far; a kinked set is not."""
    assert collinear_deviation_rad(TABLE1) < 1e-4
    q = np.array([[0.0, 0.0], [2.0, 2.0], [1.0, 1.0], [3.0, 3.0]])
    assert collinear_deviation_rad(Waypoints(q)) == math.inf
    kinked = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    assert collinear_deviation_rad(Waypoints(kinked)) == pytest.approx(0.5)


def test_random_waypoints_are_fixed_by_their_seed_and_inside_the_ranges():
    """The same seed gives the same waypoints; every waypoint lies inside the range."""
    spec = load_spec("table2")
    a = random_waypoints(5, spec, 6, near_limits=True)
    b = random_waypoints(5, spec, 6, near_limits=True)
    np.testing.assert_array_equal(a.positions_rad, b.positions_rad)
    assert not np.array_equal(a.positions_rad,
                              random_waypoints(6, spec, 6, near_limits=True).positions_rad)
    for near in (False, True):
        q = random_waypoints(7, spec, 8, near_limits=near).positions_rad
        assert np.all(q > spec.position_min_rad) and np.all(q < spec.position_max_rad)


def test_near_limit_waypoints_have_two_or_three_joints_near_an_end():
    """In a near-limit set every waypoint has 2 or 3 joints within 1-8% of a range end,
    the others in the inner 80%; a plain set has none within 10%."""
    spec = load_spec("table2")
    lo, span = spec.position_min_rad, spec.position_max_rad - spec.position_min_rad
    for seed in range(20):
        frac = (random_waypoints(seed, spec, 5, near_limits=True).positions_rad - lo) / span
        gap = np.minimum(frac, 1.0 - frac)
        near = (gap >= 0.01 - 1e-12) & (gap <= 0.08 + 1e-12)
        assert np.all(np.isin(near.sum(axis=1), (2, 3))), seed
        assert np.all(gap[~near] >= 0.1 - 1e-12), seed
        plain = (random_waypoints(seed, spec, 5).positions_rad - lo) / span
        assert np.all(np.minimum(plain, 1.0 - plain) >= 0.1 - 1e-12)


def test_random_tasks_alternate_plain_and_near_limit():
    """Half the random tasks (odd offsets) are near-limit ones, named so."""
    names = [t.name for t in random_tasks(4)]
    assert names == ["random/8000", "near/8001", "random/8002", "near/8003"]
