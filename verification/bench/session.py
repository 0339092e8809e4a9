"""One ``ctc bench`` run's planners, robot models and load record, and what it measures on a
problem: every planner and applicable peer, timed, verified and bounded."""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Mapping

import numpy as np

from ctc.core.problem import PlanningProblem
from ctc.core.samples import TrajectorySamples
from ctc.core.trajectory import JointTrajectory
from ctc.planners.base import Planner, PlannerKind, PlanResult
from ctc.planners.baselines.spline_choice import fastest_in_range, user_spline_candidates
from ctc.planners.baselines.toppra import ToppraConfig
from ctc.planners.registry import make_planner
from ur5e.errors import ToolkitError
from verification.analysis.lower_bound import problem_lower_bound
from verification.bench.config import (
    PLANNER_KINDS,
    RUCKIG,
    TOPPRA_NATIVE,
    TOPPRA_NATIVE_GRID_POINTS,
    TOPPRA_USER,
    TOPPRA_USER_GRID_INTERVALS,
    BenchConfig,
)
from verification.bench.peers import (
    PeerOutcome,
    ruckig_import_error,
    ruckig_not_applicable,
    ruckig_plan,
    toppra_native_not_applicable,
    toppra_native_plan,
)
from verification.bench.problems import BenchProblem
from verification.bench.records import PlannerRun, ProblemRecord
from verification.bench.timing import TimingStats, attempt, time_planners
from verification.errors import PeerError
from verification.suite import verify

PATH_FOLLOWER_NAMES = frozenset({PlannerKind.DRAKE.value, PlannerKind.TOPPRA.value})


class BenchSession:
    """One benchmark run's planners, robot models and load record (not shared)."""

    def __init__(self, config: BenchConfig, progress: Callable[[str], None] | None) -> None:
        self.config = config
        self.planners = {k.value: make_planner(k) for k in PLANNER_KINDS}
        self.toppra_user = make_planner(
            PlannerKind.TOPPRA, ToppraConfig(grid_intervals=TOPPRA_USER_GRID_INTERVALS))
        self._models: dict[float, object] = {}
        self._progress = progress
        self._start = time.perf_counter()
        self.load_average: dict[str, tuple[float, float, float]] = {}
        self.ruckig_error = ruckig_import_error()

    def section(self, name: str) -> None:
        self.load_average[name] = os.getloadavg()
        self.say(f"{name} (load average {self.load_average[name][0]:.2f})")

    def say(self, message: str) -> None:
        if self._progress is not None:
            self._progress(f"[{time.perf_counter() - self._start:6.1f} s] {message}")

    def elapsed_s(self) -> float:
        return time.perf_counter() - self._start

    def model(self, payload_kg: float) -> object:
        if payload_kg not in self._models:
            from ur5e.model import load_model

            self._models[payload_kg] = load_model(payload_kg)
        return self._models[payload_kg]

    def verdict(self, subject: JointTrajectory | TrajectorySamples, problem: PlanningProblem,
                waypoints: np.ndarray | None = None) -> dict[str, object]:
        """The verification suite's verdict in brief (every check, the spec's torque too)."""
        spec = problem.spec
        model = self.model(spec.payload_kg) if spec.torque_max_Nm is not None else None
        try:
            report = verify(subject, spec, model=model,
                            waypoints=problem.waypoints if waypoints is None else waypoints,
                            require_rest=problem.starts_at_rest and problem.ends_at_rest)
        except ToolkitError as exc:
            return {"passed": False, "error": str(exc)}
        worst = report.worst_violation
        return {"passed": report.passed, "violations": len(report.violations),
                "failed_checks": sorted({r.check for r in report.violations}),
                "worst": None if worst is None else {
                    "check": worst.check, "subject": worst.subject,
                    "value": worst.worst_value, "limit": worst.limit, "unit": worst.unit,
                    "margin": worst.margin, "time_s": worst.time_s},
                "utilisation": report.utilisation()}


def planner_runs(session: BenchSession, problem: PlanningProblem,
                 planners: Mapping[str, Planner], repeats: int, verified: bool
                 ) -> list[PlannerRun]:
    """Each of ``planners`` on ``problem``, timed (and verified when ``verified``)."""
    runs = []
    for name, (result, status, error, times) in time_planners(problem, planners,
                                                              repeats).items():
        if result is None:
            runs.append(PlannerRun(name, status, error=error))
            continue
        details = {"segments": result.trajectory.num_segments,
                   "grid_intervals": result.details.get("grid_intervals"),
                   "notes": list(result.notes)}
        runs.append(PlannerRun(name, status, result.trajectory.duration_s,
                               TimingStats(tuple(times)) if times else None,
                               session.verdict(result.trajectory, problem) if verified
                               else None, error, details))
    return runs


def _peer_run(session: BenchSession, name: str, plan: Callable[[], PeerOutcome],
              problem: PlanningProblem, waypoints: np.ndarray | None) -> PlannerRun:
    try:
        outcome = plan()
    except PeerError as exc:
        return PlannerRun(name, "failed", error=str(exc))
    return PlannerRun(name, "success", outcome.duration_s, TimingStats(outcome.times_s),
                      session.verdict(outcome.samples, problem, waypoints), None,
                      outcome.details)


def peer_runs(session: BenchSession, problem: PlanningProblem, repeats: int
              ) -> list[PlannerRun]:
    """toppra's own configuration and ruckig on ``problem``, where each applies."""
    runs = []
    if toppra_native_not_applicable(problem) is None:
        runs.append(_peer_run(session, TOPPRA_NATIVE, lambda: toppra_native_plan(
            problem, TOPPRA_NATIVE_GRID_POINTS, repeats), problem, None))
    if session.ruckig_error is None and ruckig_not_applicable(problem) is None:
        ends = problem.waypoints.positions_rad[[0, -1]]
        runs.append(_peer_run(session, RUCKIG, lambda: ruckig_plan(
            problem, session.config.ruckig_repeats), problem, ends))
    return runs


def _planned_duration(outcome: tuple[PlanResult | None, str, str | None]) -> float | None:
    return None if outcome[0] is None else outcome[0].trajectory.duration_s


def user_spline_choice(session: BenchSession, problem: PlanningProblem
                       ) -> tuple[PlanningProblem, PlannerRun, dict[str, object]]:
    """The shortest user spline inside the range, chosen by toppra as a user runs it
    (:data:`TOPPRA_USER`: each in-range spline planned once): the problem on that spline,
    toppra's verified run on it (untimed) and what the choice says (which spline, inside
    or not, every spline's duration; with none inside, the shortest of all, said so)."""
    planner = session.toppra_user
    choice = fastest_in_range(user_spline_candidates(problem),
                              lambda c: attempt(planner, c.problem), _planned_duration)
    said = {**choice.summary(_planned_duration), "description": choice.describe()}
    result, status, error = choice.outcome
    if result is None:
        return choice.candidate.problem, PlannerRun(TOPPRA_USER, status, error=error,
                                                    details={"spline_choice": said}), said
    run = PlannerRun(TOPPRA_USER, status, result.trajectory.duration_s, None,
                     session.verdict(result.trajectory, problem), None,
                     {"spline_choice": said, "grid_intervals": TOPPRA_USER_GRID_INTERVALS})
    return choice.candidate.problem, run, said


def run_problem(session: BenchSession, bench_problem: BenchProblem, repeats: int
                ) -> ProblemRecord:
    """Every planner and applicable peer on one problem: timed, verified, bounded.

    The path-following planners (drake, toppra) run on the shortest user spline inside
    the range (:func:`user_spline_choice`) unless the problem states its path.
    """
    problem = bench_problem.problem
    own = {k: p for k, p in session.planners.items()
           if problem.path is not None or k not in PATH_FOLLOWER_NAMES}
    runs = planner_runs(session, problem, own, repeats, verified=True)
    if len(own) < len(session.planners):
        on_spline, user_run, said = user_spline_choice(session, problem)
        followers = {k: p for k, p in session.planners.items() if k not in own}
        runs += [dataclasses.replace(run, details={**run.details, "spline_choice": said})
                 for run in planner_runs(session, on_spline, followers, repeats,
                                         verified=True)]
        runs.append(user_run)
    runs += peer_runs(session, problem, repeats)
    return ProblemRecord(bench_problem.name, bench_problem.group, problem.spec.name,
                         problem.waypoints.count, bench_problem.seed,
                         bench_problem.description, problem_lower_bound(problem), tuple(runs))


__all__ = ["BenchSession", "peer_runs", "planner_runs", "run_problem", "user_spline_choice"]
