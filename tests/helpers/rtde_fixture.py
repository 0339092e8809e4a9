"""A realistic UR RTDE recorder log, written the way the RTDE Python client writes it.

Universal Robots' ``examples/record.py`` with ``record_configuration.xml`` records every
field below at 500 Hz through ``rtde/csv_writer.py``: one header row, vector fields expanded
to ``name_0 .. name_k``, values separated by single spaces, floats as Python writes them.
``timestamp`` is the controller's time since it started [s]. The motion is given as
functions of time; the robot stands still before and after it. The measured signal lags the
target by two controller cycles and carries encoder-like noise (seeded).
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from pathlib import Path

import numpy as np

from verification.bench.fleet_logs import OTHER_FIELDS

# (field, width) in the order of UR's example record_configuration.xml (the bench's fleet
# logs write the same recorder layout)
RTDE_FIELDS: tuple[tuple[str, int], ...] = (
    ("timestamp", 1), ("target_q", 6), ("target_qd", 6), ("target_qdd", 6), *OTHER_FIELDS,
)

CONTROLLER_PERIOD_S = 0.002
LAG_CYCLES = 2


def header_names(fields: tuple[tuple[str, int], ...] = RTDE_FIELDS) -> list[str]:
    names = []
    for name, width in fields:
        names += [name] if width == 1 else [f"{name}_{i}" for i in range(width)]
    return names


Motion = Callable[[np.ndarray, int], np.ndarray]


def write_rtde_log(path: Path, motion: Motion, duration_s: float, *, seed: int = 0,
                   start_timestamp_s: float = 1532.746, still_s: float = 0.2,
                   position_noise_rad: float = 2e-6, velocity_noise_rad_s: float = 1e-3,
                   delimiter: str = " ", fields: tuple[tuple[str, int], ...] = RTDE_FIELDS,
                   ) -> np.ndarray:
    """Write the log; ``motion(t, order)`` gives q, qd, qdd (K, 6) for t in [0, duration].

    Returns the controller time stamps (K,) [s] that were written.
    """
    rng = np.random.default_rng(seed)
    count = round((duration_s + 2 * still_s) / CONTROLLER_PERIOD_S) + 1
    cycles = np.arange(count)
    stamps = start_timestamp_s + CONTROLLER_PERIOD_S * cycles
    local = np.clip(stamps - start_timestamp_s - still_s, 0.0, duration_s)
    moving = (stamps - start_timestamp_s > still_s) & (stamps - start_timestamp_s
                                                      < still_s + duration_s)
    target = [motion(local, order) for order in range(3)]
    target[1] = np.where(moving[:, None], target[1], 0.0)
    target[2] = np.where(moving[:, None], target[2], 0.0)
    lagged = np.clip(cycles - LAG_CYCLES, 0, count - 1)
    actual_q = target[0][lagged] + rng.normal(0.0, position_noise_rad, (count, 6))
    actual_qd = target[1][lagged] + rng.normal(0.0, velocity_noise_rad_s, (count, 6))
    current = 0.4 * target[2] + rng.normal(0.0, 0.02, (count, 6))
    values = {
        "timestamp": stamps[:, None], "target_q": target[0], "target_qd": target[1],
        "target_qdd": target[2], "target_current": current, "target_moment": 8.0 * current,
        "actual_q": actual_q, "actual_qd": actual_qd,
        "actual_current": current + rng.normal(0.0, 0.03, (count, 6)),
        "joint_control_output": current,
        "actual_TCP_pose": np.tile([-0.8172, -0.2329, 0.0628, 0.0, 3.1416, 0.0], (count, 1)),
        "actual_TCP_speed": np.zeros((count, 6)),
        "actual_TCP_force": rng.normal(0.0, 0.5, (count, 6)),
        "target_TCP_pose": np.tile([-0.8172, -0.2329, 0.0628, 0.0, 3.1416, 0.0], (count, 1)),
        "target_TCP_speed": np.zeros((count, 6)),
        "joint_temperatures": np.full((count, 6), 31.5),
        "actual_execution_time": np.full((count, 1), 0.35),
        "actual_tool_accelerometer": np.tile([0.0, 0.0, -9.81], (count, 1)),
        "speed_scaling": np.ones((count, 1)), "target_speed_fraction": np.ones((count, 1)),
        "actual_momentum": np.zeros((count, 1)), "actual_main_voltage": np.full((count, 1), 48.1),
        "actual_robot_voltage": np.full((count, 1), 47.9),
        "actual_robot_current": np.full((count, 1), 1.2),
        "actual_joint_voltage": np.full((count, 6), 47.8),
    }
    integers = {"actual_digital_input_bits": 0, "robot_mode": 7, "joint_mode": 253,
                "safety_mode": 1, "actual_digital_output_bits": 0, "runtime_state": 2}
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle, delimiter=delimiter)
        writer.writerow(header_names(fields))
        for k in range(count):
            row: list[object] = []
            for name, width in fields:
                if name in integers:
                    row += [integers[name]] * width
                else:
                    row += [float(x) for x in values[name][k]]
            writer.writerow(row)
    return stamps
