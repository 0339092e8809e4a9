"""How far the plan in use after each replan is from an offline improved plan from the
same state: the analysis of a finished run (never inside the loop).

For every successful replan that records its start state (the predicted setpoint at its
switch instant), the improved CTC with its default (offline) configuration plans from that
state (q, qd, qdd) through the same waypoints under the same limits; the gap is the
relative difference of the durations, ``duration / offline - 1``: of the new reference in
its own time and, for the last plan of the run, of the time it was actually played (the
filter may play a reference faster or slower than planned).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ctc.core.problem import PlanningProblem
from ctc.core.spec import ConstraintSpec
from ctc.core.waypoints import Waypoints
from ctc.planners.improved.planner import ImprovedCtcPlanner
from ur5e.errors import ToolkitError


@dataclass(frozen=True)
class PlanGap:
    """One replan's plan against the offline improved plan from the same state [s]."""

    time_s: float
    plan_in_use: str
    duration_s: float | None
    played_s: float | None
    offline_s: float | None
    error: str | None = None

    @property
    def gap_rel(self) -> float | None:
        """Reference duration over the offline plan's, minus 1."""
        if self.duration_s is None or not self.offline_s:
            return None
        return self.duration_s / self.offline_s - 1.0

    @property
    def played_gap_rel(self) -> float | None:
        """Played duration over the offline plan's, minus 1 (the run's last plan only)."""
        if self.played_s is None or not self.offline_s:
            return None
        return self.played_s / self.offline_s - 1.0

    def to_dict(self) -> dict:
        return {"time_s": self.time_s, "plan_in_use": self.plan_in_use,
                "duration_s": self.duration_s, "played_s": self.played_s,
                "offline_improved_s": self.offline_s, "gap_rel": self.gap_rel,
                "played_gap_rel": self.played_gap_rel, "error": self.error}


def offline_duration(record: dict, spec: ConstraintSpec,
                     planner: ImprovedCtcPlanner) -> tuple[float | None, str | None]:
    """The offline improved plan's duration [s] from a replan record's start state through
    its waypoints under its limits; (None, reason) when it cannot plan."""
    start = np.array(record["start_position_rad"], dtype=float)
    waypoints = np.vstack([start[None, :], np.array(record["waypoints_rad"], dtype=float)])
    limits = np.array(record["acceleration_limits_rad_s2"], dtype=float)
    problem = PlanningProblem(
        Waypoints(waypoints, "replan start"),
        replace(spec, acceleration_max_rad_s2=limits),
        start_velocity_rad_s=np.array(record["start_velocity_rad_s"], dtype=float),
        start_acceleration_rad_s2=np.array(record["start_acceleration_rad_s2"], dtype=float))
    try:
        return planner.plan(problem).trajectory.duration_s, None
    except ToolkitError as exc:
        return None, str(exc)


def plan_gaps(records: tuple[dict, ...], spec: ConstraintSpec,
              motion_end_s: float | None) -> tuple[PlanGap, ...]:
    """The gap of every successful replan that records its start state (see the module
    docstring); the last one also as played until ``motion_end_s``."""
    planner = ImprovedCtcPlanner()
    chosen = [r for r in records if r["succeeded"] and r["start_position_rad"]]
    gaps = []
    for i, record in enumerate(chosen):
        offline, error = offline_duration(record, spec, planner)
        last = i == len(chosen) - 1
        played = motion_end_s - record["time_s"] if last and motion_end_s is not None \
            else None
        # a retime keeps the whole reference: only its played remainder compares
        duration = None if record["plan_in_use"] == "retimed" else record["duration_s"]
        gaps.append(PlanGap(record["time_s"], record["plan_in_use"], duration, played,
                            offline, error))
    return tuple(gaps)


__all__ = ["PlanGap", "offline_duration", "plan_gaps"]
