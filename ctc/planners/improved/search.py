"""The improved CTC's reference search (Eq. 12-13): QPSO over durations and velocities.

The swarm searches the segment durations (as log-factors of the classical heuristic's, in
[-1, 1]) and the interior waypoint velocities (within the velocity limits) of a C2 quintic
reference, minimising its critical duration under the dynamic critical function (or the
path-time estimate, :class:`ReferenceObjective`). It is seeded with the classical heuristic
and with the cubic splines a toppra user would plan on (:mod:`ctc.planners.improved.
candidates`). The critical duration of a reference is only a proxy for how fast its path
can be traversed, so the swarm's best, its seeds, the splines' own paths and (for
waypoints on one line) the straight line are then compared on what counts: the
time-optimal retiming of each path under every limit of the spec (velocity, Eq. 9 derated
acceleration, torque with the arm model, position range) on the coarse selection grid.
The fastest wins, and the plan names it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ctc.core.path import JointPath, spline_path
from ctc.core.spec import ConstraintSpec
from ctc.errors import PlanningError
from ctc.planners.base import PlanStatus
from ctc.planners.heuristics import heuristic_velocities, static_limits
from ctc.planners.improved.candidates import spline_candidates, spline_seed
from ctc.planners.improved.config import ImprovedCtcConfig, ReferenceObjective
from ctc.planners.improved.grid_retiming import GridRetimer
from ctc.planners.improved.path_memo import PathMemo
from ctc.planners.improved.path_range import memo_leaves_range
from ctc.planners.improved.qpso import SwarmResult, minimize
from ctc.planners.improved.reference import (
    ReferenceTask,
    critical_durations,
    path_time_objective,
    reference_path,
    split_at_stops,
)
from ctc.planners.improved.straight import straight_reference
from ur5e.model import UR5eModel

Objective = Callable[[np.ndarray], np.ndarray]
STRAIGHT_LABEL = "straight line"
REST_BOUNDARY = {"start_speed": 0.0, "start_acceleration": 0.0, "end_speed": 0.0,
                 "end_acceleration": 0.0}


@dataclass(frozen=True)
class ReferenceCandidate:
    """One reference: its durations (M,) [s], interior velocities (M-1, n) [rad/s], figures."""

    label: str
    durations_s: np.ndarray
    interior_velocities_rad_s: np.ndarray
    critical_duration_s: float
    retimed_duration_s: float
    path: JointPath | None = None  # a spline's own path between rests (else the reference)
    torque_judged: bool = True  # False: the duration is kinematic only, a lower bound
    # a finalist's duration on the planning grid, every limit, smoothing included [s]
    fine_duration_s: float | None = None


@dataclass(frozen=True)
class ReferenceSeed:
    """A known reference to seed the swarm with (a warm start, e.g. the running plan):
    segment durations (M,) [s] and interior waypoint velocities (M-1, n) [rad/s] through
    the task's waypoints."""

    durations_s: np.ndarray
    interior_velocities_rad_s: np.ndarray
    label: str = "running plan"


@dataclass(frozen=True)
class ReferenceSearch:
    """The QPSO's outcome: the chosen reference, every candidate, the swarm record."""

    chosen: ReferenceCandidate
    candidates: tuple[ReferenceCandidate, ...]
    swarm: SwarmResult


@dataclass(frozen=True)
class SearchBox:
    """The swarm's box: duration log-factors (M,) in [-1, 1], then the interior velocities
    ((M-1) n,) within +-``velocity_bound_rad_s``, around the heuristic durations (M,) [s]."""

    task: ReferenceTask
    durations0_s: np.ndarray
    velocity_bound_rad_s: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def around(cls, task: ReferenceTask, durations0_s: np.ndarray,
               spec: ConstraintSpec) -> SearchBox:
        """The box around the heuristic durations (M,) [s], velocities within the spec's."""
        M = task.segments
        vmax = np.tile(spec.velocity_max_rad_s, max(M - 1, 0))
        lower = np.concatenate([np.full(M, -1.0), -vmax])
        upper = np.concatenate([np.full(M, 1.0), vmax])
        return cls(task, durations0_s, vmax, lower, upper)

    def decode(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Durations (P, M) [s] and all waypoint velocities (P, M+1, n) of particles X."""
        M, n = self.task.segments, self.task.joints
        durations = self.durations0_s[None, :] * np.exp(X[:, :M])
        velocities = np.empty((X.shape[0], M + 1, n))
        velocities[:, 0] = self.task.start_velocity_rad_s
        velocities[:, 1:M] = X[:, M:].reshape(X.shape[0], max(M - 1, 0), n)
        velocities[:, M] = self.task.end_velocity_rad_s
        return durations, velocities

    def encode(self, seed: ReferenceSeed) -> np.ndarray:
        """The swarm coordinates (D,) of a seed reference, clipped into the box; a seed of
        another task's shape raises :class:`PlanningError`."""
        M, n = self.task.segments, self.task.joints
        d = np.asarray(seed.durations_s, dtype=float)
        v = np.asarray(seed.interior_velocities_rad_s, dtype=float)
        if d.shape != (M,) or v.shape != (max(M - 1, 0), n) or not np.all(d > 0.0):
            raise PlanningError(f"the warm start ({seed.label}) has durations {d.shape} and "
                                f"velocities {v.shape}, the task {M} segments of {n} joints",
                                planner="improved", status=PlanStatus.INVALID_INPUT,
                                details={"segments": M})
        x = np.concatenate([np.log(d / self.durations0_s), v.reshape(-1)])
        return np.clip(x, self.lower, self.upper)


def search_reference(task: ReferenceTask, spec: ConstraintSpec, config: ImprovedCtcConfig,
                     retimer: GridRetimer, model: UR5eModel | None = None,
                     warm_start: ReferenceSeed | None = None) -> ReferenceSearch:
    """QPSO over segment durations and interior waypoint velocities (Eq. 12-13).

    Returns the candidate (the swarm's best, a seed, a spline's own path or the straight
    line) whose path retimes fastest on the coarse selection grid under every limit of
    ``spec`` (torque with ``model``). ``warm_start`` (e.g. the running plan's durations and
    velocities) is the first seed, so the result is never slower on that grid.
    """
    durations0, velocities0 = heuristic_reference(task, spec)
    box = SearchBox.around(task, durations0, spec)
    objective = _objective(box, spec, config)
    # With a jerk limit the planner plans the straight line on its own (its exact law),
    # so here it would only stand for a windowed retiming of itself.
    straight = straight_candidate(task) if spec.jerk_max_rad_s3 is None else None
    # Through waypoints on one line every spline is that line: the straight one stands for all.
    splines = spline_candidates(task.waypoints_rad, spec) \
        if at_rest(task) and straight is None else ()
    seeds = {"classical heuristic": np.concatenate([np.zeros(task.segments),
                                                    velocities0[1:-1].reshape(-1)])}
    for c in splines:
        seeds[f"{c.label} (seed)"] = _seed_coordinates(c.spline, durations0, box)
    if not splines:
        seeds["cubic spline"] = _spline_seed(task, durations0, box.velocity_bound_rad_s)
    if warm_start is not None:
        seeds = {warm_start.label: box.encode(warm_start), **seeds}
    result = minimize(objective, box.lower, box.upper, config.swarm,
                      seeds=np.array(list(seeds.values())))

    def judge(path: JointPath | None, d: np.ndarray, v: np.ndarray) -> float:
        # Kinematic limits first: the torque rows are added only for the contenders.
        if path is not None:
            return path_duration(retimer, path, REST_BOUNDARY, spec, None)
        return coarse_duration(retimer, task, d, v, spec, None)

    # The spline seeds are judged on their own exact paths below, not as references.
    judged = {k: x for k, x in seeds.items() if not k.endswith("(seed)")}
    candidates = list(_candidates({"qpso": result.best_x, **judged}, box, objective, judge))
    for c in splines:
        d, v = spline_seed(c.spline, float(durations0.sum()))
        candidates.append(ReferenceCandidate(c.label, d, v, float("nan"),
                                             judge(c.path, d, v), c.path))
    if straight is not None:
        candidates.append(replace(straight, retimed_duration_s=judge(
            None, straight.durations_s, straight.interior_velocities_rad_s)))
    candidates = _with_torque(candidates, model, lambda c: judge_with_torque(
        retimer, task, c, spec, model))
    # Waypoints on one line: the straight line is the path; no second look is needed.
    slack = config.finalist_slack if straight is None else 0.0
    candidates = _finalists_judged(candidates, slack, lambda c: fine_duration(
        retimer, task, c, spec, model))
    return ReferenceSearch(min(candidates, key=_rank), tuple(candidates), result)


def _rank(candidate: ReferenceCandidate) -> tuple[float, float]:
    """Finalists by their planning-grid duration first, then everyone by the coarse one."""
    fine = candidate.fine_duration_s
    return (float("inf") if fine is None else fine, candidate.retimed_duration_s)


def _finalists_judged(candidates: list[ReferenceCandidate], slack: float,
                      fine: Callable[[ReferenceCandidate], float]
                      ) -> list[ReferenceCandidate]:
    """The candidates, those within ``slack`` of the best coarse duration (the finalists)
    with their duration on the planning grid.

    The coarse selection grid's error differs from path to path (a few percent on a path
    that bends at speed), so near-ties on it are settled on the grid the plan is made on.
    """
    best = min(c.retimed_duration_s for c in candidates)
    within = [c.retimed_duration_s <= best * (1.0 + slack) for c in candidates]
    # one finalist (or only copies of one reference) is the choice without a second look
    distinct = [c for c, w in zip(candidates, within) if w]
    if slack <= 0.0 or not np.isfinite(best) or all(_same(distinct[0], c) for c in distinct):
        return candidates
    out: list[ReferenceCandidate] = []
    for c, finalist in zip(candidates, within):
        if finalist:
            # a seed the swarm did not improve on is the same reference: judged once
            same = next((d for d in out if d.fine_duration_s is not None and _same(c, d)), None)
            c = replace(c, fine_duration_s=fine(c) if same is None else same.fine_duration_s)
        out.append(c)
    return out


def _same(a: ReferenceCandidate, b: ReferenceCandidate) -> bool:
    """Whether two candidates are the same reference (or the same spline path)."""
    if a.path is not None or b.path is not None:
        return a.path is b.path
    return bool(np.array_equal(a.durations_s, b.durations_s)
                and np.array_equal(a.interior_velocities_rad_s, b.interior_velocities_rad_s))


def fine_duration(retimer: GridRetimer, task: ReferenceTask, candidate: ReferenceCandidate,
                  spec: ConstraintSpec, model: UR5eModel | None) -> float:
    """A candidate's time-optimal duration [s] on the planning grid under every limit
    (torque with ``model``), plus the smoothing window each of its pieces between stops
    adds (the averaged law of a piece lasts one window longer)."""
    intervals = retimer.config.grid_intervals
    window = retimer.config.smoothing_window_s
    if candidate.path is not None:
        return path_duration(retimer, candidate.path, REST_BOUNDARY, spec, model,
                             intervals) + window
    pieces = split_at_stops(task, candidate.durations_s, candidate.interior_velocities_rad_s)
    return coarse_duration(retimer, task, candidate.durations_s,
                           candidate.interior_velocities_rad_s, spec, model,
                           intervals) + window * len(pieces)


def judge_with_torque(retimer: GridRetimer, task: ReferenceTask, candidate: ReferenceCandidate,
                      spec: ConstraintSpec, model: UR5eModel | None) -> float:
    """A candidate's coarse duration [s] under every limit, torque included (with
    ``model``)."""
    if candidate.path is not None:
        return path_duration(retimer, candidate.path, REST_BOUNDARY, spec, model)
    return coarse_duration(retimer, task, candidate.durations_s,
                           candidate.interior_velocities_rad_s, spec, model)


def _with_torque(candidates: list[ReferenceCandidate], model: UR5eModel | None,
                 with_torque: Callable[[ReferenceCandidate], float],
                 ) -> list[ReferenceCandidate]:
    """The candidates with torque-inclusive durations, by branch and bound.

    A limit more can only lengthen the time-optimal motion on the same grid, so the
    kinematic duration bounds the full one from below: candidates are taken in kinematic
    order and re-judged with torque until the next one's kinematic duration already
    reaches the best full duration. The others keep their kinematic duration, marked
    ``torque_judged=False`` (none of them can win).
    """
    if model is None:
        return candidates
    best = float("inf")
    out = list(candidates)
    for i in sorted(range(len(out)), key=lambda k: out[k].retimed_duration_s):
        if not out[i].retimed_duration_s < best:
            out[i] = replace(out[i], torque_judged=False)
            continue
        full = with_torque(out[i])
        out[i] = replace(out[i], retimed_duration_s=full)
        best = min(best, full)
    return out


def _objective(box: SearchBox, spec: ConstraintSpec, config: ImprovedCtcConfig) -> Objective:
    """The swarm's objective (P,) of particles X (P, D), as ``config.objective`` says."""
    if config.objective is ReferenceObjective.PATH_TIME:
        estimates = path_time_objective(box.task, spec, config.samples_per_segment)

        def path_time(X: np.ndarray) -> np.ndarray:
            return estimates(*box.decode(X))

        return path_time

    def critical(X: np.ndarray) -> np.ndarray:
        durations, velocities = box.decode(X)
        return critical_durations(box.task, durations, velocities, spec,
                                  config.samples_per_segment)

    return critical


def _candidates(labelled: dict[str, np.ndarray], box: SearchBox, objective: Objective,
                retimed_duration: Callable[[JointPath | None, np.ndarray, np.ndarray], float],
                ) -> tuple[ReferenceCandidate, ...]:
    """Each labelled point as a candidate; a point equal to an earlier one is not retimed again."""
    candidates: list[ReferenceCandidate] = []
    for label, x in labelled.items():
        x = np.clip(x, box.lower, box.upper)
        durations, velocities = box.decode(x[None])
        critical = float(objective(x[None])[0])
        same = [c for c, y in zip(candidates, labelled.values()) if np.array_equal(
            np.clip(y, box.lower, box.upper), x)]
        retimed = same[0].retimed_duration_s if same else retimed_duration(
            None, durations[0], velocities[0, 1:-1])
        candidates.append(ReferenceCandidate(label, durations[0], velocities[0, 1:-1],
                                             critical, retimed))
    return tuple(candidates)


def coarse_duration(retimer: GridRetimer, task: ReferenceTask, durations: np.ndarray,
                    interior_velocities: np.ndarray, spec: ConstraintSpec,
                    model: UR5eModel | None = None, intervals: int | None = None) -> float:
    """Time-optimal duration of a reference's path on the coarse grid (``intervals``, by
    default the selection grid), every limit of ``spec`` (torque with ``model``);
    infinite when a piece leaves the position range or cannot be retimed."""
    total = 0.0
    for sub, d, v in split_at_stops(task, durations, interior_velocities):
        path, boundary = memo_reference_path(sub, d, v, retimer.memo)
        total += path_duration(retimer, path, boundary, spec, model, intervals)
    return total


def memo_reference_path(task: ReferenceTask, durations: np.ndarray,
                        interior_velocities: np.ndarray, memo: PathMemo | None,
                        ) -> tuple[JointPath, dict[str, float]]:
    """:func:`reference_path`, built once per plan for the same numbers (a candidate is
    judged under the kinematic limits, again with torque, and the winner planned): looked
    up in ``memo`` by the bytes of the task, durations (M,) [s] and velocities (M-1, n)."""
    if memo is None:
        return reference_path(task, durations, interior_velocities)
    numbers = (task.waypoints_rad, task.start_velocity_rad_s, task.end_velocity_rad_s,
               task.start_acceleration_rad_s2, task.end_acceleration_rad_s2, durations,
               interior_velocities)
    key = (*(np.ascontiguousarray(x, dtype=float).tobytes() for x in numbers),
           np.shape(task.waypoints_rad), np.shape(interior_velocities))
    path, boundary = memo.keyed("reference", key, lambda: reference_path(
        task, durations, interior_velocities))
    return path, dict(boundary)  # the caller's own boundary, the path is immutable


def path_duration(retimer: GridRetimer, path: JointPath, boundary: dict[str, float],
                  spec: ConstraintSpec, model: UR5eModel | None,
                  intervals: int | None = None) -> float:
    """Time-optimal duration [s] of one path on the coarse grid (``intervals``, by default
    the selection grid) under every limit (inf when it leaves the position range or
    cannot be retimed)."""
    if memo_leaves_range(path, spec, retimer.memo):
        return float("inf")
    try:
        prepared = retimer.prepare(path, boundary, spec, model, 1e-9,
                                   intervals or retimer.config.selection_grid_intervals)
        return retimer.solve(prepared).duration_s
    except PlanningError:
        return float("inf")


def heuristic_reference(task: ReferenceTask, spec: ConstraintSpec,
                        ) -> tuple[np.ndarray, np.ndarray]:
    """The classical seed: per-segment rest-to-rest minimum times, heuristic velocities.

    Each duration is the slowest joint's bang-bang (or trapezoidal) time under the
    static limits; the waypoint velocities are the classical mean of the neighbouring
    slopes (zero on a reversal). It seeds the swarm and sets its duration scale.
    """
    limits = static_limits(spec)
    dq = np.abs(np.diff(task.waypoints_rad, axis=0))
    v, a = limits.velocity_rad_s, limits.acceleration_rad_s2
    bang = 2.0 * np.sqrt(dq / a)
    trapezoid = dq / v + v / a
    durations = np.max(np.where(dq * a <= v * v, bang, trapezoid), axis=1)
    durations = np.maximum(durations, 1e-6)
    velocities = heuristic_velocities(task.waypoints_rad, durations,
                                      task.start_velocity_rad_s, task.end_velocity_rad_s)
    return durations, velocities


def reference_pieces(task: ReferenceTask, candidate: ReferenceCandidate,
                     memo: PathMemo | None = None,
                     ) -> list[tuple[JointPath, dict[str, float]]]:
    """The reference's path, split where it stops (a reversal), each with its boundary;
    a spline candidate's own path as one piece between rests (paths judged before are
    taken from ``memo``)."""
    if candidate.path is not None:
        return [(candidate.path, dict(REST_BOUNDARY))]
    return [memo_reference_path(sub, durations, velocities, memo)
            for sub, durations, velocities in split_at_stops(
                task, candidate.durations_s, candidate.interior_velocities_rad_s)]


def at_rest(task: ReferenceTask) -> bool:
    """Whether the task starts and ends at rest (zero velocity and acceleration)."""
    return not any(np.any(x) for x in (
        task.start_velocity_rad_s, task.end_velocity_rad_s, task.start_acceleration_rad_s2,
        task.end_acceleration_rad_s2))


def straight_candidate(task: ReferenceTask) -> ReferenceCandidate | None:
    """The straight-line reference between rests through waypoints in order on one line
    (:func:`straight_reference`); None when the task moves at an end or they are not."""
    straight = straight_reference(task.waypoints_rad) if at_rest(task) else None
    if straight is None:
        return None
    nan = float("nan")
    return ReferenceCandidate(STRAIGHT_LABEL, straight[0], straight[1], nan, nan)


def _seed_coordinates(spline: JointPath, durations0: np.ndarray, box: SearchBox
                      ) -> np.ndarray:
    """Swarm coordinates (D,) of a spline timed uniformly over the heuristic's total."""
    durations, velocities = spline_seed(spline, float(durations0.sum()))
    x = np.concatenate([np.log(durations / durations0), velocities.reshape(-1)])
    return np.clip(x, box.lower, box.upper)


def _spline_seed(task: ReferenceTask, durations0: np.ndarray, vmax: np.ndarray) -> np.ndarray:
    """Swarm coordinates of the not-a-knot cubic spline through the waypoints at uniform
    knots (the path toppra is usually given), timed over the heuristic's total duration."""
    M = task.segments
    total = float(durations0.sum())
    uniform = np.full(M, total / M)
    path = spline_path(task.waypoints_rad)
    slopes = path.evaluate(path.waypoint_s[1:-1], 1) / total  # rad per second
    inner = np.clip(slopes.reshape(-1), -vmax, vmax)
    return np.concatenate([np.clip(np.log(uniform / durations0), -1.0, 1.0), inner])
