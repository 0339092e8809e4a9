"""The improved CTC's plans keep the torque limits at every instant, as the verification
suite's certified torque check proves, on tasks where sampling missed a spike."""

from __future__ import annotations

from ctc.planners.improved import ImprovedCtcPlanner
from ur5e.model import ModelCache
from verification.bench.problems import random_task
from verification.suite import verify


def test_near_limit_task_8063_keeps_torque_between_samples(model_cache: ModelCache):
    """Bench task near/8063 (a piece slowed 2.285x for acceleration): the plan passes the
    certified torque check (torque bounded at every instant, not only at samples)."""
    problem = random_task(8063, near_limits=True).problem
    trajectory = ImprovedCtcPlanner().plan(problem).trajectory
    report = verify(trajectory, problem.spec, model=model_cache.get(problem.spec.payload_kg),
                    waypoints=problem.waypoints, require_rest=True)
    torque = [r for r in report.results if r.check == "torque"]
    assert torque and all(r.passed for r in torque), [r for r in torque if not r.passed]
