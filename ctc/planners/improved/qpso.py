"""Quantum-behaved particle swarm optimisation (Sun, Feng and Xu, CEC 2004), and classical PSO.

QPSO moves each particle around a local attractor p = phi*pbest + (1 - phi)*gbest (phi
uniform per dimension) by x = p +- beta * |mbest - x| * ln(1/u), where mbest is the mean of
all personal bests and beta, the contraction-expansion coefficient, falls linearly over the
run. The update printed as Eq. 13 of the paper is the classical PSO velocity update
(m = phi*m + c1 r1 (pbest - x) + c2 r2 (gbest - x), x = x + m); it is kept as an option.

The objective is evaluated for the whole swarm at once (``f(X) -> (P,)`` for X (P, D)), the
random stream is seeded, so a run is deterministic, and the best value of every iteration is
kept as the convergence history.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

import numpy as np

from ctc.core.validate import Rule, check_fields, check_type, require


class SwarmUpdate(Enum):
    """Which particle update rule the swarm uses."""

    QUANTUM = "quantum"      # Sun et al. 2004 (mean-best position, contraction-expansion)
    CLASSICAL = "classical"  # Eq. 13 of the paper (inertia and two attraction terms)


@dataclass(frozen=True)
class SwarmConfig:
    """Swarm size, iterations, seed and update rule; validated when built.

    ``time_budget_s`` (None: no budget) bounds the wall time of one run: no new iteration
    starts once it is spent (the seeds and the first swarm are always evaluated), so a run
    under a budget returns its best point so far; without a budget a run is deterministic.
    """

    particles: int = 20
    iterations: int = 40
    seed: int = 0
    update: SwarmUpdate = SwarmUpdate.QUANTUM
    beta_start: float = 1.0
    beta_end: float = 0.5
    inertia: float = 0.7
    c1: float = 1.5
    c2: float = 1.5
    stall_iterations: int = 10
    stall_tolerance: float = 1e-7
    time_budget_s: float | None = None

    def __post_init__(self) -> None:
        check_fields(self, Rule.INTEGER_AT_LEAST, "particles", minimum=2)
        check_fields(self, Rule.INTEGER_AT_LEAST, "iterations", minimum=1)
        check_type(self, "update", SwarmUpdate)
        check_fields(self, Rule.POSITIVE, "beta_end")
        require(self.beta_end <= self.beta_start, self, "beta_end", "<= beta_start")
        budget = self.time_budget_s
        require(budget is None or (isinstance(budget, int | float) and math.isfinite(budget)
                                   and budget > 0.0),
                self, "time_budget_s", "None or a finite number of seconds > 0")


@dataclass(frozen=True)
class SwarmResult:
    """Best point (D,), its value, the best value per iteration and the evaluations used."""

    best_x: np.ndarray
    best_value: float
    history: np.ndarray
    evaluations: int
    iterations: int

    def __repr__(self) -> str:
        return (f"SwarmResult(best_value={self.best_value:.6g}, iterations={self.iterations}, "
                f"evaluations={self.evaluations})")


def minimize(objective: Callable[[np.ndarray], np.ndarray], lower: np.ndarray,
             upper: np.ndarray, config: SwarmConfig, seeds: np.ndarray | None = None,
             ) -> SwarmResult:
    """Minimise ``objective`` over the box [lower, upper] (D,).

    ``seeds`` (S, D) are placed as the first particles (e.g. a heuristic solution), so the
    result is never worse than the best seed. Under ``config.time_budget_s`` the run stops
    before the first iteration that would start after the budget is spent.
    """
    started = time.perf_counter()
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    rng = np.random.default_rng(config.seed)
    D = lower.size
    x = lower + (upper - lower) * rng.random((config.particles, D))
    if seeds is not None:
        # The seeds themselves, then half the swarm scattered around them (10% of the box),
        # the rest uniform over the box for exploration.
        s = np.atleast_2d(np.asarray(seeds, dtype=float))[: config.particles]
        x[: s.shape[0]] = np.clip(s, lower, upper)
        around = np.arange(s.shape[0], config.particles // 2 + s.shape[0] // 2)
        if around.size:
            base = s[(around - s.shape[0]) % s.shape[0]]
            spread = 0.1 * (upper - lower) * rng.standard_normal((around.size, D))
            x[around] = np.clip(base + spread, lower, upper)
    values = np.asarray(objective(x), dtype=float)
    evaluations = config.particles
    pbest, pbest_value = x.copy(), values.copy()
    g = int(np.argmin(pbest_value))
    history = [float(pbest_value[g])]
    momentum = np.zeros_like(x)
    stall = 0
    iteration = 0
    for iteration in range(1, config.iterations + 1):
        if _budget_spent(config, started):
            iteration -= 1
            break
        gbest = pbest[g]
        if config.update is SwarmUpdate.QUANTUM:
            beta = config.beta_start - (config.beta_start - config.beta_end) * (
                (iteration - 1) / max(config.iterations - 1, 1))
            phi = rng.random(x.shape)
            attractor = phi * pbest + (1.0 - phi) * gbest
            mbest = np.add.reduce(pbest, axis=0) / pbest.shape[0]  # the mean, as numpy's
            u = 1.0 - rng.random(x.shape)  # in (0, 1]
            sign = np.where(rng.random(x.shape) < 0.5, -1.0, 1.0)
            x = attractor + sign * beta * np.abs(mbest - x) * np.log(1.0 / u)
        else:
            r1, r2 = rng.random(x.shape), rng.random(x.shape)
            momentum = (config.inertia * momentum + config.c1 * r1 * (pbest - x)
                        + config.c2 * r2 * (gbest - x))
            x = x + momentum
        x = np.minimum(np.maximum(x, lower), upper)  # np.clip without its wrapper
        values = np.asarray(objective(x), dtype=float)
        evaluations += config.particles
        improved = values < pbest_value
        pbest[improved] = x[improved]
        pbest_value[improved] = values[improved]
        previous = history[-1]
        g = int(np.argmin(pbest_value))
        history.append(float(pbest_value[g]))
        if previous - history[-1] <= config.stall_tolerance * max(abs(previous), 1e-300):
            stall += 1
            # stop early only in the second half of the budget, once the swarm has contracted
            if stall >= config.stall_iterations and iteration >= config.iterations // 2:
                break
        else:
            stall = 0
    return SwarmResult(pbest[g].copy(), float(pbest_value[g]), np.array(history), evaluations,
                       iteration)


def _budget_spent(config: SwarmConfig, started_s: float) -> bool:
    """Whether the run's wall-time budget (if any) is spent since ``started_s``."""
    budget = config.time_budget_s
    return budget is not None and time.perf_counter() - started_s >= budget
