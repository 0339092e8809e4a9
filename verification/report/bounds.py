"""A planner-independent lower bound on the duration of a rest-to-rest motion.

Any trajectory that starts and ends at rest and passes the waypoints in order must, on each
joint, cover every monotone run of that joint's waypoint values (a run ends where the joint
reverses, and a joint that reverses is at rest at its turning point). A single joint covering
a distance D from rest to rest within |qd| <= v and |qdd| <= a needs at least

    T(D) = 2 sqrt(D / a)        when D <= v^2 / a  (bang-bang, peak sqrt(D a) <= v)
    T(D) = D / v + v / a        otherwise          (trapezoid, cruising at v)

so the longest joint's sum of T over its runs bounds every planner from below. Only the
static velocity and rated acceleration limits enter: the Eq. 9 derating, torque and jerk
limits can only lengthen a motion, so the bound stays valid (and gets looser) under them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ctc.problem import PlanningProblem


@dataclass(frozen=True)
class RestToRestBound:
    """The bound [s], the joint (0-based) that sets it and how that joint's profile looks.

    ``distance_rad`` the total distance of that joint's runs; ``peak_velocity_rad_s`` the
    peak of its fastest run's minimum-time profile; ``cruises`` True when that run reaches
    the velocity limit (a trapezoid, not a pure bang-bang); ``binding_joints`` every joint
    (0-based) whose own bound equals the largest one to 1e-12 s.
    """

    duration_s: float
    joint: int
    joint_name: str
    binding_joints: tuple[int, ...]
    distance_rad: float
    peak_velocity_rad_s: float
    cruises: bool
    velocity_limit_rad_s: float
    acceleration_limit_rad_s2: float

    def __repr__(self) -> str:
        shape = "trapezoid" if self.cruises else "bang-bang"
        return (f"RestToRestBound({self.duration_s:.6f} s, {self.joint_name}: "
                f"{self.distance_rad:.4f} rad, {shape}, peak {self.peak_velocity_rad_s:.4f} "
                "rad/s)")


def single_joint_time_s(distance_rad: float, velocity_max: float, acceleration_max: float,
                        ) -> tuple[float, float, bool]:
    """Minimum rest-to-rest time [s] over ``distance_rad``, its peak velocity, and whether
    it cruises at ``velocity_max``."""
    d = abs(float(distance_rad))
    if d == 0.0:
        return 0.0, 0.0, False
    if d <= velocity_max**2 / acceleration_max:
        return 2.0 * math.sqrt(d / acceleration_max), math.sqrt(d * acceleration_max), False
    return d / velocity_max + velocity_max / acceleration_max, velocity_max, True


def monotone_runs_rad(values_rad: np.ndarray) -> list[float]:
    """Distances of the monotone runs of one joint's waypoint values (N,) [rad]."""
    steps = np.diff(np.asarray(values_rad, dtype=float))
    steps = steps[steps != 0.0]
    runs: list[float] = []
    for step in steps:
        if runs and math.copysign(1.0, step) == math.copysign(1.0, runs[-1]):
            runs[-1] += step
        else:
            runs.append(float(step))
    return [abs(r) for r in runs]


def rest_to_rest_lower_bound(problem: PlanningProblem) -> RestToRestBound | None:
    """The bound for ``problem``, or None when it does not start and end at rest."""
    if not (problem.starts_at_rest and problem.ends_at_rest):
        return None
    spec = problem.spec
    q = problem.waypoints.positions_rad
    per_joint = []
    for j in range(q.shape[1]):
        v, a = float(spec.velocity_max_rad_s[j]), float(spec.acceleration_max_rad_s2[j])
        runs = monotone_runs_rad(q[:, j])
        profiles = [single_joint_time_s(d, v, a) for d in runs]
        per_joint.append((sum(p[0] for p in profiles), runs, profiles, v, a))
    totals = np.array([p[0] for p in per_joint])
    j = int(np.argmax(totals))
    total, runs, profiles, v, a = per_joint[j]
    fastest = max(profiles, key=lambda p: p[1], default=(0.0, 0.0, False))
    binding = tuple(int(k) for k in np.flatnonzero(totals >= totals[j] - 1e-12))
    return RestToRestBound(float(total), j, spec.joint_names[j], binding, float(sum(runs)),
                           fastest[1], fastest[2], v, a)
