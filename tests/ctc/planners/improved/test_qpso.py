"""Tests of quantum-behaved PSO (Sun et al. 2004) and the classical update (Eq. 13)."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.errors import ConfigError
from ctc.planners.improved.qpso import SwarmConfig, SwarmUpdate, minimize


def shifted_sphere(X: np.ndarray) -> np.ndarray:
    return np.sum((X - 0.3) ** 2, axis=1)


def rosenbrock(X: np.ndarray) -> np.ndarray:
    return np.sum(100 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2, axis=1)


@pytest.mark.parametrize("update", list(SwarmUpdate))
def test_swarm_finds_the_minimum_of_a_shifted_sphere(update):
    """Both update rules reach the sphere's minimum at 0.3 in 6 dimensions."""
    config = SwarmConfig(particles=30, iterations=200, seed=1, update=update,
                         stall_iterations=1000)
    result = minimize(shifted_sphere, -np.ones(6), np.ones(6), config)
    assert result.best_value < 1e-4
    np.testing.assert_allclose(result.best_x, 0.3, atol=1e-2)


def test_quantum_swarm_descends_rosenbrock():
    """QPSO takes Rosenbrock (4D, box average ~10^3) below 1 in 400 iterations."""
    config = SwarmConfig(particles=40, iterations=400, seed=2, stall_iterations=1000)
    result = minimize(rosenbrock, -2 * np.ones(4), 2 * np.ones(4), config)
    assert result.best_value < 1.0


def test_run_is_deterministic_for_a_seed():
    """The same seed gives the same best point and history; another seed differs."""
    config = SwarmConfig(particles=10, iterations=20, seed=5)
    a = minimize(rosenbrock, -np.ones(3), np.ones(3), config)
    b = minimize(rosenbrock, -np.ones(3), np.ones(3), config)
    c = minimize(rosenbrock, -np.ones(3), np.ones(3), SwarmConfig(particles=10, iterations=20,
                                                                  seed=6))
    np.testing.assert_array_equal(a.best_x, b.best_x)
    np.testing.assert_array_equal(a.history, b.history)
    assert not np.array_equal(a.history, c.history)


def test_history_never_increases_and_seed_is_kept():
    """The best value never gets worse, and is never worse than a seeded particle."""
    seed = np.full((1, 5), 0.3 + 1e-3)
    result = minimize(shifted_sphere, -np.ones(5), np.ones(5),
                      SwarmConfig(particles=8, iterations=15, seed=3), seeds=seed)
    assert np.all(np.diff(result.history) <= 0.0)
    assert result.best_value <= float(shifted_sphere(seed)[0])


def test_bad_config_rejected():
    """A swarm of one particle or zero iterations is refused."""
    with pytest.raises(ConfigError, match=r"SwarmConfig\.particles"):
        SwarmConfig(particles=1)
    with pytest.raises(ConfigError, match=r"SwarmConfig\.iterations"):
        SwarmConfig(iterations=0)
    with pytest.raises(ConfigError, match=r"SwarmConfig\.beta_end"):
        SwarmConfig(beta_start=0.5, beta_end=0.6)


def test_time_budget_stops_the_run_after_the_first_swarm():
    """A spent budget stops the run before its first iteration: only the first swarm
    (seeds included) is evaluated, and the best seed is still returned."""
    seed = np.full(3, 0.3)
    config = SwarmConfig(particles=8, iterations=50, seed=3, time_budget_s=1e-12)
    result = minimize(shifted_sphere, -np.ones(3), np.ones(3), config, seeds=seed[None])
    assert result.evaluations == 8 and result.iterations == 0
    np.testing.assert_allclose(result.best_x, seed)


def test_time_budget_must_be_positive():
    """A budget of zero seconds is refused with the field named."""
    with pytest.raises(ConfigError, match="time_budget_s"):
        SwarmConfig(time_budget_s=0.0)
