"""The limits in use: the rated accelerations the online motion keeps, from the estimate."""

from __future__ import annotations

import math

import numpy as np

from ctc.online.config import OnlineConfig
from ctc.online.ekf import LimitEstimate


class LimitsInUse:
    """The rated accelerations (n,) [rad/s^2] the motion keeps, joint by joint, from the
    planning limits of each cycle (an EKF :class:`LimitEstimate` less ``sigma_margin``
    standard deviations, or an array).

    A drop of more than ``limit_drop_rel`` is taken at once. Otherwise the planning limits
    are low-passed (time constant ``limit_filter_s``) and the limits in use move to the
    low-passed value once it leaves a band of +-``limit_hysteresis_rel`` around them:
    estimator noise, which the estimate's margin already covers, then neither makes the
    motion hunt nor leaves it braking at a limit that flickers below it.
    """

    def __init__(self, initial_rad_s2: np.ndarray, config: OnlineConfig) -> None:
        self.acceleration_rad_s2 = np.array(initial_rad_s2, dtype=float)
        self._config = config
        self._lowpass: np.ndarray | None = None
        self._gain = 1.0 - math.exp(-config.period_s / config.limit_filter_s) \
            if config.limit_filter_s > 0.0 else 1.0
        self._no_std = np.zeros(0)

    def update(self, limits: LimitEstimate | np.ndarray | None) -> np.ndarray:
        """The limits in use (n,) after this cycle's planning limits (None: unchanged), in
        one compiled call (:func:`ctc.online.limit_kernels.limits_in_use_update`; equal to
        :meth:`update_reference`)."""
        if limits is None:
            return self.acceleration_rad_s2
        from ctc.online.limit_kernels import limits_in_use_update

        cfg = self._config
        if isinstance(limits, LimitEstimate):
            mean, std = _kernel_array(limits.mean_rad_s2), _kernel_array(limits.std_rad_s2)
        else:
            mean, std = _kernel_array(limits), self._no_std
        first = self._lowpass is None
        if self._lowpass is None:
            self._lowpass = np.empty_like(self.acceleration_rad_s2)
        out = np.empty_like(self.acceleration_rad_s2)
        if limits_in_use_update(mean, std, float(cfg.sigma_margin), self._lowpass, first,
                                self.acceleration_rad_s2, self._gain,
                                float(cfg.limit_drop_rel), float(cfg.limit_hysteresis_rel),
                                out):
            self.acceleration_rad_s2 = out
        return self.acceleration_rad_s2

    def update_reference(self, limits: LimitEstimate | np.ndarray | None) -> np.ndarray:
        """:meth:`update` in numpy (the reference the compiled update is tested against)."""
        if limits is None:
            return self.acceleration_rad_s2
        cfg = self._config
        new = limits.planning_limits(cfg.sigma_margin) \
            if isinstance(limits, LimitEstimate) else np.asarray(limits, dtype=float)
        if self._lowpass is None:
            self._lowpass = new.copy()
        else:
            gain = 1.0 - math.exp(-cfg.period_s / cfg.limit_filter_s) \
                if cfg.limit_filter_s > 0.0 else 1.0
            self._lowpass = self._lowpass + gain * (new - self._lowpass)
        acc = self.acceleration_rad_s2
        drop = new < acc * (1.0 - cfg.limit_drop_rel)
        if np.any(drop):
            self._lowpass = np.where(drop, new, self._lowpass)
        moved = drop | (np.abs(self._lowpass - acc) > cfg.limit_hysteresis_rel * acc)
        if np.any(moved):
            self.acceleration_rad_s2 = np.where(moved, self._lowpass, acc)
        return self.acceleration_rad_s2


def _kernel_array(x: object) -> np.ndarray:
    """``x`` as the compiled update takes it: float64, contiguous, writable (a copy only
    when it is not)."""
    array = np.ascontiguousarray(x, dtype=float)
    return array if array.flags.writeable else array.copy()
