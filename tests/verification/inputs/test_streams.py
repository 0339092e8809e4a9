"""Tests that streams (``-``, ``/dev/stdin``, pipes, FIFOs) are read once: the format is
detected from the bytes already read, so a stream verifies like the file it carries."""

from __future__ import annotations

import os
import subprocess
import sys
import threading

import pytest

from verification.inputs.readers import TrajectoryFormat, load_parts

CSV_TEXT = ("t,q1,q2,q3,q4,q5,q6\n"
            + "".join(f"{t},0.0,0.0,-0.5,-1.0,0.0,0.0\n" for t in ("0.0", "0.1", "0.2", "0.3")))


def _feed(write_fd: int, data: bytes) -> threading.Thread:
    def run() -> None:
        with os.fdopen(write_fd, "wb") as handle:
            handle.write(data)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


@pytest.mark.parametrize("fmt", [
    TrajectoryFormat.AUTO, TrajectoryFormat.CSV])
def test_pipe_is_read_once(fmt):
    """A pipe given as /dev/fd/N (what ``<(cat f.csv)`` passes) yields its four samples."""
    r, w = os.pipe()
    feeder = _feed(w, CSV_TEXT.encode())
    try:
        parts = load_parts(f"/dev/fd/{r}", fmt)
    finally:
        os.close(r)
        feeder.join(5)
    assert parts[0].trajectory.num_samples == 4


def test_fifo_is_read_once(tmp_path):
    """A named FIFO is opened and read once (a second open would hang)."""
    fifo = tmp_path / "f.csv"
    os.mkfifo(fifo)

    def writer() -> None:
        with open(fifo, "wb") as handle:
            handle.write(CSV_TEXT.encode())

    found: list = []
    thread = threading.Thread(target=writer, daemon=True)
    thread.start()
    reader = threading.Thread(target=lambda: found.append(load_parts(fifo)), daemon=True)
    reader.start()
    reader.join(60)  # a reader that opens the FIFO twice blocks for ever: fail, not hang
    assert found, "reading the FIFO did not finish"
    assert found[0][0].trajectory.num_samples == 4


@pytest.mark.parametrize("name", ["-", "/dev/stdin"])
def test_stdin_verifies(name):
    """``cat f.csv | ctc verify -`` (or /dev/stdin) reads the samples and passes."""
    result = subprocess.run([sys.executable, "-m", "verification.cli.app", "verify", name],
                            input=CSV_TEXT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "4 samples" in result.stdout
