"""One control cycle of the filter: the reference where the cycle starts and where the
current rate takes it one period later."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Cycle(NamedTuple):
    """The scaling state at the start of a cycle and the reference at both ends of it
    (immutable; a named tuple, built every control cycle in a microsecond).

    ``sigma`` [s of reference time], ``rate`` sigma_dot, ``b`` = rate^2, ``floor`` the path
    acceleration that brings the rate to zero in one period ``dt`` [s]; ``q``, ``v``, ``a``
    (n,) q_ref, q_ref', q_ref'' at sigma; ``v_next``, ``a_next`` (n,) at ``sigma_next``,
    where the current rate is after one period.
    """

    sigma: float
    rate: float
    dt: float
    b: float
    floor: float
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    sigma_next: float
    v_next: np.ndarray
    a_next: np.ndarray

    @staticmethod
    def start(sigma: float, rate: float, dt: float, Q: np.ndarray, V: np.ndarray,
              A: np.ndarray, sigma_next: float) -> Cycle:
        """The cycle from the reference's q, q', q'' (K, n) at sigma (row 0) and at
        ``sigma_next`` (row 1)."""
        # the rate never goes negative
        return Cycle(sigma, rate, dt, rate * rate, -rate / dt, Q[0], V[0], A[0], sigma_next,
                     V[1], A[1])

    def next_b(self, rate_dot: float) -> float:
        """b one period on under the path acceleration ``rate_dot`` [1/s]."""
        return (self.rate + rate_dot * self.dt) ** 2

    def landing_s(self, rate_dot: float) -> float:
        """Where sigma lands one period on under the path acceleration ``rate_dot`` [1/s]."""
        dt = self.dt
        return self.sigma + self.rate * dt + 0.5 * rate_dot * dt * dt
