"""Compile (or load from numba's disk cache) every compiled kernel before a control loop.

The first call of a kernel compiles it (seconds) or loads it from the cache (tens of ms);
:func:`warm_up` makes those first calls on tiny inputs, so they happen before timing or a
500 Hz loop starts, and says how long each kernel module took.
"""

from __future__ import annotations

import importlib
import time

KERNEL_MODULES = (
    "ctc.core.kernels",
    "ctc.topp.kernels",
    "ctc.topp.extrema_kernels",
    "ctc.topp.newton_euler_kernels",
    "ctc.planners.improved.kernels",
    "ctc.online.scaling_filter.kernels",
    "ctc.online.critical_kernels",
    "ctc.online.scaling_filter.clip_kernels",
    "ctc.online.limit_kernels",
    "ur5e.interval_kernels",
    "ur5e.derivative_kernels",
)


def warm_up() -> dict[str, float]:
    """Compile or load every kernel; seconds per kernel module.

    Each kernel module defines ``warm_up()``, which calls its kernels on tiny inputs.
    """
    times: dict[str, float] = {}
    for name in KERNEL_MODULES:
        start = time.perf_counter()
        importlib.import_module(name).warm_up()
        times[name] = time.perf_counter() - start
    return times
