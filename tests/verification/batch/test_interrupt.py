"""Ctrl-C (SIGINT) on a campaign started in the background: it stops, its workers with it,
the file keeps whole lines only, and ``--resume`` finishes it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from tests.helpers.cli import run_ctc
from tests.verification.batch.conftest import SMALL, deterministic_records

# Twice the small campaign: its first tasks are the small campaign's (a task's seed depends
# on the campaign's seed and its index only), and the run is still going when interrupted.
TASKS = 2 * SMALL.tasks
START_TIMEOUT_S = 600.0


def _args(out: Path, *extra: str) -> list[str]:
    return ["campaign", "--tasks", str(TASKS), "--seed", str(SMALL.seed),
            "--waypoints-max", "3", "--near-limits", "0.5", "--out", str(out), *extra]


def _ignore_sigint() -> None:
    """What a shell does to a job started with ``&``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid``."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry))
    return found


def _running(pid: int) -> bool:
    """Alive and not a zombie."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _wait_for_first_line(out: Path, process: subprocess.Popen) -> None:
    deadline = time.monotonic() + START_TIMEOUT_S
    while not (out.exists() and "\n" in out.read_text()):
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "no task finished"
        time.sleep(0.05)


def test_sigint_stops_a_background_campaign_and_resume_finishes_it(small_campaign, tmp_path,
                                                                    capsys):
    """SIGINT reaches a campaign whose SIGINT was ignored at start (a background job): it
    exits 130 at once, its two workers are gone, every line of the file is a whole record,
    and --resume plans the rest: every seed once, records as one uninterrupted run's."""
    out = tmp_path / "background.jsonl"
    process = subprocess.Popen([sys.executable, "-m", "verification.cli.app",
                                *_args(out, "--jobs", "2")], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, preexec_fn=_ignore_sigint)
    try:
        _wait_for_first_line(out, process)
        workers = _children(process.pid)
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130 and "interrupted" in stderr, stderr
    deadline = time.monotonic() + 30
    while any(_running(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_running(pid) for pid in workers)
    text = out.read_text()
    assert text.endswith("\n")
    done = [json.loads(line) for line in text.splitlines()]
    assert 1 <= len(done) < TASKS
    code, stdout, stderr = run_ctc(*_args(out, "--resume"), capsys=capsys)
    assert code == 0, stderr
    assert f"this run: {TASKS - len(done)} tasks" in stdout
    records = deterministic_records(out)
    assert len(records) == TASKS
    assert {seed: records[seed] for seed in small_campaign} == small_campaign
