"""The bench's campaign rows: 1 and 2 local workers on the same seeded tasks, records equal,
the speed-up and the campaign target computed from the runs (no timing asserted)."""

from __future__ import annotations

from types import SimpleNamespace

from verification.bench.campaign_speed import (
    CampaignRun,
    CampaignSpeed,
    campaign_speed,
    process_cpu_s,
)
from verification.bench.config import BenchConfig


def test_local_rows_agree_and_give_a_speedup():
    """Three tasks on 1 and 2 local workers: both rows ran every task with the same records;
    Ray left out says why; the speed-up is the throughput ratio."""
    session = SimpleNamespace(config=BenchConfig(campaign_tasks=3, campaign_ray=False),
                              say=lambda line: None)
    speed = campaign_speed(session)
    assert speed is not None
    one, two = speed.run("local", 1), speed.run("local", 2)
    assert one is not None and two is not None
    assert one.tasks == two.tasks == 3 and two.same_records and one.crashed == 0
    assert speed.local_speedup == two.tasks_per_s / one.tasks_per_s
    assert one.cpu_s is not None and two.cpu_s is not None and two.cpu_s > 0.0
    assert speed.ray_overhead_per_task_s is None and "campaign_ray" in speed.ray_error


def test_quick_config_runs_no_campaign():
    """The quick preset has no campaign rows (workers' start-up dominates a quick run)."""
    session = SimpleNamespace(config=BenchConfig.quick(), say=lambda line: None)
    assert campaign_speed(session) is None


def test_ray_overhead_is_the_wall_time_per_task_difference():
    """Ray's per-task overhead: its wall time per task minus the local 2-worker one."""
    rows = (CampaignRun("local", 2, 10, 5.0, 4.0, True, 0, 0, 0),
            CampaignRun("ray", 2, 10, 9.0, 5.0, True, 0, 0, 0))
    assert abs(CampaignSpeed(rows).ray_overhead_per_task_s - 0.1) < 1e-12


def test_process_cpu_time_grows_with_work_and_is_none_for_no_process():
    """This process's CPU time grows by about the CPU a busy loop spends; a process id
    that does not exist gives None."""
    import os
    import time

    before, clock = process_cpu_s((os.getpid(),)), time.process_time()
    while time.process_time() - clock < 0.3:
        pass
    after = process_cpu_s((os.getpid(),))
    assert before is not None and after is not None and after - before >= 0.2
    assert process_cpu_s((2**22 + 12345,)) is None
