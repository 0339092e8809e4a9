"""``ctc verify`` on a robot log starts light: neither Drake nor scipy is imported (the
sampled checks need neither; importing them is most of a one-file run's CPU time)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from tests.helpers.rtde_fixture import write_rtde_log

PROBE = """
import sys
from verification.cli.app import main
code = main(["verify", sys.argv[1]])
heavy = sorted({m.split(".")[0] for m in sys.modules} & {"pydrake", "scipy"})
print("EXIT", code, "HEAVY", ",".join(heavy) or "-")
"""


def test_verifying_an_rtde_log_imports_neither_drake_nor_scipy(tmp_path):
    """In a fresh interpreter, verifying an RTDE log (torque checked too) passes and leaves
    pydrake and scipy unimported."""
    path = tmp_path / "robot_data.csv"
    still = [0.0, 0.0, -0.5, -1.0, 0.0, 0.0]
    write_rtde_log(path, lambda t, order: np.tile(still, (t.size, 1)) * (order == 0), 0.1)
    result = subprocess.run([sys.executable, "-c", PROBE, str(path)], capture_output=True,
                            text=True, timeout=300)
    last = result.stdout.strip().splitlines()[-1]
    assert last == "EXIT 0 HEAVY -", (last, result.stderr)
    assert "torque" in result.stdout
