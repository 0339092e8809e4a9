"""The plan's memo of per-path results: found by content, equal to a fresh computation."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.path import JointPath, path_range_excess, spline_path
from ctc.planners.improved.config import ImprovedCtcConfig
from ctc.planners.improved.grid_retiming import GridRetimer
from ctc.planners.improved.path_memo import PathMemo
from ctc.planners.improved.path_range import memo_range_excess

REST = {"start_speed": 0.0, "start_acceleration": 0.0, "end_speed": 0.0,
        "end_acceleration": 0.0}


def _random_path(seed: int) -> JointPath:
    rng = np.random.default_rng(seed)
    return spline_path(np.cumsum(rng.uniform(-0.4, 0.4, (5, 6)), axis=0))


def _copy(path: JointPath) -> JointPath:
    return JointPath(path.breaks.copy(), path.coefficients.copy(), path.waypoint_s.copy())


def test_an_equal_path_is_found_a_changed_one_is_not() -> None:
    """A rebuilt path with the same bytes hits; one changed by 1 ulp misses."""
    memo = PathMemo()
    path = _random_path(3)
    calls = []
    memo.get("x", path, None, lambda: calls.append(1) or 1.0)
    memo.get("x", _copy(path), None, lambda: calls.append(1) or 1.0)
    nudged = path.coefficients.copy()
    nudged[1, 2, 3] = np.nextafter(nudged[1, 2, 3], np.inf)
    memo.get("x", JointPath(path.breaks, nudged, path.waypoint_s), None,
             lambda: calls.append(1) or 1.0)
    assert len(calls) == 2 and memo.hits == 1 and memo.misses == 2


def test_memo_is_bounded() -> None:
    """Past its size the memo starts afresh rather than growing without bound."""
    memo = PathMemo(max_entries=2)
    for seed in range(5):
        memo.get("x", _random_path(seed), None, lambda: 0.0)
    assert len(memo._store) <= 2


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_memoised_prepare_equals_a_fresh_one(table2, ur5e_model, seed: int) -> None:
    """Rows and boundary speeds from a memo hit equal those of a retimer that never saw it."""
    path = _random_path(seed)
    config = ImprovedCtcConfig()
    kept = GridRetimer(config, "improved")
    kept.prepare(path, REST, table2, None, 1e-9, 40)
    hit = kept.prepare(_copy(path), REST, table2, ur5e_model, 1e-9, 40)
    fresh = GridRetimer(config, "improved").prepare(path, REST, table2, ur5e_model, 1e-9, 40)
    assert kept.memo.hits >= 1
    for name in ("s", "alpha", "beta", "lo", "hi", "kappa", "b_max"):
        np.testing.assert_array_equal(getattr(hit.rows, name), getattr(fresh.rows, name))
    assert (hit.b_start, hit.b_end) == (fresh.b_start, fresh.b_end)
    assert kept.solve(hit).duration_s == kept.solve(fresh).duration_s
    assert not hit.rows.s.flags.writeable


def test_memoised_range_excess_equals_the_plain_one(table2) -> None:
    """The range excess through the memo equals the one computed without it."""
    memo = PathMemo()
    for seed in range(4):
        path = _random_path(seed)
        plain = path_range_excess(path, table2)
        assert memo_range_excess(path, table2, memo) == plain
        assert memo_range_excess(_copy(path), table2, memo) == plain
    assert memo.hits == 4


def test_a_reference_rebuilt_from_the_same_numbers_is_the_same_path() -> None:
    """The same task, durations and velocities give the memo's path (equal to a fresh
    build) with a boundary of the caller's own; a velocity 1 ulp off builds another."""
    from ctc.planners.improved.reference import ReferenceTask, reference_path
    from ctc.planners.improved.search import memo_reference_path

    rng = np.random.default_rng(5)
    zero = np.zeros(6)
    task = ReferenceTask(np.cumsum(rng.uniform(-0.4, 0.4, (4, 6)), axis=0), zero, zero,
                         zero, zero)
    durations, velocities = rng.uniform(0.3, 1.0, 3), rng.normal(0.0, 0.5, (2, 6))
    memo = PathMemo()
    first, boundary = memo_reference_path(task, durations, velocities, memo)
    boundary["start_speed"] = 99.0
    again, boundary_again = memo_reference_path(task, durations.copy(), velocities.copy(),
                                                memo)
    fresh, fresh_boundary = reference_path(task, durations, velocities)
    assert again is first and boundary_again == fresh_boundary
    assert np.array_equal(first.coefficients, fresh.coefficients)
    nudged = velocities.copy()
    nudged[1, 4] = np.nextafter(nudged[1, 4], np.inf)
    other, _ = memo_reference_path(task, durations, nudged, memo)
    assert other is not first and memo.hits == 1 and memo.misses == 2
