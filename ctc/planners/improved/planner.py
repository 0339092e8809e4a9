"""The improved Critical Test Curve planner: Sec. 2.2 of the paper, every part.

1. **Dynamic limits** (Eq. 9): the acceleration limit falls with speed,
   qdd_i,max(t) = a_i,0 - k_i ||qd(t)||; the rated a_i,0 may come from the EKF estimate
   (:mod:`ctc.online.ekf`, Eq. 10-11) as a spec, with a covariance margin.
2. **Adaptive critical-curve search** (Eq. 12-13, :mod:`ctc.planners.improved.search`):
   QPSO searches the segment durations and the interior waypoint velocities of a C2
   quintic reference through the waypoints, minimising its critical duration under the
   dynamic critical function (:mod:`ctc.planners.improved.reference`); the classical
   heuristic is one of the seeds.
3. **Path-acceleration bounds** (Eq. 14, :mod:`ctc.planners.improved.grid_retiming`): the
   reference's path is re-timed time-optimally under r_lb(s, sdot) <= sddot <= r_ub(s, sdot)
   from velocity, derated acceleration and the arm's torque limits (Drake MultibodyPlant
   inverse dynamics with the payload), with no assumption that the bounds have opposite
   signs (:mod:`ctc.topp.retiming`).
4. **Smoothness** (:mod:`ctc.planners.improved.retimed`): the time law is averaged over a
   short window (:mod:`ctc.topp.smoothing`), so the joint accelerations are continuous;
   with a jerk limit the window is the one that keeps it
   (:mod:`ctc.planners.improved.jerk`). The result is composed into a C2 quintic
   trajectory that passes every waypoint and meets the boundary states exactly.
5. **Critical test** (:mod:`ctc.planners.improved.piece`): the finished trajectory is
   checked exactly (kinematic limits) and at every grid point (torque), and played at its
   critical scale, the factor at which the binding limit is just touched, or slower until
   its torque is certified at every instant (:mod:`ctc.planners.certified_torque`). If the check
   still fails the planner raises; it never returns a trajectory that breaks a limit.

The adaptive scaling filter of Fig. 2 / Eq. 15 (:mod:`ctc.online.scaling_filter.filter`)
time-scales this planner's output online when limits change while it runs.
"""

from __future__ import annotations

import time

from ctc.core.path import JointPath
from ctc.core.problem import PlanningProblem
from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import concatenate
from ctc.planners.base import Planner, PlannerKind, PlanOutput, PlanResult, PlanStatus
from ctc.planners.improved.boundary import boundary_on_stated_path
from ctc.planners.improved.config import ImprovedCtcConfig
from ctc.planners.improved.grid_retiming import GridRetimer
from ctc.planners.improved.path_range import keep_inside_range
from ctc.planners.improved.piece import PieceResult, plan_piece
from ctc.planners.improved.reference import ReferenceTask
from ctc.planners.improved.search import (
    ReferenceSeed,
    reference_pieces,
    search_reference,
    straight_candidate,
)
from ctc.planners.improved.straight import joint_jerk_bound_s
from ctc.topp.torque_rows import PathDynamicsCache
from ur5e.model import ModelCache, UR5eModel

Piece = tuple[JointPath, dict[str, float]]
# A straight line within this fraction of the joints' own jerk-limited optimum is taken
# without a search (Table 1's 4-decimal waypoints cost it 4e-4).
BOUND_SLACK = 1e-3


def _duration(parts: list[PieceResult]) -> float:
    """Total duration [s] of planned pieces."""
    return float(sum(p.trajectory.duration_s for p in parts))


class ImprovedCtcPlanner(Planner):
    """The improved CTC (Sec. 2.2 of the paper) with torque limits from the UR5e dynamics."""

    kind = PlannerKind.IMPROVED

    def __init__(self, config: ImprovedCtcConfig | None = None, *,
                 dynamics_cache: PathDynamicsCache | None = None) -> None:
        """``dynamics_cache`` keeps Drake's terms per path point across plans (e.g. a replan
        loop along a path that changes only in part); by default each plan starts afresh."""
        self.config = config or ImprovedCtcConfig()
        self._models = ModelCache()
        self._dynamics_cache = dynamics_cache

    def model_for(self, spec: ConstraintSpec) -> UR5eModel | None:
        """The arm with the spec's payload, built once per payload (None without torque)."""
        if spec.torque_max_Nm is None:
            return None
        return self._models.get(spec.payload_kg)

    def plan_from(self, problem: PlanningProblem, warm_start: ReferenceSeed | None,
                  ) -> PlanResult:
        """:meth:`plan` with the swarm seeded by ``warm_start`` (e.g. the running plan's
        durations and velocities through the problem's waypoints), the replanning hook."""
        start = time.perf_counter()
        output = self._solve_seeded(problem, warm_start)
        elapsed = time.perf_counter() - start
        trajectory = output.trajectory.with_metadata(planner=self.name)
        return PlanResult(self.name, PlanStatus.SUCCESS, trajectory, elapsed, output.details,
                          output.notes, output.path)

    def _solve(self, problem: PlanningProblem) -> PlanOutput:
        return self._solve_seeded(problem, None)

    def _solve_seeded(self, problem: PlanningProblem, warm_start: ReferenceSeed | None,
                      ) -> PlanOutput:
        q, merged = problem.distinct_waypoints()
        notes = [f"merged duplicate waypoint rows {list(merged)}"] if merged else []
        spec = problem.spec
        model = self.model_for(spec)
        retimer = GridRetimer(self.config, self.name, self._dynamics_cache)
        if problem.path is not None:
            pieces = [(problem.path, boundary_on_stated_path(problem.path, problem))]
            found: dict[str, object] = {"path": "stated"}
        else:
            task = ReferenceTask(q, problem.start_velocity_rad_s, problem.end_velocity_rad_s,
                                 problem.start_acceleration_rad_s2,
                                 problem.end_acceleration_rad_s2)
            pieces, found, parts, reversals = self._planned_pieces(task, spec, retimer, model,
                                                                   warm_start)
            notes += reversals
        if problem.path is not None:
            parts = [plan_piece(retimer, path, boundary, spec, model)
                     for path, boundary in pieces]
        details: dict[str, object] = {"grid_intervals": self.config.grid_intervals, **found}
        details.update({
            "raw_time_optimal_s": float(sum(p.raw_duration_s for p in parts)),
            "smoothing_window_s": [p.window_s for p in parts],
            "critical_scales": [p.scales for p in parts],
        })
        path = pieces[0][0] if len(pieces) == 1 else None
        return PlanOutput(concatenate([p.trajectory for p in parts]), details, tuple(notes),
                          path)

    def _planned_pieces(self, task: ReferenceTask, spec: ConstraintSpec,
                        retimer: GridRetimer, model: UR5eModel | None,
                        warm_start: ReferenceSeed | None = None,
                        ) -> tuple[list[Piece], dict[str, object], list[PieceResult],
                                   list[str]]:
        """The pieces of the path taken, its figures, the planned pieces and notes.

        With a jerk limit, waypoints in order on one straight line between rests are first
        planned on that line: its closed-form jerk-limited law is the line's optimum, which
        the search's jerk-free coarse retiming could not rank. When it reaches the slowest
        joint's own jerk-limited optimum (:func:`joint_jerk_bound_s`) no path is faster;
        otherwise (several waypoints) the searched path is planned too and the faster plan
        kept.
        """
        straight = straight_candidate(task) if spec.jerk_max_rad_s3 is not None else None
        line: tuple[list[Piece], dict[str, object], list[PieceResult], list[str]] | None = None
        if straight is not None and spec.jerk_max_rad_s3 is not None:
            pieces = reference_pieces(task, straight, retimer.memo)
            line = (pieces, {"path": f"reference ({straight.label})",
                             "segment_durations_s": straight.durations_s.tolist()},
                    [plan_piece(retimer, p, b, spec, model) for p, b in pieces], [])
            bound = joint_jerk_bound_s(task.waypoints_rad, spec, spec.jerk_max_rad_s3)
            # Between two waypoints at rest every reference is this line.
            if task.segments == 1 or _duration(line[2]) <= bound * (1.0 + BOUND_SLACK):
                return line
        pieces, found, notes = self._searched_pieces(task, spec, retimer, model,
                                                     warm_start)
        parts = [plan_piece(retimer, p, b, spec, model) for p, b in pieces]
        if line is not None and _duration(line[2]) <= _duration(parts):
            return line
        return pieces, found, parts, notes

    def _searched_pieces(self, task: ReferenceTask, spec: ConstraintSpec,
                         retimer: GridRetimer, model: UR5eModel | None,
                         warm_start: ReferenceSeed | None = None,
                         ) -> tuple[list[Piece], dict[str, object], list[str]]:
        """The searched reference's stop-free pieces (kept inside the position range), the
        search's figures, and a note when the reference stops at a reversal."""
        search = search_reference(task, spec, self.config, retimer, model, warm_start)
        searched = reference_pieces(task, search.chosen, retimer.memo)
        pieces = [kept for path, boundary in searched
                  for kept in keep_inside_range(path, boundary, spec, self.name, retimer.memo)]
        figures: dict[str, object] = {
            "path": (search.chosen.label if search.chosen.path is not None
                     else f"reference ({search.chosen.label})"),
            "reference_candidates": {
                c.label: {"critical_duration_s": c.critical_duration_s,
                          "coarse_retimed_s": c.retimed_duration_s,
                          "every_limit": c.torque_judged,
                          "fine_retimed_s": c.fine_duration_s}
                for c in search.candidates},
            "qpso_history_s": search.swarm.history.tolist(),
            "qpso_evaluations": search.swarm.evaluations,
            "segment_durations_s": search.chosen.durations_s.tolist(),
        }
        notes = []
        if [p[0] for p in pieces] != [p[0] for p in searched]:
            figures["range_repaired"] = True
            notes.append("the searched path left the position range; the offending joints' "
                         "waypoint slopes were limited so they approach the range ends "
                         "monotonically")
        if len(pieces) > 1:
            notes.append(f"the path reverses at {len(pieces) - 1} waypoint(s), where the "
                         "arm stops")
        return pieces, figures, notes
