"""Compiled per-cycle update of the limits in use (:class:`ctc.online.limits.LimitsInUse`).

:func:`limits_in_use_update` is :meth:`LimitsInUse.update_reference
<ctc.online.limits.LimitsInUse.update_reference>` (numpy, the reference it is tested
against) joint by joint in one call: the planning limits from the estimate, the low-pass,
the drops taken at once and the hysteresis band.
"""

from __future__ import annotations

import numpy as np

from ctc.core.jit import kernel


@kernel
def limits_in_use_update(mean: np.ndarray, std: np.ndarray, sigma_margin: float,
                         lowpass: np.ndarray, first: bool, acc: np.ndarray, gain: float,
                         drop_rel: float, hysteresis_rel: float, out: np.ndarray) -> bool:
    """One cycle: the planning limits max(mean - sigma_margin std, 1e-6) (``std`` empty:
    ``mean`` are the planning limits) low-passed into ``lowpass`` (n,) in place (set to
    them when ``first``); the limits in use ``acc`` (n,) moved where a joint dropped by
    more than ``drop_rel`` or left the band into ``out`` (n,). Returns whether any moved
    (``out`` is then the new limits in use)."""
    moved_any = False
    for j in range(acc.shape[0]):
        new = mean[j]
        if std.size:
            new = mean[j] - sigma_margin * std[j]
            if new < 1e-6:  # np.maximum(x, 1e-6): a NaN stays NaN
                new = 1e-6
        if first:
            lowpass[j] = new
        else:
            lowpass[j] = lowpass[j] + gain * (new - lowpass[j])
        drop = new < acc[j] * (1.0 - drop_rel)
        if drop:
            lowpass[j] = new
        moved = drop or abs(lowpass[j] - acc[j]) > hysteresis_rel * acc[j]
        out[j] = lowpass[j] if moved else acc[j]
        moved_any = moved_any or moved
    return moved_any


def warm_up() -> None:
    """Compile the update for an estimate and for plain planning limits."""
    ones = np.ones(6)
    for std in (0.1 * ones, np.zeros(0)):
        limits_in_use_update(ones, std, 3.0, ones.copy(), False, ones, 0.1, 0.05, 0.02,
                             np.empty(6))


__all__ = ["limits_in_use_update", "warm_up"]
