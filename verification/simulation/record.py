"""What a closed-loop run keeps cycle by cycle, and the collector pause its timed loops use."""

from __future__ import annotations

import gc
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field


@dataclass
class CycleRecord:
    """Lists filled cycle by cycle, one entry a cycle (internal to the simulation).

    ``references`` is different: one (reference trajectory, acceleration limits (n,)
    [rad/s^2] it was planned with) per reference the online planner installed;
    ``reference_index`` says which one was in force at each cycle.
    """

    t: list = field(default_factory=list)
    q_cmd: list = field(default_factory=list)
    qd_cmd: list = field(default_factory=list)
    qdd_cmd: list = field(default_factory=list)
    q: list = field(default_factory=list)
    ee_cmd: list = field(default_factory=list)
    ee: list = field(default_factory=list)
    torque: list = field(default_factory=list)
    ekf_mean: list = field(default_factory=list)
    ekf_std: list = field(default_factory=list)
    true_limit: list = field(default_factory=list)
    limits_in_use: list = field(default_factory=list)
    rate: list = field(default_factory=list)
    filter_status: list = field(default_factory=list)
    online_status: list = field(default_factory=list)
    payload: list = field(default_factory=list)
    step_s: list = field(default_factory=list)
    step_cpu_s: list = field(default_factory=list)
    ekf_s: list = field(default_factory=list)
    reference_index: list = field(default_factory=list)
    sigma: list = field(default_factory=list)
    targets: list = field(default_factory=list)
    measured: list = field(default_factory=list)
    limits_arg: list = field(default_factory=list)
    replanned: list = field(default_factory=list)
    references: list = field(default_factory=list)


@contextmanager
def garbage_collection_paused(collect_first: bool = False) -> Iterator[None]:
    """No garbage collection inside the block: a real-time loop does not collect mid-cycle.

    ``collect_first`` collects once before the pause; the collector's previous state is
    restored afterwards.
    """
    was_enabled = gc.isenabled()
    if collect_first:
        gc.collect()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


@contextmanager
def gil_switch_interval(interval_s: float | None) -> Iterator[None]:
    """The interpreter's thread switch interval set to ``interval_s`` inside the block (None:
    unchanged), restored afterwards: with a worker thread in pure Python the control thread
    waits up to this long for the interpreter lock (default 5 ms)."""
    previous = sys.getswitchinterval()
    if interval_s is not None:
        sys.setswitchinterval(interval_s)
    try:
        yield
    finally:
        sys.setswitchinterval(previous)


__all__ = ["CycleRecord", "garbage_collection_paused", "gil_switch_interval"]
