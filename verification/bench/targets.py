"""The ratios ``ctc bench`` reports and the project's performance targets, met or not.

Nothing here asserts on time: each :class:`Target` is the figure measured in this run
against its limit. The targets: the improved CTC plans at least as fast as toppra (on
Table 1, against toppra's own 100-point configuration, and on the worst problem); its
planning time grows at most linearly with the waypoints and the grid; its Table 1
duration is within 1% of the kinematic lower bound (of ruckig's jerk-limited optimum with
a jerk limit); it is not slower than toppra on random tasks nor than the traditional CTC
anywhere; and the kinematic checks verify 10,000 samples x 6 joints within a second.
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from verification.bench.config import (
    IMPROVED,
    PLANNER_KINDS,
    RUCKIG,
    TOPPRA,
    TOPPRA_NATIVE,
    TOPPRA_USER,
    TRADITIONAL,
)
from verification.bench.problems import ProblemGroup
from verification.bench.records import ProblemRecord

if TYPE_CHECKING:
    from verification.bench.run import BenchResult

# "Linear" growth: a fitted exponent at most this far above 1.
LINEAR_EXPONENT_SLACK = 0.1


@dataclass(frozen=True)
class Target:
    """One performance target: the measured ``value`` against ``limit`` (met: value <=
    limit; None when it could not be measured)."""

    name: str
    value: float | None
    limit: float
    unit: str = ""
    note: str = ""

    @property
    def met(self) -> bool | None:
        return None if self.value is None else bool(self.value <= self.limit)

    def to_dict(self) -> dict:
        return {"name": self.name, "value": self.value, "limit": self.limit,
                "unit": self.unit, "met": self.met, "note": self.note}


def _median(values: Sequence[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return float(statistics.median(kept)) if kept else None


def _worst(values: Sequence[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return max(kept) if kept else None


def _text(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.3g}"


def _time_ratio_across(a: ProblemRecord | None, planner: str, b: ProblemRecord | None,
                       other: str) -> float | None:
    ra = None if a is None else a.run(planner)
    rb = None if b is None else b.run(other)
    if ra is None or rb is None or ra.timing is None or rb.timing is None:
        return None
    return ra.timing.median_s / rb.timing.median_s


def _run_duration(p: ProblemRecord | None, planner: str) -> float | None:
    run = None if p is None else p.run(planner)
    return None if run is None else run.duration_s


def _improved_vs_traditional(problems: Sequence[ProblemRecord]) -> dict:
    """Problems where the improved CTC is slower (longer duration) than the traditional."""
    compared, slower, only_improved, only_traditional = 0, [], [], []
    for p in problems:
        imp, trad = p.run(IMPROVED), p.run(TRADITIONAL)
        if imp is None or trad is None:
            continue
        if imp.succeeded and trad.succeeded:
            compared += 1
            if imp.planned_duration_s > trad.planned_duration_s * (1.0 + 1e-9):
                slower.append({"problem": p.name, "improved_s": imp.duration_s,
                               "traditional_s": trad.duration_s})
        elif imp.succeeded:
            only_improved.append(p.name)
        elif trad.succeeded:
            only_traditional.append(p.name)
    return {"compared": compared, "improved_slower": slower,
            "only_improved_succeeded": only_improved,
            "only_traditional_succeeded": only_traditional}


def _table1_ratios(result: BenchResult) -> dict:
    """Table 1 under table2, its kinematic-only variant and the jerk-limited one."""
    t1 = result.problem("table1/table2")
    t1k = result.problem("table1/table2-kinematic")
    t1j = next((p for p in result.group(ProblemGroup.TABLE1) if "jerk" in p.spec_name), None)
    return {
        "table1_table2": {
            "improved_over_toppra_planning_time": t1 and t1.time_ratio(IMPROVED, TOPPRA),
            "improved_over_toppra_native_100_planning_time":
                _time_ratio_across(t1, IMPROVED, t1k, TOPPRA_NATIVE),
            "improved_duration_over_lower_bound": t1 and t1.ratio_to_lower_bound(IMPROVED),
            "improved_duration_over_toppra": t1 and t1.duration_ratio(IMPROVED, TOPPRA),
            "lower_bound_s": t1 and t1.lower_bound.duration_s,
        },
        "table1_table2_kinematic": {
            "improved_over_toppra_native_100_planning_time":
                t1k and t1k.time_ratio(IMPROVED, TOPPRA_NATIVE),
            "improved_over_toppra_planning_time": t1k and t1k.time_ratio(IMPROVED, TOPPRA),
            "improved_duration_over_lower_bound": t1k and t1k.ratio_to_lower_bound(IMPROVED),
        },
        "table1_jerk": {
            "spec": t1j and t1j.spec_name,
            "improved_duration_over_ruckig": t1j and t1j.duration_ratio(IMPROVED, RUCKIG),
            "ruckig_duration_s": _run_duration(t1j, RUCKIG),
        },
    }


def _verified(p: ProblemRecord, planner: str) -> bool:
    run = p.run(planner)
    return run is not None and run.verified


# A toppra user keeps a plan within this fraction of the velocity and acceleration limits.
USER_KEEPS_WITHIN = 1e-3
_KEPT_CHECKS = ("velocity", "acceleration", "acceleration_derated")


def usable_toppra(p: ProblemRecord) -> bool:
    """Whether toppra's plan as a user runs it (1,000 intervals, shortest in-range user
    spline) is one a user would keep: on a spline inside the position range, within 0.1%
    of the velocity and acceleration limits."""
    run = p.run(TOPPRA_USER)
    if run is None or not run.succeeded or run.verification is None:
        return False
    choice = run.details.get("spline_choice")
    if not (isinstance(choice, Mapping) and choice.get("in_range")):
        return False
    use = run.verification.get("utilisation")
    if not isinstance(use, Mapping):
        return False
    return all(float(use[c]) <= 1.0 + USER_KEEPS_WITHIN for c in _KEPT_CHECKS if c in use)


def _against_usable_toppra(random_set: tuple[ProblemRecord, ...]) -> dict:
    """Improved / toppra on the tasks where a usable toppra plan exists."""
    ratios = [p.duration_ratio(IMPROVED, TOPPRA_USER) for p in random_set if usable_toppra(p)]
    kept = [r for r in ratios if r is not None]
    return {"tasks_with_usable_toppra": len(kept),
            "median_improved_over_usable_toppra": _median(kept),
            "max_improved_over_usable_toppra": _worst(kept)}


def _random_task_ratios(random_set: tuple[ProblemRecord, ...]) -> dict:
    kinds = [k.value for k in PLANNER_KINDS]
    improved = [p.run(IMPROVED) for p in random_set]
    return {
        "tasks": len(random_set),
        "near_limit_tasks": sum(p.name.startswith("near/") for p in random_set),
        "improved_refused": sum(r is not None and not r.succeeded for r in improved),
        "improved_verified": sum(r is not None and r.verified for r in improved),
        **_against_usable_toppra(random_set),
        "median_duration_ratio_improved_over_toppra":
            _median([p.duration_ratio(IMPROVED, TOPPRA) for p in random_set]),
        "median_duration_ratio_improved_over_toppra_both_verified": _median(
            [p.duration_ratio(IMPROVED, TOPPRA) for p in random_set
             if _verified(p, IMPROVED) and _verified(p, TOPPRA)]),
        "median_time_ratio_improved_over_toppra":
            _median([p.time_ratio(IMPROVED, TOPPRA) for p in random_set]),
        "median_improved_over_lower_bound":
            _median([p.ratio_to_lower_bound(IMPROVED) for p in random_set]),
        "failures": {name: [p.name for p in random_set
                            if (r := p.run(name)) is not None and not r.succeeded]
                     for name in kinds},
        "verification_failures": {
            name: [p.name for p in random_set if (r := p.run(name)) is not None
                   and r.succeeded and not r.verified]
            for name in kinds},
    }


def _single_move_ratios(moves: tuple[ProblemRecord, ...]) -> dict:
    return {
        "moves": len(moves),
        "median_duration_ratio_improved_over_ruckig":
            _median([p.duration_ratio(IMPROVED, RUCKIG) for p in moves]),
        "median_time_ratio_improved_over_ruckig":
            _median([p.time_ratio(IMPROVED, RUCKIG) for p in moves]),
        "median_ruckig_over_lower_bound":
            _median([p.ratio_to_lower_bound(RUCKIG) for p in moves]),
        "median_improved_over_lower_bound":
            _median([p.ratio_to_lower_bound(IMPROVED) for p in moves]),
    }


def comparisons(result: BenchResult) -> dict:
    """The ratios between planners (and against the bound and the peers), all from this
    one run."""
    random_set = result.group(ProblemGroup.RANDOM)
    moves = result.group(ProblemGroup.SINGLE_MOVE)
    planned = result.group(ProblemGroup.TABLE1) + random_set + moves
    return {
        **_table1_ratios(result),
        "improved_over_toppra_planning_time": {p.name: p.time_ratio(IMPROVED, TOPPRA)
                                               for p in planned},
        "random_tasks": _random_task_ratios(random_set),
        "single_moves": _single_move_ratios(moves),
        "improved_vs_traditional": _improved_vs_traditional(planned),
        "scaling_exponents": {
            f"{s.planner}/{s.variable}": {
                "all_sizes": None if s.fit is None else s.fit.exponent,
                "larger_half": None if s.upper_fit is None else s.upper_fit.exponent}
            for s in result.scaling},
        "verification_speed_median_s": {f"{c.label} [{c.checks}]": c.timing.median_s
                                        for c in result.verify_speed},
    }


def _speed_targets(c: dict) -> tuple[Target, ...]:
    """Planning time: against toppra, and how it grows."""
    t1, exps = c["table1_table2"], c["scaling_exponents"]
    linear = 1.0 + LINEAR_EXPONENT_SLACK
    times = list(c["improved_over_toppra_planning_time"].values())
    return (
        Target("improved/toppra planning time, Table 1 table2", t1["improved_over_toppra_"
               "planning_time"], 1.0, "ratio", "same problem, same run"),
        Target("improved (table2) / toppra-native 100 grid points planning time",
               t1["improved_over_toppra_native_100_planning_time"], 1.0, "ratio",
               "toppra's own spline, kinematic limits only (the '1.9 ms' peer figure)"),
        Target("improved/toppra planning time, worst problem", _worst(times), 1.0, "ratio",
               "over Table 1, random tasks and single moves; median "
               + _text(_median(times))),
        Target("improved planning time exponent in waypoints",
               (exps.get(f"{IMPROVED}/waypoints") or {}).get("all_sizes"), linear, "",
               "time ~ waypoints^p, log-log least squares"),
        Target("improved planning time exponent in grid intervals",
               (exps.get(f"{IMPROVED}/grid_intervals") or {}).get("all_sizes"), linear, "",
               "time ~ grid^p, log-log least squares"),
    )


def _optimality_targets(c: dict) -> tuple[Target, ...]:
    """Durations: against the lower bound, ruckig, toppra and the traditional CTC."""
    t1, t1k, t1j = c["table1_table2"], c["table1_table2_kinematic"], c["table1_jerk"]
    rand, vs_trad = c["random_tasks"], c["improved_vs_traditional"]
    return (
        Target("improved duration / lower bound, Table 1 table2",
               t1["improved_duration_over_lower_bound"], 1.01, "ratio"),
        Target("improved duration / lower bound, Table 1 table2-kinematic",
               t1k["improved_duration_over_lower_bound"], 1.01, "ratio"),
        Target("improved duration / ruckig (jerk-limited optimum), Table 1",
               t1j["improved_duration_over_ruckig"], 1.01, "ratio",
               f"spec {t1j['spec']}"),
        *_random_targets(rand),
        Target("problems where improved is slower than traditional",
               float(len(vs_trad["improved_slower"])), 0.0, "count",
               f"of {vs_trad['compared']} compared"),
    )


def _random_targets(rand: dict) -> tuple[Target, ...]:
    """The random tasks' row: refusals, verification, against usable toppra plans."""
    tasks, usable = rand["tasks"], rand["tasks_with_usable_toppra"]
    where = (f"over the {usable} of {tasks} tasks where {TOPPRA_USER} (the shortest "
             "in-range user spline) stays within 0.1% of the velocity and acceleration limits")
    return (
        Target("random tasks the improved CTC refuses", float(rand["improved_refused"]), 0.0,
               "count", f"of {tasks}, {rand['near_limit_tasks']} near the range ends"),
        Target("random tasks whose improved plan fails exact verification",
               float(tasks - rand["improved_refused"] - rand["improved_verified"]), 0.0,
               "count", f"{rand['improved_verified']} verified of {tasks}"),
        Target("median improved / best in-range toppra duration, random tasks",
               rand["median_improved_over_usable_toppra"], 1.0, "ratio", where),
        Target("max improved / best in-range toppra duration, random tasks",
               rand["max_improved_over_usable_toppra"], 1.02, "ratio",
               f"{where}; median improved / lower bound over all tasks "
               + _text(rand["median_improved_over_lower_bound"])),
    )


def targets(result: BenchResult) -> tuple[Target, ...]:
    """The performance targets of the module docstring, measured in this run."""
    c = comparisons(result)
    speed = next((case for case in result.verify_speed if case.checks == "kinematic"
                  and case.input_unit == "samples" and "recorded" in case.label), None)
    return (*_speed_targets(c), *_optimality_targets(c),
            Target("verify 10,000 samples x 6, kinematic checks",
                   None if speed is None else speed.timing.median_s, 1.0, "s", "median"),
            *_campaign_targets(result))


# Two local workers must run a campaign at least this much faster than one (2 cores).
CAMPAIGN_SPEEDUP_MIN = 1.6


def _campaign_targets(result: BenchResult) -> tuple[Target, ...]:
    """Campaign time on 2 local workers over 1 (steady state, start-up apart)."""
    campaign = result.campaign
    if campaign is None:
        return ()
    speedup = campaign.local_speedup
    one = campaign.run("local", 1)
    return (Target("campaign time, 2 local workers / 1 (steady state)",
                   None if speedup is None else 1.0 / speedup, 1.0 / CAMPAIGN_SPEEDUP_MIN,
                   "ratio", f"speed-up {_text(speedup)}, target >= {CAMPAIGN_SPEEDUP_MIN:g}; "
                   f"{0 if one is None else one.tasks} tasks"),)


__all__ = ["LINEAR_EXPONENT_SLACK", "Target", "comparisons", "targets"]
