"""How far the plan in use after each replan is from an offline improved plan from the
same state: the analysis of a finished run (never inside the loop).

For every successful replan that records its start state (the predicted setpoint at its
switch instant), the improved CTC with its default (offline) configuration plans from that
state (q, qd, qdd) through the same waypoints under the same limits; the gap is the
relative difference of the durations, ``duration / offline - 1``: of the new reference in
its own time and, for the last plan of the run, of the time it was actually played (the
filter may play a reference faster or slower than planned).

:func:`response_gaps` compares the whole answer to each event: from the commanded state
at the event (what a replanner without latency would plan from) the offline improved
plan's duration against the time the run took from the event to the end of the motion
(the cycles on the old plan before the switch and every plan in use after it included).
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
    return offline_from(np.array(record["start_position_rad"], dtype=float),
                        np.array(record["start_velocity_rad_s"], dtype=float),
                        np.array(record["start_acceleration_rad_s2"], dtype=float),
                        np.array(record["waypoints_rad"], dtype=float),
                        np.array(record["acceleration_limits_rad_s2"], dtype=float), spec,
                        planner)


def offline_from(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, waypoints_rad: np.ndarray,
                 limits_rad_s2: np.ndarray, spec: ConstraintSpec,
                 planner: ImprovedCtcPlanner) -> tuple[float | None, str | None]:
    """The offline improved plan's duration [s] from (q, qd, qdd) (each (n,)) through
    waypoints (N, n) under the rated accelerations ``limits_rad_s2``; (None, reason)
    when it cannot plan."""
    problem = PlanningProblem(
        Waypoints(np.vstack([q[None, :], waypoints_rad]), "replan start"),
        replace(spec, acceleration_max_rad_s2=limits_rad_s2),
        start_velocity_rad_s=qd, start_acceleration_rad_s2=qdd)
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


def response_gaps(records: tuple[dict, ...], spec: ConstraintSpec, time_s: np.ndarray,
                  q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                  motion_end_s: float | None) -> tuple[dict, ...]:
    """Per event answered by a plan: the offline improved plan from the commanded state
    (rows of ``q``, ``qd``, ``qdd`` (K, n) at ``time_s`` (K,)) at the event through the
    waypoints of the event's last plan, against the time from the event to
    ``motion_end_s``; ``gap_rel`` = taken / offline - 1."""
    planner = ImprovedCtcPlanner()
    last: dict[float, dict] = {}
    for r in records:
        if r["succeeded"] and r["trigger"] != "initial" and r["event_time_s"] is not None:
            last[r["event_time_s"]] = r
    out = []
    for event, record in sorted(last.items()):
        k = int(np.argmin(np.abs(time_s - event)))
        offline, error = offline_from(q[k], qd[k], qdd[k],
                                      np.array(record["waypoints_rad"], dtype=float),
                                      np.array(record["acceleration_limits_rad_s2"]),
                                      spec, planner)
        taken = None if motion_end_s is None else motion_end_s - event
        gap = taken / offline - 1.0 if taken is not None and offline else None
        out.append({"event_time_s": event, "offline_improved_s": offline, "taken_s": taken,
                    "gap_rel": gap, "error": error})
    return tuple(out)


__all__ = ["PlanGap", "offline_duration", "offline_from", "plan_gaps", "response_gaps"]
