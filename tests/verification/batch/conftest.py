"""A small campaign planned once per session in this process (the reference the engines'
runs are compared with)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from verification.batch.campaign import run_campaign
from verification.batch.local_pool import LocalEngine
from verification.batch.tasks import CampaignSettings

# Small and quick: six tasks of two or three waypoints, half near the limits.
SMALL = CampaignSettings(tasks=6, seed=11, waypoints_max=3, near_limits_fraction=0.5)


def deterministic_records(path: Path) -> dict[int, dict]:
    """Every record of a campaign file by seed, without its one timing field."""
    records = [json.loads(line) for line in path.read_text().splitlines()]
    by_seed = {r["seed"]: {k: v for k, v in r.items() if k != "solve_time_s"} for r in records}
    assert len(by_seed) == len(records), "a seed appears twice"
    return by_seed


@pytest.fixture(scope="session")
def small_campaign(tmp_path_factory) -> dict[int, dict]:
    """The SMALL campaign run with one job in this process, by seed."""
    out = tmp_path_factory.mktemp("campaign") / "one.jsonl"
    with LocalEngine(1) as engine:
        run_campaign(SMALL, out, engine)
    return deterministic_records(out)
