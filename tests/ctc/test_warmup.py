"""Warming every compiled kernel up before a control loop."""

from __future__ import annotations

from ctc import warmup


def test_warm_up_reports_every_kernel_module() -> None:
    """warm_up compiles (or loads) every kernel module and times each."""
    times = warmup.warm_up()
    assert set(times) == set(warmup.KERNEL_MODULES)
    assert all(t >= 0.0 for t in times.values())
