"""Tasks a long campaign found breaking torque between the planner's samples (campaign seed
100000, half near the limits; found before the planners' final torque scale was certified):
each now plans and passes the certified check."""

from __future__ import annotations

import pytest

from verification.batch.runner import TaskRunner
from verification.batch.tasks import CampaignSettings, CampaignTask, task_seed

SETTINGS = CampaignSettings(tasks=100_000, seed=100_000, near_limits_fraction=0.5)
# index: the torque the improved plan reached on shoulder_lift against 150 N m
FOUND = {970: -150.0787, 3837: -152.7177}


@pytest.fixture(scope="module")
def task_runner() -> TaskRunner:
    return TaskRunner(SETTINGS)


@pytest.mark.parametrize("index", sorted(FOUND))
def test_task_passes_the_certified_torque_check(task_runner, index):
    """The improved plan of a task that once reached torque above its limit between samples
    now keeps torque within the limit at every instant (certified)."""
    record = task_runner.run(CampaignTask(index, task_seed(SETTINGS.seed, index)))
    assert record.status.value == "planned", record.reason
    assert record.verdict is not None and record.verdict.value == "pass", record.worst_violation
    assert record.worst_margin is not None and record.worst_margin >= 0.0, record
