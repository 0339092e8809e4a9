"""The retiming's compiled kernels against their plain references on seeded random rows."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.path import spline_path
from ctc.core.waypoints import TABLE1
from ctc.topp import kernels
from ctc.topp.retiming import (
    PathRows,
    _first_positive_crossing,
    bound_lines,
    maximum_velocity_curve,
    path_rows,
)
from ctc.topp.retiming_reference import (
    backward_sweep_reference,
    binding_lines_reference,
    forward_sweep_reference,
    pairwise_speed_limit_reference,
)

SEEDS = (3, 17, 2024)


def random_rows(seed: int, points: int = 60, rows: int = 8) -> PathRows:
    """Rows with random signs, some alpha = 0, some same-sign bounds and derating terms."""
    rng = np.random.default_rng(seed)
    shape = (points, rows)
    alpha = rng.standard_normal(shape)
    alpha[rng.random(shape) < 0.1] = 0.0
    beta = rng.standard_normal(shape)
    lo = -rng.uniform(0.5, 3.0, shape)
    hi = rng.uniform(0.5, 3.0, shape)
    shifted = rng.random(shape) < 0.15
    lo[shifted], hi[shifted] = 0.1 * hi[shifted], 2.0 * hi[shifted]
    kappa = np.where(rng.random(shape) < 0.5, rng.uniform(0.0, 0.5, shape), 0.0)
    s = np.cumsum(np.concatenate([[0.0], rng.uniform(0.01, 0.05, points - 1)]))
    return PathRows(s, alpha, beta, lo, hi, kappa, np.full(points, 50.0),
                    tuple(f"r{j}" for j in range(rows)))


def sweep_inputs(rows: PathRows) -> tuple[tuple[np.ndarray, ...], np.ndarray, tuple]:
    """The lines, the maximum velocity curve and the backward sweep's arguments."""
    lines = bound_lines(rows)
    mvc = maximum_velocity_curve(rows, lines)
    inv2d = 1.0 / (2.0 * np.diff(rows.s))
    A = lines[1][:-1] + inv2d[:, None]
    finite = np.isfinite(lines[0][:-1])
    x_stop = _first_positive_crossing(np.where(finite, A, 1.0),
                                      np.where(finite, lines[2][:-1], 0.0),
                                      np.where(finite, lines[0][:-1], -1.0))
    binding = finite & (x_stop**2 < mvc[:-1, None])
    args = (A, np.ascontiguousarray(lines[2][:-1]), np.ascontiguousarray(lines[0][:-1]),
            binding, mvc, inv2d, float(mvc[-1]) * 0.5)
    return lines, mvc, args


@pytest.mark.parametrize("seed", SEEDS)
def test_first_positive_crossing_kernel_matches_vectorised(seed: int) -> None:
    """The scalar compiled crossing equals the vectorised one on random quadratics."""
    rng = np.random.default_rng(seed)
    A, B, C = (rng.standard_normal(500) for _ in range(3))
    A[::7], B[::11], C[::13] = 0.0, 0.0, 0.0
    expected = _first_positive_crossing(A, B, C)
    got = np.array([kernels.first_positive_crossing(a, b, c) for a, b, c in zip(A, B, C)])
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=0.0)


@pytest.mark.parametrize("seed", SEEDS)
def test_pairwise_speed_limit_matches_reference(seed: int) -> None:
    """The compiled maximum velocity curve of line pairs equals the numpy one."""
    lines = bound_lines(random_rows(seed))
    np.testing.assert_allclose(kernels.pairwise_speed_limit(*lines),
                               pairwise_speed_limit_reference(*lines), rtol=1e-9, atol=0.0)


@pytest.mark.parametrize("seed", SEEDS)
def test_sweeps_match_reference(seed: int) -> None:
    """The compiled backward and forward sweeps equal the Python loops on random rows."""
    rows = random_rows(seed)
    lines, _, args = sweep_inputs(rows)
    K = kernels.backward_sweep(*args)
    np.testing.assert_allclose(K, backward_sweep_reference(*args), rtol=1e-9, atol=1e-300)
    forward_args = (*lines[3:], *lines[:3], rows.alpha, rows.beta, rows.lo, rows.hi,
                    rows.kappa, np.diff(rows.s), K, 0.0)
    b, sdd = kernels.forward_sweep(*forward_args)
    b_ref, sdd_ref = forward_sweep_reference(*forward_args)
    np.testing.assert_allclose(b, b_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sdd, sdd_ref, rtol=1e-9, atol=1e-9)


def test_sweeps_match_reference_on_table1_rows(table2) -> None:
    """On Table 1's spline under table2 (kinematic rows) the kernels equal the references."""
    path = spline_path(TABLE1.positions_rad)
    rows = path_rows(path, np.linspace(0.0, 1.0, 201), table2, None)
    lines, mvc, args = sweep_inputs(rows)
    assert np.all(mvc[1:-1] > 0.0)
    K = kernels.backward_sweep(*args)
    np.testing.assert_allclose(K, backward_sweep_reference(*args), rtol=1e-9, atol=0.0)
    forward_args = (*lines[3:], *lines[:3], rows.alpha, rows.beta, rows.lo, rows.hi,
                    rows.kappa, np.diff(rows.s), K, 0.0)
    for got, ref in zip(kernels.forward_sweep(*forward_args),
                        forward_sweep_reference(*forward_args)):
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("seed", (2, 9, 31))
def test_kept_breaks_match_reference_loop(seed: int) -> None:
    """The compiled break thinning keeps exactly the breaks the plain loop keeps."""
    from ctc.topp.smoothing import _dedupe, dedupe_reference

    rng = np.random.default_rng(seed)
    breaks = np.cumsum(rng.choice([0.0, 1e-13, 1e-4, 3e-4, 0.01], size=400))
    for tol in (1e-12, 2e-4):
        np.testing.assert_array_equal(_dedupe(breaks, tol), dedupe_reference(breaks, tol))


@pytest.mark.parametrize("seed", SEEDS)
def test_binding_lower_lines_match_reference(seed: int) -> None:
    """The compiled backward-pass line filter equals the numpy one on random rows."""
    _, mvc, args = sweep_inputs(random_rows(seed))
    A, lr, lp = args[0], args[1], args[2]
    expected = binding_lines_reference(A, lr, lp, mvc)
    np.testing.assert_array_equal(kernels.binding_lower_lines(A, lr, lp, mvc), expected)
    assert expected.any() and not expected.all()
