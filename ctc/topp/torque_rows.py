"""Torque rows of the retiming: only where torque can bind, Drake's terms computed once.

**Where rows are needed.** At a path point with tangent q' (per unit of the path
coordinate), any motion that keeps the velocity limits has sdot <= min_j v_j / |q'_j|, so
W = sum_j |qd_j| <= ||q'||_1 sdot, and any motion that keeps the acceleration limits has
|qdd_j| <= a_j. The arm's configuration-independent bounds (:mod:`ur5e.bounds`) then bound
the dynamic torque |tau - g| <= D and |g| <= G there. A point whose D stays below
``rows_from`` of the headroom tau_max - G on every joint can neither bind a torque limit nor
come near it, so it gets no torque rows (inactive rows: alpha = beta = 0, bounds +-inf, which
every pass ignores) and Drake is not asked about it. The planners' final checks still
evaluate the torque of the finished trajectory through Drake.

**Where the coefficients come from** (:class:`PathDynamicsSource`). By default the
compiled Newton-Euler recursion of :mod:`ctc.topp.newton_euler_kernels` over the measured
parameters (the same torques as Drake's to rounding, tested to 1e-9); DRAKE asks Drake's
MultibodyPlant point by point, so the two can be compared. Every final check of a finished
trajectory stays on Drake either way.

**Reuse.** :class:`PathDynamicsCache` keeps Drake's M(q), bias C(q, q') q' and gravity per
path point (q, q') it has seen, so retiming the same stretch of a path again (repair rounds,
jerk windows, a replan along the unchanged part of a path) does not call Drake again.
"""

from __future__ import annotations

from enum import Enum
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the planners' config imports this module: no Drake at import time
    from ur5e.bounds import TorqueBounds
    from ur5e.model import UR5eModel

CACHE_POINTS = 50_000  # entries kept before the cache starts afresh (bounded memory)


class PathDynamicsSource(Enum):
    """Where the retiming's torque coefficients m, c, g come from."""

    NEWTON_EULER = "newton_euler"  # compiled recursion, no cache needed
    DRAKE = "drake"  # Drake's MultibodyPlant per point, through the PathDynamicsCache


class PathDynamicsCache:
    """Drake's M, bias and gravity terms per path point (q, q'), for one arm model."""

    def __init__(self, max_points: int = CACHE_POINTS) -> None:
        self._store: dict[tuple[int, object], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._max_points = max_points
        self.hits = 0
        self.misses = 0

    def terms(self, model: UR5eModel, q: np.ndarray, dq: np.ndarray,
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M (K, n, n), bias (K, n), gravity torque (K, n) at the K points (q, q')."""
        K, n = q.shape
        point = np.ascontiguousarray(np.hstack([q, dq]), dtype=np.float64)
        tag = id(model)
        raws = point.view(np.dtype((np.void, 16 * n))).ravel().tolist()  # one bytes per row
        keys: list[tuple[int, object]] = [(tag, raw) for raw in raws]
        store = self._store
        missing = [k for k, key in enumerate(keys) if key not in store]
        self.misses += len(missing)
        self.hits += K - len(missing)
        if missing:
            if len(store) + len(missing) > self._max_points:
                store.clear()
            M, bias, g = model.path_dynamics_terms_batch(q[missing], dq[missing])
            for i, k in enumerate(missing):
                store[keys[k]] = (M[i], bias[i], g[i])
            if len(missing) == K:  # nothing was known: Drake's batch is the answer
                return M.copy(), bias.copy(), g.copy()
        found = [store[key] for key in keys]
        return (np.array([x[0] for x in found]), np.array([x[1] for x in found]),
                np.array([x[2] for x in found]))


def torque_rows_needed(dq: np.ndarray, velocity_max: np.ndarray, acceleration_max: np.ndarray,
                       torque_max: np.ndarray, bounds: TorqueBounds, rows_from: float,
                       ) -> np.ndarray:
    """(K,) mask of path points whose torque can reach ``rows_from`` of its headroom.

    ``dq`` (K, n) are the path tangents there; the limits (n,) are the ones planned for.
    """
    abs_dq = np.abs(dq)
    with np.errstate(divide="ignore"):
        sdot = np.min(np.where(abs_dq > 0.0, velocity_max / abs_dq, np.inf), axis=1)
    W = np.sum(abs_dq, axis=1) * np.where(np.isfinite(sdot), sdot, 0.0)
    dynamic = bounds.dynamic_abs_Nm(W, acceleration_max)
    headroom = torque_max - bounds.gravity_abs_Nm
    safe = np.all(headroom > 0.0) and rows_from <= 1.0
    if not safe:
        return np.ones(dq.shape[0], dtype=bool)
    return np.any(dynamic >= rows_from * headroom[None, :], axis=1)


def torque_coefficients(model: UR5eModel, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                        needed: np.ndarray, cache: PathDynamicsCache | None,
                        source: PathDynamicsSource = PathDynamicsSource.DRAKE,
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """m = M q', c = M q'' + C(q, q') q' and g (each (K, n)) at the ``needed`` points,
    zero elsewhere; from ``source`` (Drake through ``cache`` when given)."""
    K, n = q.shape
    m, c, g = np.zeros((K, n)), np.zeros((K, n)), np.zeros((K, n))
    idx = np.flatnonzero(needed)
    if idx.size == 0:
        return m, c, g
    if source is PathDynamicsSource.NEWTON_EULER:
        from ctc.topp.newton_euler_kernels import newton_euler_path_coefficients

        handles = model.handles
        m[idx], c[idx], g[idx] = newton_euler_path_coefficients(
            q[idx], dq[idx], ddq[idx], handles.payload_kg, handles.payload_p_TP_m)
        return m, c, g
    if cache is None:
        m[idx], c[idx], g[idx] = model.path_torque_coefficients_batch(q[idx], dq[idx],
                                                                      ddq[idx])
        return m, c, g
    M, bias, gravity = cache.terms(model, q[idx], dq[idx])
    m[idx] = np.matmul(M, dq[idx][:, :, None])[:, :, 0]
    c[idx] = np.matmul(M, ddq[idx][:, :, None])[:, :, 0] + bias
    g[idx] = gravity
    return m, c, g
