"""A fleet's robot logs for the batch-verification rows: UR RTDE recorder logs of seeded
smooth motions, 10 s at the controller's 500 Hz.

The layout is that of Universal Robots' ``examples/record.py`` with its example
``record_configuration.xml``: one header row, vector fields expanded to ``name_0 ..``,
single spaces, every field of that configuration (118 columns), of which ``ctc verify``
reads ``timestamp`` and ``target_q_*``, ``target_qd_*``, ``target_qdd_*``. The motion of
log k is ``q(t) = c - A + A (1 - cos(w t))`` on every joint, a whole number of periods
(1-3) so it starts and ends at rest, with an amplitude A well inside ``table2``'s limits;
the other fields are the motion lagged two cycles with seeded noise (``actual_*``) or the
constants a standing cell reports.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

LOG_DURATION_S = 10.0
CONTROLLER_PERIOD_S = 0.002
# Distinct motions written; further logs are copies of them (a fleet repeats its jobs).
DISTINCT_LOGS = 10
# A box of configurations inside table2's position range [rad] where the motions run.
MOTION_CENTRE_RAD = np.array([0.0, 0.0, -0.7853981634, -1.5707963268, 0.0, 0.0])
MOTION_HALF_RAD = np.array([1.5707963268, 1.0471975512, 0.7853981634, 1.5707963268,
                            0.7853981634, 0.5235987756])
# The recorder's fields after timestamp and target_q/qd/qdd: (name, width).
OTHER_FIELDS: tuple[tuple[str, int], ...] = (
    ("target_current", 6), ("target_moment", 6), ("actual_q", 6), ("actual_qd", 6),
    ("actual_current", 6), ("joint_control_output", 6), ("actual_TCP_pose", 6),
    ("actual_TCP_speed", 6), ("actual_TCP_force", 6), ("target_TCP_pose", 6),
    ("target_TCP_speed", 6), ("actual_digital_input_bits", 1), ("joint_temperatures", 6),
    ("actual_execution_time", 1), ("robot_mode", 1), ("joint_mode", 6), ("safety_mode", 1),
    ("actual_tool_accelerometer", 3), ("speed_scaling", 1), ("target_speed_fraction", 1),
    ("actual_momentum", 1), ("actual_main_voltage", 1), ("actual_robot_voltage", 1),
    ("actual_robot_current", 1), ("actual_joint_voltage", 6),
    ("actual_digital_output_bits", 1), ("runtime_state", 1),
)


def header() -> list[str]:
    """The recorder's column names."""
    fields = (("timestamp", 1), ("target_q", 6), ("target_qd", 6), ("target_qdd", 6),
              *OTHER_FIELDS)
    return [name if width == 1 else f"{name}_{i}" for name, width in fields
            for i in range(width)]


def motion(k: int, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q (K, 6) [rad], qd [rad/s] and qdd [rad/s^2] of log k's motion at ``t_s`` (K,)."""
    amplitude = (0.2 + 0.03 * (k % DISTINCT_LOGS)) * MOTION_HALF_RAD
    w = 2.0 * np.pi * (1 + k % 3) / LOG_DURATION_S
    phase = w * t_s[:, None]
    q = MOTION_CENTRE_RAD - amplitude + amplitude * (1.0 - np.cos(phase))
    return q, amplitude * w * np.sin(phase), amplitude * w * w * np.cos(phase)


def log_table(k: int) -> np.ndarray:
    """Every column of log k (K, 118), K = 5,001 rows at 500 Hz."""
    rows = round(LOG_DURATION_S / CONTROLLER_PERIOD_S) + 1
    t = CONTROLLER_PERIOD_S * np.arange(rows)
    q, qd, qdd = motion(k, t)
    rng = np.random.default_rng(k)
    lagged = np.clip(np.arange(rows) - 2, 0, rows - 1)
    current = 0.4 * qdd + rng.normal(0.0, 0.02, (rows, 6))
    pose = np.tile([-0.8172, -0.2329, 0.0628, 0.0, 3.1416, 0.0], (rows, 1))
    zeros6, ones = np.zeros((rows, 6)), np.ones((rows, 1))
    blocks = [
        1532.746 + t[:, None], q, qd, qdd, current, 8.0 * current,
        q[lagged] + rng.normal(0.0, 2e-6, (rows, 6)),
        qd[lagged] + rng.normal(0.0, 1e-3, (rows, 6)),
        current + rng.normal(0.0, 0.03, (rows, 6)), current, pose, zeros6,
        rng.normal(0.0, 0.5, (rows, 6)), pose, zeros6, 0.0 * ones, 31.5 * np.ones((rows, 6)),
        0.35 * ones, 7.0 * ones, 253.0 * np.ones((rows, 6)), ones,
        np.tile([0.0, 0.0, -9.81], (rows, 1)), ones, ones, 0.0 * ones, 48.1 * ones,
        47.9 * ones, 1.2 * ones, 47.8 * np.ones((rows, 6)), 0.0 * ones, 2.0 * ones,
    ]
    return np.hstack(blocks)


def write_log(path: Path, k: int) -> None:
    """Log k as the recorder writes it (floats with every digit, single spaces)."""
    np.savetxt(path, log_table(k), fmt="%.17g", delimiter=" ", header=" ".join(header()),
               comments="")


def write_fleet(folder: str | Path, count: int) -> list[str]:
    """``count`` logs in ``folder`` (the first :data:`DISTINCT_LOGS` distinct, the rest
    copies), their paths in order."""
    root = Path(folder)
    paths = []
    for i in range(count):
        path = root / f"robot_{i:04d}.csv"
        if i < DISTINCT_LOGS:
            write_log(path, i)
        else:
            shutil.copyfile(root / f"robot_{i % DISTINCT_LOGS:04d}.csv", path)
        paths.append(str(path))
    return paths
