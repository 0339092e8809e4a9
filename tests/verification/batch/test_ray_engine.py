"""Tests of the Ray engine: the same records as one local job, on a local Ray cluster
started once for the module."""

from __future__ import annotations

import pytest
import ray

from tests.verification.batch.conftest import SMALL, deterministic_records
from verification.batch.campaign import run_campaign
from verification.batch.engine import EngineKind, make_engine


@pytest.fixture(scope="module")
def ray_cluster():
    """A local two-CPU Ray cluster for this module (Ray starts in a few seconds)."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
             object_store_memory=100 * 1024 * 1024)
    yield
    ray.shutdown()


def test_ray_actors_give_the_same_records_as_one_local_job(ray_cluster, small_campaign,
                                                            tmp_path):
    """Two Ray actors write, seed for seed, the records one local job wrote; the engine
    leaves a Ray it did not start running."""
    out = tmp_path / "ray.jsonl"
    with make_engine(EngineKind.RAY, 2) as engine:
        outcome = run_campaign(SMALL, out, engine)
    assert deterministic_records(out) == small_campaign
    assert outcome.ran == SMALL.tasks and outcome.start_up_s > 0.0
    assert ray.is_initialized()
