"""The limits the filter keeps now, and whether they are at least what its reference uses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ctc.core.spec import Tolerance


@dataclass(frozen=True, eq=False)
class LimitsInForce:
    """Rated accelerations a_i,0 (n,) [rad/s^2] and velocity limits (n,) [rad/s] in force.

    ``keeps_reference``: they are at least the limits the reference keeps at rate 1, so every
    rate in [0, 1] is controllable (the reference itself, or any slower constant rate,
    keeps them).
    """

    acceleration_rad_s2: np.ndarray
    velocity_rad_s: np.ndarray
    keeps_reference: bool


@dataclass(frozen=True, eq=False)
class ReferenceLimits:
    """The (acceleration (n,) [rad/s^2], velocity (n,) [rad/s]) limits the reference keeps
    at rate 1, and the spec's tolerances they are compared with."""

    acceleration_rad_s2: np.ndarray
    velocity_rad_s: np.ndarray
    tolerance: Tolerance

    def in_force(self, acceleration_rad_s2: np.ndarray,
                 velocity_rad_s: np.ndarray) -> LimitsInForce:
        """The limits (n,) as the filter keeps them, with whether they keep the reference."""
        tol = self.tolerance
        keeps = bool(np.all(acceleration_rad_s2 + tol.acceleration_rad_s2
                            >= self.acceleration_rad_s2)
                     and np.all(velocity_rad_s + tol.velocity_rad_s >= self.velocity_rad_s))
        return LimitsInForce(acceleration_rad_s2, velocity_rad_s, keeps)

    def updated(self, current: LimitsInForce, acceleration_rad_s2: np.ndarray | None,
                velocity_rad_s: np.ndarray | None) -> LimitsInForce | None:
        """New limits in force when either given array differs from ``current``, else None."""
        acc, vel = current.acceleration_rad_s2, current.velocity_rad_s
        changed = False
        if acceleration_rad_s2 is not None and not _equal(acceleration_rad_s2, acc):
            acc, changed = np.array(acceleration_rad_s2, dtype=float), True
        if velocity_rad_s is not None and not _equal(velocity_rad_s, vel):
            vel, changed = np.array(velocity_rad_s, dtype=float), True
        return self.in_force(acc, vel) if changed else None


def _equal(new: np.ndarray, held: np.ndarray) -> bool:
    """``np.array_equal(new, held)`` in plain Python (lists keep the shape, NaN is unequal):
    every control cycle, without numpy's machinery (cold in the cache between cycles)."""
    return bool(np.asarray(new).tolist() == held.tolist())
