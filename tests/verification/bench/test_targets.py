"""The random tasks' row of ``ctc bench``: refusals, verification, usable toppra plans."""

from __future__ import annotations

import numpy as np
import pytest

from verification.analysis.lower_bound import LowerBound
from verification.bench.config import TOPPRA_USER
from verification.bench.problems import ProblemGroup
from verification.bench.records import PlannerRun, ProblemRecord
from verification.bench.targets import _random_task_ratios, usable_toppra


def _record(name: str, improved_s: float | None, toppra_s: float, in_range: bool,
            toppra_velocity: float = 1.0) -> ProblemRecord:
    """A random-task record with an improved run (None: refused) and a toppra run."""
    improved = (PlannerRun("improved", "infeasible", error="refused") if improved_s is None
                else PlannerRun("improved", "success", improved_s,
                                verification={"passed": True, "utilisation": {}}))
    toppra = PlannerRun(TOPPRA_USER, "success", toppra_s,
                        verification={"passed": False, "utilisation": {
                            "velocity": toppra_velocity, "acceleration": 1.0000001}},
                        details={"spline_choice": {"in_range": in_range}})
    bound = LowerBound(1.0, 0, np.ones(6), tuple(np.zeros(1) for _ in range(6)))
    return ProblemRecord(name, ProblemGroup.RANDOM, "random", 3, 0, "", bound,
                         (improved, toppra))


def test_usable_toppra_needs_an_in_range_spline_within_a_tenth_of_a_percent():
    """toppra counts only on an in-range spline and within 0.1% of vel/acc limits."""
    assert usable_toppra(_record("random/1", 2.0, 2.0, True))
    assert not usable_toppra(_record("random/1", 2.0, 2.0, False))
    assert not usable_toppra(_record("random/1", 2.0, 2.0, True, toppra_velocity=1.002))


def test_random_row_counts_refusals_and_ratios_over_usable_toppra_only():
    """Refused and verified counts over all tasks; median and max improved/toppra only
    where toppra is usable; the lower-bound median over every planned task."""
    records = (_record("random/1", 2.0, 2.0, True), _record("near/2", 3.3, 3.0, True),
               _record("random/3", 1.0, 2.0, False), _record("near/4", None, 2.0, True))
    row = _random_task_ratios(records)
    assert row["tasks"] == 4 and row["near_limit_tasks"] == 2
    assert row["improved_refused"] == 1 and row["improved_verified"] == 3
    assert row["tasks_with_usable_toppra"] == 2
    assert row["median_improved_over_usable_toppra"] == pytest.approx(1.05)
    assert row["max_improved_over_usable_toppra"] == pytest.approx(1.1)
    assert row["median_improved_over_lower_bound"] == 2.0
