"""The compiled piecewise polynomial evaluation against its numpy reference."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core import polynomial


@pytest.mark.parametrize("seed", (0, 5, 77))
@pytest.mark.parametrize("degree", (0, 3, 5))
def test_evaluate_matches_reference(seed: int, degree: int) -> None:
    """Every derivative order (past the degree too) equals the numpy Horner to 1e-9."""
    rng = np.random.default_rng(seed)
    breaks = np.cumsum(np.concatenate([[-0.3], rng.uniform(0.05, 1.0, 9)]))
    c = rng.standard_normal((9, degree + 1, 4))
    x = np.concatenate([rng.uniform(breaks[0], breaks[-1], 300), breaks])
    for order in range(degree + 2):
        np.testing.assert_allclose(polynomial.evaluate(breaks, c, x, order),
                                   polynomial.evaluate_reference(breaks, c, x, order),
                                   rtol=1e-9, atol=1e-12)


def test_speed_matches_norm_of_derivative() -> None:
    """The compiled speed is the norm of the reference first derivative."""
    rng = np.random.default_rng(3)
    breaks = np.linspace(0.0, 2.0, 6)
    c = rng.standard_normal((5, 6, 6))
    x = rng.uniform(0.0, 2.0, 200)
    expected = np.linalg.norm(polynomial.evaluate_reference(breaks, c, x, 1), axis=1)
    np.testing.assert_allclose(polynomial.speed(breaks, c, x), expected, rtol=1e-9, atol=0.0)


def test_arc_length_pieces_match_numpy_reference() -> None:
    """The compiled Gauss arc-length pieces equal the numpy quadrature."""
    from ctc.core.path import ArcLength, JointPath

    rng = np.random.default_rng(12)
    breaks = np.cumsum(np.concatenate([[0.0], rng.uniform(0.2, 1.0, 5)]))
    path = JointPath(breaks, rng.standard_normal((5, 6, 6)), breaks)
    arc = ArcLength(path)
    a = rng.uniform(0.0, breaks[-1], 100)
    b = np.minimum(a + rng.uniform(0.0, 0.5, 100), breaks[-1])
    np.testing.assert_allclose(arc._integrate(a, b), arc.integrate_reference(a, b),
                               rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("seed", (1, 8, 40))
def test_arc_inverse_and_geometry_match_numpy_reference(seed: int) -> None:
    """Compiled s(sigma) and arc-length geometry equal their numpy references to 1e-9."""
    from ctc.core.path import ArcLength, JointPath

    rng = np.random.default_rng(seed)
    breaks = np.cumsum(np.concatenate([[0.0], rng.uniform(0.2, 1.0, 4)]))
    path = JointPath(breaks, rng.standard_normal((4, 6, 6)), breaks)
    arc = ArcLength(path)
    sigma = np.concatenate([[0.0, arc.total], rng.uniform(0.0, arc.total, 200)])
    np.testing.assert_allclose(arc.s_at(sigma), arc.s_at_reference(sigma), rtol=1e-9,
                               atol=1e-12)
    for compiled, reference in zip(arc.geometry(sigma), arc.geometry_reference(sigma)):
        np.testing.assert_allclose(compiled, reference, rtol=1e-9, atol=1e-9)


def test_bisect_right_and_segment_of_match_the_standard_library():
    """The compiled search counts the sorted values <= x as bisect.bisect_right does (ties,
    ends and outside values included), and segment_of clips it to a segment index."""
    import bisect

    from ctc.core.jit import kernel
    from ctc.core.kernels import bisect_right, segment_of

    @kernel
    def both(xs: np.ndarray, x: float) -> tuple[int, int]:
        return bisect_right(xs, x), segment_of(xs, x)

    rng = np.random.default_rng(5)
    for _ in range(200):
        xs = np.sort(rng.integers(0, 6, rng.integers(2, 9)).astype(float))
        for x in (*xs, *(xs + 0.5), xs[0] - 1.0, xs[-1] + 1.0):
            count = bisect.bisect_right(list(xs), float(x))
            assert both(xs, float(x)) == (count, min(max(count - 1, 0), xs.size - 2)), (xs, x)
