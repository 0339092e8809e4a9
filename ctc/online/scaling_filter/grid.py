"""The grid in reference time the controllable set is computed on, and the reference there.

The grid is ``lookahead_spacing_s`` apart, up to ``lookahead_refine`` times denser where the
reference is slow or its acceleration swings, with both sides of every acceleration jump.
In its own time the reference's tangent vanishes where it rests (its ends, a full stop), and
there the rows say little about the points next to it; a finer grid near those points keeps
the controllable set honest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ctc.online.scaling_filter.reference import PiecewiseEvaluator

SLOW_FRACTION = 0.05  # the reference is "slow" below this fraction of its top speed
PROBES_PER_INTERVAL = 16  # dense samples per nominal grid interval that place the grid
SWING_PER_INTERVAL = 10.0  # aim at 1/this of the largest acceleration change per interval


@dataclass(frozen=True, eq=False)
class SlowStretch:
    """A stretch [start_s, end_s] of reference time where the reference is slow, sampled
    densely: |q_ref''| (K, n) [rad/s^2] and ||q_ref'|| (K,) [rad/s] there."""

    start_s: float
    end_s: float
    abs_acceleration: np.ndarray
    speed: np.ndarray


@dataclass(frozen=True, eq=False)
class LookaheadGrid:
    """Grid points ``s`` (G,) [s of reference time] (``points``: the same as a list, for
    bisection), the reference's q, q', q'' there (each (G, n)), and its slow stretches."""

    s: np.ndarray
    points: list[float]
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    slow_stretches: tuple[SlowStretch, ...]


def lookahead_grid(evaluator: PiecewiseEvaluator, spacing_s: float,
                   refine: float) -> LookaheadGrid:
    """The grid along the whole reference, ``spacing_s`` apart and up to ``refine`` times
    denser where it is slow or its acceleration swings."""
    start, end = evaluator.start_s, evaluator.end_s
    count = max(math.ceil((end - start) / spacing_s), 2)
    probe = np.linspace(start, end, PROBES_PER_INTERVAL * count + 1)
    _, v, a = evaluator.many(probe)
    speed = np.linalg.norm(v, axis=1)
    top = float(speed.max())
    if top <= 0.0:
        grid = np.linspace(start, end, count + 1)
    else:
        grid = _refined_grid(probe, speed, a, top, spacing_s, refine)
        grid = np.union1d(grid, _jump_points(evaluator))
    # contiguous rows: the compiled clip reads them (ctc.online.scaling_filter.clip_kernels)
    q, v_grid, a_grid = (np.ascontiguousarray(x) for x in evaluator.many(grid))
    return LookaheadGrid(grid, grid.tolist(), q, v_grid, a_grid,
                         _slow_stretches(evaluator, probe, speed))


def _refined_grid(probe: np.ndarray, speed: np.ndarray, a: np.ndarray, top: float,
                  spacing_s: float, refine: float) -> np.ndarray:
    """Points placed with density 1 + extra on the ``probe`` (P,) sampling, extra up to
    ``refine`` - 1 where the speed (P,) is below ``SLOW_FRACTION`` of ``top`` or the
    acceleration a (P, n) swings."""
    with np.errstate(divide="ignore"):
        slow = SLOW_FRACTION * top / speed
    # where the acceleration swings (a braking phase starts) the rows change within a few ms
    swing = np.max(np.abs(np.diff(a, axis=0)), axis=1) / max(float(np.abs(a).max()), 1e-12)
    swing = np.concatenate([swing, swing[-1:]]) * PROBES_PER_INTERVAL * SWING_PER_INTERVAL
    extra = np.minimum(np.maximum(slow, swing), refine - 1.0)
    density = 1.0 + extra
    mass = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1])
                                            * np.diff(probe))]) / spacing_s
    total = max(math.ceil(mass[-1]), 2)
    grid = np.interp(np.linspace(0.0, mass[-1], total + 1), mass, probe)
    grid[0], grid[-1] = probe[0], probe[-1]
    return grid


def _jump_points(evaluator: PiecewiseEvaluator) -> np.ndarray:
    """Both sides of every break where the reference's acceleration jumps.

    Planners whose output is only C1 (the traditional CTC's cubics, a TOPP's piecewise
    constant path acceleration) switch the rows there; a point just before and just after
    each jump lets the controllable set carry the new rows back to the old side.
    """
    breaks = evaluator.breaks[1:-1]
    if breaks.size == 0:
        return breaks
    eps = 1e-9 * max(evaluator.end_s - evaluator.start_s, 1.0)
    _, _, a_left = evaluator.many(breaks - eps)
    _, _, a_right = evaluator.many(breaks + eps)
    scale = max(float(np.max(np.abs(a_right))), 1e-12)
    jumps = breaks[np.max(np.abs(a_right - a_left), axis=1) > 1e-6 * scale]
    return np.concatenate([jumps - eps, jumps + eps])


def _slow_stretches(evaluator: PiecewiseEvaluator, probe: np.ndarray,
                    speed: np.ndarray) -> tuple[SlowStretch, ...]:
    """Each run of ``probe`` samples below ``SLOW_FRACTION`` of the top ``speed``, widened by
    one sample each side and sampled about four times as densely."""
    slow = speed < SLOW_FRACTION * max(float(speed.max()), 1e-300)
    if not np.any(slow):
        return ()
    edges = np.flatnonzero(np.diff(np.concatenate([[0], slow.astype(int), [0]])))
    stretches = []
    for lo_i, hi_i in zip(edges[::2], edges[1::2]):
        start_s = probe[max(lo_i - 1, 0)]
        end_s = probe[min(hi_i, probe.size - 1)]
        t = np.linspace(start_s, end_s, 4 * (hi_i - lo_i) + 8)
        _, v, a = evaluator.many(t)
        stretches.append(SlowStretch(start_s, end_s, np.abs(a), np.linalg.norm(v, axis=1)))
    return tuple(stretches)
