"""The reference as the filter reads it: fast evaluation, and the limits it uses at rate 1."""

from __future__ import annotations

from bisect import bisect_right

import numpy as np

from ctc.core.trajectory import JointTrajectory


class PiecewiseEvaluator:
    """Fast q, q', q'' of a :class:`JointTrajectory` at one or a few instants.

    The control loop evaluates the reference a few times a cycle; this skips the
    trajectory's input validation and evaluates position and both derivatives with one
    product, from the derivative coefficients stacked side by side (zero-padded).
    """

    def __init__(self, trajectory: JointTrajectory) -> None:
        # a writable copy: the compiled kernels were warmed up for writable arrays (a
        # read-only one would compile a new specialisation inside the first step)
        self.breaks = np.array(trajectory.breaks_s, dtype=float)
        self._breaks_list = self.breaks.tolist()
        c0 = trajectory.coefficients
        M, K1, n = c0.shape
        stacked = np.zeros((M, K1, 3 * n))
        stacked[:, :, :n] = c0
        for order in (1, 2):
            d = trajectory.derivative_coefficients(order)
            stacked[:, :d.shape[1], order * n:(order + 1) * n] = d
        self._c = np.ascontiguousarray(stacked)
        self.coefficients = self._c  # (M, K1, 3n): q, q', q'' side by side (compiled code)
        self._n = n
        self._powers = np.arange(K1, dtype=float)
        self.start_s = float(self.breaks[0])
        self.end_s = float(self.breaks[-1])
        self._last = len(self._breaks_list) - 2

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q', q'' (each (n,)) at one instant (clamped to the domain)."""
        t = min(max(t, self.start_s), self.end_s)
        i = min(max(bisect_right(self._breaks_list, t) - 1, 0), self._last)
        out = ((t - self._breaks_list[i]) ** self._powers) @ self._c[i]
        n = self._n
        return out[:n], out[n:2 * n], out[2 * n:]

    def many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q', q'' (each (K, n)) at instants t (K,) (clamped to the domain), compiled
        (:func:`ctc.core.kernels.evaluate_kernel`: Horner on the stacked coefficients, no
        (K, K1, 3n) gather); equal to :meth:`many_reference` to rounding."""
        from ctc.core.kernels import evaluate_kernel

        t = np.minimum(np.maximum(np.asarray(t, dtype=float), self.start_s), self.end_s)
        out = evaluate_kernel(self.breaks, self._c, np.ascontiguousarray(t), 0)
        n = self._n
        return out[:, :n], out[:, n:2 * n], out[:, 2 * n:]

    def many_reference(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`many` in numpy (power basis and one product; the tested reference)."""
        t = np.minimum(np.maximum(t, self.start_s), self.end_s)
        idx = np.searchsorted(self.breaks, t, side="right") - 1
        idx = np.minimum(np.maximum(idx, 0), self._last)
        P = (t - self.breaks[idx])[:, None] ** self._powers
        out = np.einsum("hk,hkn->hn", P, self._c[idx])
        n = self._n
        return out[:, :n], out[:, n:2 * n], out[:, 2 * n:]


def reference_usage(reference: JointTrajectory, derating_per_s: np.ndarray,
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The smallest rated accelerations (n,) [rad/s^2] and velocity limits (n,) [rad/s]
    under which the reference keeps Eq. 3 / Eq. 9 of the paper at rate 1, from its exact
    segment maxima: a_i,0 >= max |qdd_i| + k_i ||qd|| (the speed bounded per segment, as the
    planners' own check does). A planner's output may sit a hair past its limits (a TOPP
    between its grid points); this is what it really needs.
    """
    acceleration, velocity = segment_usage(reference, derating_per_s)
    return np.max(acceleration, axis=0), np.max(velocity, axis=0)


def segment_usage(reference: JointTrajectory, derating_per_s: np.ndarray,
                  ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`reference_usage` per segment: (M, n) rated accelerations [rad/s^2] and
    (M, n) velocity limits [rad/s] each segment keeps at rate 1 (the exact segment maxima
    compiled: :func:`~ctc.topp.extrema_kernels.segment_abs_max_compiled`, tested against
    :func:`~ctc.topp.feasibility.segment_abs_max`)."""
    from ctc.topp.extrema_kernels import segment_abs_max_compiled

    vmax = segment_abs_max_compiled(reference.breaks_s, reference.coefficients, 1)
    amax = segment_abs_max_compiled(reference.breaks_s, reference.coefficients, 2)
    speed = np.linalg.norm(vmax, axis=1)[:, None]
    return amax + derating_per_s[None, :] * speed, vmax
