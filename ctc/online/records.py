"""What goes into and comes out of the online planner each cycle: the measured state, the
setpoint, and the record of a replan."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ctc.online.config import OnlineStatus, PlanInUse, ReplanMethod, ReplanTrigger
from ctc.online.scaling_filter.config import FilterOutput


@dataclass(frozen=True)
class MeasuredState:
    """The arm's measured state: q (n,) [rad], qd (n,) [rad/s], qdd (n,) [rad/s^2] or None."""

    position_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray | None = None


@dataclass(frozen=True)
class ReplanRecord:
    """One replan: when, why, how, how long it took and what came out.

    ``time_s`` is when the new plan took over (its first setpoint; for a failed replan when
    the failure was seen), ``event_time_s`` when the target or the limits changed.
    ``latency_s`` is the wall time of computing the new reference (the prediction of the
    switch state, planner call or critical reference, the filter's set-up);
    ``duration_s`` the new reference's length in its own time; ``plan_in_use`` which plan
    the loop plays after it; ``start_*`` the state (n,) the new plan starts from and
    ``waypoints_rad`` (N, n) those it passes (for comparing it with an offline plan from
    the same state); ``ready_s`` the wall time from the start of the replan's computation
    to this plan being ready (a loop in real time can switch to it when ``ready_s`` is at
    most ``time_s - event_time_s``); ``error`` the reason when it failed.
    """

    time_s: float
    trigger: ReplanTrigger
    method: ReplanMethod
    planner: str
    succeeded: bool
    latency_s: float
    duration_s: float | None = None
    acceleration_limits_rad_s2: tuple[float, ...] = ()
    remaining_waypoints: int = 0
    error: str | None = None
    plan_in_use: PlanInUse = PlanInUse.RUNNING
    event_time_s: float | None = None
    start_position_rad: tuple[float, ...] = ()
    start_velocity_rad_s: tuple[float, ...] = ()
    start_acceleration_rad_s2: tuple[float, ...] = ()
    waypoints_rad: tuple[tuple[float, ...], ...] = ()
    ready_s: float | None = None

    def to_dict(self) -> dict:
        return {"time_s": self.time_s, "event_time_s": self.event_time_s,
                "trigger": self.trigger.value, "method": self.method.value,
                "planner": self.planner, "plan_in_use": self.plan_in_use.value,
                "succeeded": self.succeeded, "latency_s": self.latency_s,
                "duration_s": self.duration_s,
                "acceleration_limits_rad_s2": list(self.acceleration_limits_rad_s2),
                "remaining_waypoints": self.remaining_waypoints, "error": self.error,
                "start_position_rad": list(self.start_position_rad),
                "start_velocity_rad_s": list(self.start_velocity_rad_s),
                "start_acceleration_rad_s2": list(self.start_acceleration_rad_s2),
                "waypoints_rad": [list(w) for w in self.waypoints_rad],
                "ready_s": self.ready_s, "on_time_in_real_time": self.on_time}

    @property
    def on_time(self) -> bool | None:
        """Whether the plan was ready by its switch instant in wall time (a loop in real
        time could have switched to it then); None when unknown (a retime, no timing)."""
        if self.ready_s is None or self.event_time_s is None or self.ready_s != self.ready_s:
            return None
        return self.ready_s <= self.time_s - self.event_time_s + 1e-12


@dataclass(frozen=True)
class Setpoint:
    """The setpoint of one cycle: q (n,) [rad], qd [rad/s], qdd [rad/s^2] at ``time_s``.

    ``filter`` is the scaling filter's record of the cycle (None while holding);
    ``replan`` the replan made this cycle, if any; ``acceleration_limits_rad_s2`` the
    limits in use (n,).
    """

    time_s: float
    position_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray
    status: OnlineStatus
    acceleration_limits_rad_s2: np.ndarray
    filter: FilterOutput | None = None
    replan: ReplanRecord | None = None

    def to_dict(self) -> dict:
        return {"time_s": self.time_s, "position_rad": self.position_rad.tolist(),
                "velocity_rad_s": self.velocity_rad_s.tolist(),
                "acceleration_rad_s2": self.acceleration_rad_s2.tolist(),
                "status": self.status.value,
                "acceleration_limits_rad_s2": self.acceleration_limits_rad_s2.tolist(),
                "filter": None if self.filter is None else self.filter.to_dict(),
                "replan": None if self.replan is None else self.replan.to_dict()}

    def __repr__(self) -> str:
        extra = f", replan={self.replan.trigger.value}" if self.replan else ""
        scaling = f", filter={self.filter.status.value}" if self.filter else ""
        return f"Setpoint(t={self.time_s:.4f} s, status={self.status.value}{scaling}{extra})"
