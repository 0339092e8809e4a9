"""Torque rows only where torque can bind; Drake's terms reused per path point."""

from __future__ import annotations

import dataclasses

import numpy as np

from ctc.core.path import spline_path
from ctc.core.spec import ConstraintSpec
from ctc.core.waypoints import TABLE1
from ctc.topp.retiming import constraint_rows, time_optimal_grid
from ctc.topp.torque_rows import PathDynamicsCache, PathDynamicsSource


def slow_spec(table2: ConstraintSpec) -> ConstraintSpec:
    """table2 at a crawl with generous torque limits: torque cannot bind on most points."""
    return dataclasses.replace(table2, velocity_max_rad_s=np.full(6, 0.05),
                               acceleration_max_rad_s2=np.full(6, 0.05),
                               torque_max_Nm=np.array([400.0, 400.0, 400.0, 60.0, 60.0, 60.0]))


def rows_on_table1(spec: ConstraintSpec, model, rows_from: float,
                   cache: PathDynamicsCache | None = None):
    path = spline_path(TABLE1.positions_rad)
    s = np.linspace(0.0, 1.0, 121)
    return constraint_rows(s, path.evaluate(s, 0), path.evaluate(s, 1), path.evaluate(s, 2),
                           spec, model, torque_rows_from=rows_from, dynamics_cache=cache)


def test_skipped_torque_rows_leave_the_time_law_unchanged(table2, ur5e_model) -> None:
    """Dropping the rows the bound rules out gives the time law of all rows."""
    spec = slow_spec(table2)
    every = rows_on_table1(spec, ur5e_model, 0.0)
    some = rows_on_table1(spec, ur5e_model, 0.8)
    torque = slice(6, 12)
    active = np.any(some.alpha[:, torque] != 0.0, axis=1)
    assert 0 < int(np.sum(~active)) and np.all(np.any(every.alpha[:, torque] != 0.0, axis=1))
    # the skipped points' real torque is indeed below the threshold the bound promised
    law = time_optimal_grid(every)
    sdd = np.append(law.sdd, law.sdd[-1])
    tau = every.alpha[:, torque] * sdd[:, None] + every.beta[:, torque] * law.b[:, None] \
        + every.torque_gravity
    assert np.all(np.abs(tau[~active]) < spec.torque_max_Nm)
    other = time_optimal_grid(some)
    np.testing.assert_allclose(other.b, law.b, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(other.t, law.t, rtol=1e-12, atol=1e-15)


def test_dynamics_cache_reuses_points_and_keeps_values(table2, ur5e_model) -> None:
    """A second build of the same rows hits the cache and gives the same rows."""
    cache = PathDynamicsCache()
    first = rows_on_table1(table2, ur5e_model, 0.8, cache)
    misses = cache.misses
    second = rows_on_table1(table2, ur5e_model, 0.8, cache)
    direct = rows_on_table1(table2, ur5e_model, 0.8)
    assert misses > 0 and cache.misses == misses and cache.hits >= misses
    np.testing.assert_array_equal(second.alpha, first.alpha)
    np.testing.assert_allclose(first.alpha, direct.alpha, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(first.beta, direct.beta, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(first.torque_gravity, direct.torque_gravity)



def test_skipped_rows_never_change_the_law_on_random_paths(table2, ur5e_model) -> None:
    """On seeded random splines through the range, the time law with the rows the bound
    rules out dropped equals the law with every torque row (Newton-Euler coefficients)."""
    spec = slow_spec(table2)
    rng = np.random.default_rng(20261221)
    dropped = 0
    for _ in range(4):
        waypoints = rng.uniform(-2.0, 2.0, (4, 6))
        path = spline_path(waypoints)
        s = np.linspace(0.0, 1.0, 81)
        geometry = (path.evaluate(s, 0), path.evaluate(s, 1), path.evaluate(s, 2))
        every, some = (constraint_rows(s, *geometry, spec, ur5e_model, torque_rows_from=r,
                                       dynamics_source=PathDynamicsSource.NEWTON_EULER)
                       for r in (0.0, 0.8))
        dropped += int(np.sum(np.all(some.alpha[:, 6:] == 0.0, axis=1)))
        law, other = time_optimal_grid(every), time_optimal_grid(some)
        np.testing.assert_allclose(other.b, law.b, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(other.t, law.t, rtol=1e-12, atol=1e-15)
    assert dropped > 0
