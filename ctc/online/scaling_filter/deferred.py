"""A controllable set recomputed off the control path, and the safe set used meanwhile.

When the limits in force fall, the controllable set must shrink before the next setpoint;
recomputing it (the backward pass over the rest of the reference) takes about a
millisecond, too long for a 500 Hz cycle that also does everything else. The loop instead
takes at once the set it had, scaled by

    c = min(lambda^p, mu^2),  lambda = min(1, min_i A_i / A_i,for),  mu = min(1, min_i
    v_i / v_i,for),

with p = 1 (p = 2 with the velocity derating of Eq. 9), where A_for, v_for are the
rated accelerations and velocity limits the set was computed for. That is exact
arithmetic, not an approximation: a profile b(s) = sigma_dot^2 that reaches the end under
the old limits, scaled to c b(s) with path acceleration c sigma_ddot, keeps every
acceleration row |q_ref' sigma_ddot + q_ref'' b| <= A scaled by c <= lambda (with the
derating term k ||q_ref'|| sqrt(b) scaled by sqrt(c) <= lambda) and every velocity row
b <= (v / |q_ref'|)^2 scaled by c <= mu^2, and the backward pass's steps b' = 2 sigma_ddot
are linear. So c K_old is inside the new controllable set: a complete, conservative plan
under the new limits from the first setpoint on. A :class:`CapacityRequest` then computes
the exact set beside the loop (the loop's idle time or a worker thread) and the loop
takes it when it is ready.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ctc.online.scaling_filter.capacity import BackwardPass


def interim_factor(acc_for: np.ndarray, vel_for: np.ndarray, acceleration: np.ndarray,
                   velocity: np.ndarray, derated: bool) -> float:
    """c in [0, 1]: the controllable set for (``acc_for``, ``vel_for``) (n,) scaled by c
    lies inside the set for (``acceleration``, ``velocity``) (n,) (see the module
    docstring); 1 when no limit fell."""
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = float(min(1.0, np.min(np.where(acc_for > 0.0, acceleration / acc_for, 1.0))))
        mu = float(min(1.0, np.min(np.where(vel_for > 0.0, velocity / vel_for, 1.0))))
    lam, mu = max(lam, 0.0), max(mu, 0.0)
    return min(lam * lam if derated else lam, mu * mu)


@dataclass(eq=False)
class CapacityRequest:
    """The exact controllable sets (with the margin, and without it) from reference time
    ``sigma_s`` on under ``acceleration_rad_s2`` and ``velocity_rad_s`` (n,), computed by
    :meth:`compute` off the control path (``result`` is None until then: one attribute
    written last, so a loop reading it from another thread sees both sets or none)."""

    backward: BackwardPass
    sigma_s: float
    acceleration_rad_s2: np.ndarray
    velocity_rad_s: np.ndarray
    utilisation: float
    rate_cap_b: float
    result: tuple[np.ndarray, np.ndarray] | None = None
    compute_s: float = float("nan")
    submitted_s: float = field(default_factory=time.perf_counter)
    ready_s: float = float("nan")

    @property
    def ready(self) -> bool:
        return self.result is not None

    def compute(self) -> None:
        """Both sets, once (a second call does nothing)."""
        if self.result is not None:
            return
        start = time.perf_counter()
        margin = self.backward.bounds(self.sigma_s, self.acceleration_rad_s2,
                                      self.velocity_rad_s, self.utilisation, self.rate_cap_b)
        full = self.backward.bounds(self.sigma_s, self.acceleration_rad_s2,
                                    self.velocity_rad_s, 1.0, self.rate_cap_b)
        end = time.perf_counter()
        self.compute_s = end - start
        self.ready_s = end - self.submitted_s
        self.result = (margin, full)


__all__ = ["CapacityRequest", "interim_factor"]
