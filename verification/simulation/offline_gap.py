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

A retime keeps the running reference's path and changes only its time law, so its offline
counterpart is the improved CTC along that same path (the reference from the filter's
reference time on, :func:`remaining_path`) from the same state: a plan through the same
waypoints on a new path is another problem, and from a state the filter follows along its
path it may not even exist (a new path bends differently at a start that moves fast under
limits that just fell).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ctc.core import polynomial
from ctc.core.path import JointPath
from ctc.core.problem import PlanningProblem
from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from ctc.core.waypoints import Waypoints
from ctc.planners.improved.planner import ImprovedCtcPlanner
from ur5e.errors import ToolkitError
from verification.simulation.record import CycleRecord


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


def offline_duration(record: dict, spec: ConstraintSpec, planner: ImprovedCtcPlanner,
                     path: JointPath | None = None) -> tuple[float | None, str | None]:
    """The offline improved plan's duration [s] from a replan record's start state through
    its waypoints under its limits (along ``path`` when given); (None, reason) when it
    cannot plan."""
    return offline_from(np.array(record["start_position_rad"], dtype=float),
                        np.array(record["start_velocity_rad_s"], dtype=float),
                        np.array(record["start_acceleration_rad_s2"], dtype=float),
                        np.array(record["waypoints_rad"], dtype=float),
                        np.array(record["acceleration_limits_rad_s2"], dtype=float), spec,
                        planner, path)


def offline_from(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, waypoints_rad: np.ndarray,
                 limits_rad_s2: np.ndarray, spec: ConstraintSpec,
                 planner: ImprovedCtcPlanner, path: JointPath | None = None,
                 ) -> tuple[float | None, str | None]:
    """The offline improved plan's duration [s] from (q, qd, qdd) (each (n,)) through
    waypoints (N, n) under the rated accelerations ``limits_rad_s2``, along ``path`` when
    given (its waypoints are then the path's own, at its breaks); (None, reason) when it
    cannot plan."""
    rows = np.vstack([q[None, :], waypoints_rad]) if path is None \
        else path.evaluate(path.breaks)
    problem = PlanningProblem(
        Waypoints(rows, "replan start"),
        replace(spec, acceleration_max_rad_s2=limits_rad_s2),
        start_velocity_rad_s=qd, start_acceleration_rad_s2=qdd, path=path)
    try:
        return planner.plan(problem).trajectory.duration_s, None
    except ToolkitError as exc:
        return None, str(exc)


def remaining_path(reference: JointTrajectory, sigma_s: float) -> JointPath:
    """The reference's path from its time ``sigma_s`` on, the path coordinate its own time
    (the segment holding sigma re-expanded about it), passing its breaks as waypoints.

    The reference ends at rest, where its tangent in its own time vanishes; as the
    improved CTC's own paths do there, the last segment is the quintic Hermite from its
    start (q, q', q'') to the goal with the chord's direction and average speed as the
    end tangent and no curvature (the same end point, a regular parameterisation).
    """
    breaks = reference.breaks_s
    i = int(np.clip(np.searchsorted(breaks, sigma_s, side="right") - 1, 0, breaks.size - 2))
    if breaks[i + 1] - sigma_s <= 1e-9 and i + 1 < breaks.size - 1:
        i += 1  # sigma at (a hair before) a break: start with the next segment
    c = np.array(reference.coefficients[i:], dtype=float)
    c[0] = _shifted(c[0], sigma_s - breaks[i])
    cut = np.concatenate([[sigma_s], breaks[i + 1:]])
    h = float(cut[-1] - cut[-2])
    start = [reference.evaluate(np.array([cut[-2]]), k)[0] for k in range(3)]
    goal = reference.position(np.array([cut[-1]]))[0]
    zero = np.zeros_like(goal)
    c[-1] = polynomial.quintic_hermite(np.array([h]), start[0][None], start[1][None],
                                       start[2][None], goal[None], ((goal - start[0]) / h)[None],
                                       zero[None])[0]
    return JointPath(cut, c, cut)


def retime_paths(records: tuple[dict, ...], rec: CycleRecord) -> dict[float, JointPath]:
    """For every successful retime, its switch time and its event time [s] -> the running
    reference's path from the filter's reference time at that cycle on."""
    t = np.asarray(rec.t, dtype=float)
    out: dict[float, JointPath] = {}
    for r in records:
        if not (r["succeeded"] and r["plan_in_use"] == "retimed"):
            continue
        for when in (r["time_s"], r["event_time_s"]):
            if when is None or t.size == 0:
                continue
            k = int(np.argmin(np.abs(t - when)))
            reference = rec.references[rec.reference_index[k]][0]
            out[when] = remaining_path(reference, float(rec.sigma[k]))
    return out


def _shifted(c: np.ndarray, x0: float) -> np.ndarray:
    """Ascending coefficients (K+1, n) of p(x0 + x) for p with coefficients c (Taylor)."""
    from math import comb

    K1 = c.shape[0]
    out = np.zeros_like(c)
    for k in range(K1):
        for j in range(k, K1):
            out[k] += comb(j, k) * x0 ** (j - k) * c[j]
    return out


def plan_gaps(records: tuple[dict, ...], spec: ConstraintSpec,
              motion_end_s: float | None,
              paths: dict[float, JointPath] | None = None) -> tuple[PlanGap, ...]:
    """The gap of every successful replan that records its start state (see the module
    docstring); the last one also as played until ``motion_end_s``. ``paths`` maps a
    retime's switch time [s] to the running path from its state (:func:`remaining_path`):
    its offline plan follows that path."""
    planner = ImprovedCtcPlanner()
    chosen = [r for r in records if r["succeeded"] and r["start_position_rad"]]
    gaps = []
    for i, record in enumerate(chosen):
        path = (paths or {}).get(record["time_s"]) if record["plan_in_use"] == "retimed" \
            else None
        offline, error = offline_duration(record, spec, planner, path)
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
                  motion_end_s: float | None,
                  paths: dict[float, JointPath] | None = None) -> tuple[dict, ...]:
    """Per event answered by a plan: the offline improved plan from the commanded state
    (rows of ``q``, ``qd``, ``qdd`` (K, n) at ``time_s`` (K,)) at the event through the
    waypoints of the event's last plan, against the time from the event to
    ``motion_end_s``; ``gap_rel`` = taken / offline - 1. ``paths`` maps an event answered
    by a retime [s] to the running path from the event's state: the offline plan follows
    it."""
    planner = ImprovedCtcPlanner()
    last: dict[float, dict] = {}
    for r in records:
        if r["succeeded"] and r["trigger"] != "initial" and r["event_time_s"] is not None:
            last[r["event_time_s"]] = r
    out = []
    for event, record in sorted(last.items()):
        k = int(np.argmin(np.abs(time_s - event)))
        path = (paths or {}).get(event) if record["plan_in_use"] == "retimed" else None
        offline, error = offline_from(q[k], qd[k], qdd[k],
                                      np.array(record["waypoints_rad"], dtype=float),
                                      np.array(record["acceleration_limits_rad_s2"]),
                                      spec, planner, path)
        taken = None if motion_end_s is None else motion_end_s - event
        gap = taken / offline - 1.0 if taken is not None and offline else None
        out.append({"event_time_s": event, "offline_improved_s": offline, "taken_s": taken,
                    "gap_rel": gap, "error": error})
    return tuple(out)


__all__ = ["PlanGap", "offline_duration", "offline_from", "plan_gaps", "remaining_path",
           "response_gaps", "retime_paths"]
