"""The boundary motion on a stated path: the chain rule inverted, and a plan's own moving
state replanned along its own path."""

from __future__ import annotations

from typing import cast

import numpy as np
import pytest

from ctc.core.path import JointPath
from ctc.core.problem import PlanningProblem
from ctc.core.spec import builtin_spec
from ctc.core.waypoints import TABLE1, Waypoints
from ctc.errors import PlanningError
from ctc.planners.improved.boundary import boundary_on_stated_path


def _random_path(rng: np.random.Generator) -> JointPath:
    """Two quintic segments in 6 joints with a regular tangent at both ends."""
    breaks = np.array([0.0, 0.7, 1.5])
    coefficients = rng.normal(scale=0.2, size=(2, 6, 6))
    coefficients[:, 1, :] += 1.0  # keep q' away from zero
    return JointPath(breaks, coefficients, breaks)


def _motion(path: JointPath, s: float, sdot: float, sddot: float
            ) -> tuple[np.ndarray, np.ndarray]:
    """qd = q' sdot and qdd = q'' sdot^2 + q' sddot at s: the chain rule, forward."""
    d1, d2 = (path.evaluate(np.array([s]), k)[0] for k in (1, 2))
    return d1 * sdot, d2 * sdot**2 + d1 * sddot


def test_stated_boundary_inverts_the_chain_rule_on_seeded_paths():
    """From (qd, qdd) made by the chain rule with known sdot, sddot at both ends (seeded
    paths and motions), the path speed and acceleration come back to 1e-9 (the boundary
    states only: a random path's waypoints need not lie in any spec's range)."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        path = _random_path(rng)
        (v0, a0), (v1, a1) = rng.uniform(0.2, 3.0, 2), rng.uniform(-5.0, 5.0, 2)
        qd0, qdd0 = _motion(path, path.breaks[0], v0, v1)
        qd1, qdd1 = _motion(path, path.s_end, a0, a1)
        got = boundary_on_stated_path(path, cast(PlanningProblem, _Stated(qd0, qdd0, qd1, qdd1)))
        assert got["start_speed"] == pytest.approx(v0, rel=1e-9)
        assert got["start_acceleration"] == pytest.approx(v1, rel=1e-9, abs=1e-9)
        assert got["end_speed"] == pytest.approx(a0, rel=1e-9)
        assert got["end_acceleration"] == pytest.approx(a1, rel=1e-9, abs=1e-9)


def test_an_acceleration_off_the_path_is_refused_with_its_residual():
    """A start acceleration with a component no motion along the path has is refused,
    naming the end and how far off it is."""
    path = _random_path(np.random.default_rng(4))
    qd, qdd = _motion(path, 0.0, 1.0, 0.5)
    normal = np.cross(path.evaluate(np.array([0.0]), 1)[0][:3], [0.0, 0.0, 1.0])
    off = qdd + np.r_[normal, 0.0, 0.0, 0.0] * 0.1
    with pytest.raises(PlanningError, match="start acceleration is not a motion along") as e:
        boundary_on_stated_path(path, cast(PlanningProblem, _Stated(qd, off, np.zeros(6),
                                                                 np.zeros(6))))
    assert cast(float, e.value.details["residual_rad_s2"]) > 1e-3


def test_a_plans_own_moving_state_is_replanned_along_its_own_path_in_its_own_time():
    """Table 1's plan, cut at t = 0.3 s and replanned from its own (q, qd, qdd) along its
    own remaining path, takes the time the plan has left (the curvature term of the
    boundary acceleration counted once: before, this start was refused)."""
    from ctc.planners.improved.planner import ImprovedCtcPlanner

    spec = builtin_spec("table2")
    planner = ImprovedCtcPlanner()
    plan = planner.plan(PlanningProblem(TABLE1, spec)).trajectory
    sigma = 0.3
    qd, qdd = (plan.evaluate(np.array([sigma]), k)[0] for k in (1, 2))
    i = int(np.searchsorted(plan.breaks_s, sigma, side="right") - 1)
    # the remaining path in the plan's own time: its segments from sigma on
    coefficients = np.array(plan.coefficients[i:], dtype=float)
    shift = sigma - plan.breaks_s[i]
    coefficients[0] = _shifted(coefficients[0], shift)  # re-expanded about sigma
    cut = np.concatenate([[sigma], plan.breaks_s[i + 1:]])
    # the rest end is singular in time (q' = 0): stop one segment short of it
    path = JointPath(cut[:-1], coefficients[:-1], cut[:-1])
    end_v, end_a = (plan.evaluate(np.array([cut[-2]]), k)[0] for k in (1, 2))
    problem = PlanningProblem(Waypoints(path.evaluate(path.breaks)), spec,
                              start_velocity_rad_s=qd, start_acceleration_rad_s2=qdd,
                              end_velocity_rad_s=end_v, end_acceleration_rad_s2=end_a,
                              path=path)
    replanned = planner.plan(problem).trajectory
    assert np.allclose(replanned.evaluate(np.array([0.0]), 2)[0], qdd, atol=1e-6)
    assert replanned.duration_s == pytest.approx(cut[-2] - sigma, rel=2e-3)


class _Stated:
    """The boundary states of a problem, without the problem's range checks."""

    def __init__(self, qd0: np.ndarray, qdd0: np.ndarray, qd1: np.ndarray,
                 qdd1: np.ndarray) -> None:
        self.start_velocity_rad_s, self.start_acceleration_rad_s2 = qd0, qdd0
        self.end_velocity_rad_s, self.end_acceleration_rad_s2 = qd1, qdd1


def _shifted(c: np.ndarray, shift: float) -> np.ndarray:
    """Coefficients (K+1, n) of p(x + shift) for p with coefficients c (Taylor shift)."""
    from math import comb

    K = c.shape[0] - 1
    out = np.zeros_like(c)
    for j in range(K + 1):
        for k in range(j, K + 1):
            out[j] += comb(k, j) * c[k] * shift ** (k - j)
    return out
