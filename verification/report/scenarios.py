"""Every planner on one shipped scenario: plan, verify, and keep any crash as content.

A scenario is one built-in spec (:class:`ctc.core.spec.BuiltinSpec`) with the seed's Table 1
waypoints, from rest to rest. :func:`run_scenario` runs
:func:`verification.analysis.compare.compare` on it with each planner wrapped in a
:class:`GuardedPlanner`: a planner that raises something other than a toolkit error (a
bug, not a verdict) becomes a failed row whose reason says it crashed, is kept as a
:class:`PlannerCrash`, and does not stop the others.
"""

from __future__ import annotations

import traceback
from collections.abc import Sequence
from dataclasses import dataclass, replace

from ctc.core.problem import PlanningProblem
from ctc.core.spec import BuiltinSpec, load_spec
from ctc.core.waypoints import TABLE1, Waypoints
from ctc.errors import PlanningError
from ctc.planners.base import Planner, PlannerKind, PlanOutput, PlanResult, PlanStatus
from ctc.planners.registry import make_planner
from ur5e.errors import ToolkitError
from verification.analysis.compare import ALL_PLANNERS, Comparison, ComparisonRow, compare
from verification.analysis.lower_bound import LowerBound, problem_lower_bound
from verification.report.progress import Progress

SCENARIOS: tuple[BuiltinSpec, ...] = tuple(BuiltinSpec)


@dataclass(frozen=True)
class PlannerCrash:
    """A planner that raised an unexpected exception: where, what, and the traceback."""

    scenario: str
    planner: str
    path: str
    exception_type: str
    message: str
    traceback: str

    def to_dict(self) -> dict:
        return {"scenario": self.scenario, "planner": self.planner, "path": self.path,
                "exception_type": self.exception_type, "message": self.message,
                "traceback": self.traceback}


def _path_name(planner: Planner, problem: PlanningProblem) -> str:
    if problem.path is not None:
        return "a stated path"
    return "a user spline through the waypoints" if planner.kind in (
        PlannerKind.DRAKE, PlannerKind.TOPPRA) else "its own path"


class GuardedPlanner(Planner):
    """Runs another planner; reports each new path it plans on, turns a crash into a
    :class:`PlanningError` (status ``solver_failure``) and records it in ``crashes``."""

    def __init__(self, inner: Planner, scenario: str, progress: Progress) -> None:
        self.kind = inner.kind
        self.scenario = scenario
        self.progress = progress
        self._inner = inner
        self._seen: set[int] = set()
        self.crashes: list[PlannerCrash] = []

    def plan(self, problem: PlanningProblem) -> PlanResult:
        key = id(problem.path)
        path = _path_name(self, problem)
        if key not in self._seen:
            self._seen.add(key)
            self.progress.line(f"{self.scenario}: {self.name} planning on {path}")
        try:
            return self._inner.plan(problem)
        except ToolkitError:
            raise
        except Exception as exc:
            crash = PlannerCrash(self.scenario, self.name, path, type(exc).__name__,
                                 str(exc), traceback.format_exc())
            self.crashes.append(crash)
            self.progress.line(f"{self.scenario}: {self.name} CRASHED on {path}: "
                                f"{type(exc).__name__}: {exc}")
            raise PlanningError(f"crashed unexpectedly: {type(exc).__name__}: {exc}",
                                planner=self.name, status=PlanStatus.SOLVER_FAILURE,
                                details={"crashed": True,
                                         "exception_type": type(exc).__name__}) from exc

    def _solve(self, problem: PlanningProblem) -> PlanOutput:
        result = self.plan(problem)
        return PlanOutput(result.trajectory, result.details, result.notes, result.path)


@dataclass(frozen=True, eq=False)
class ScenarioRun:
    """One scenario's comparison (every row verified), its lower bound and any crashes.

    ``bound`` the planner-independent rest-to-rest lower bound
    (:mod:`verification.analysis.lower_bound`; None unless the problem is rest to rest);
    ``jerk_matched`` the improved CTC re-planned with a jerk limit equal to the traditional
    CTC's peak jerk (``jerk_matched_limit_rad_s3``), verified against that limit too: the
    two planners compared at equal peak jerk (None when either planner failed);
    ``elapsed_s`` the wall time of planning and verifying every row.
    """

    scenario: BuiltinSpec
    problem: PlanningProblem
    comparison: Comparison
    bound: LowerBound | None
    crashes: tuple[PlannerCrash, ...]
    elapsed_s: float
    jerk_matched: ComparisonRow | None = None
    jerk_matched_limit_rad_s3: float | None = None

    @property
    def name(self) -> str:
        return self.scenario.value

    def primary_row(self, kind: PlannerKind) -> ComparisonRow | None:
        """The planner's row on its default path (own for CTC, spline for baselines)."""
        return next((r for r in self.comparison.rows if r.planner == kind.value), None)

    def primary_rows(self) -> tuple[ComparisonRow, ...]:
        """One row per planner, in the comparison's order."""
        seen: dict[str, ComparisonRow] = {}
        for r in self.comparison.rows:
            seen.setdefault(r.planner, r)
        return tuple(seen.values())

    def __repr__(self) -> str:
        passed = sum(r.passed for r in self.comparison.rows)
        return (f"ScenarioRun({self.name!r}, rows={len(self.comparison.rows)}, "
                f"passed={passed}, crashes={len(self.crashes)}, elapsed_s={self.elapsed_s:.2f})")


def scenario_problem(scenario: BuiltinSpec, waypoints: Waypoints = TABLE1) -> PlanningProblem:
    """The scenario's planning problem: its spec, Table 1 waypoints, rest to rest."""
    return PlanningProblem(waypoints, load_spec(scenario.value))


def run_scenario(scenario: BuiltinSpec, progress: Progress, *,
                 kinds: Sequence[PlannerKind] = ALL_PLANNERS, repeat: int = 1) -> ScenarioRun:
    """Plan the scenario with every planner in ``kinds``, verify each output, tabulate."""
    start = progress.elapsed_s
    problem = scenario_problem(scenario)
    guards = {kind: GuardedPlanner(make_planner(kind), scenario.value, progress)
              for kind in dict.fromkeys(kinds)}
    comparison = compare(problem, tuple(guards), repeat=repeat, planners=guards)
    for row in comparison.rows:
        progress.line(f"{scenario.value}: {_row_line(row)}")
    matched_guard = GuardedPlanner(make_planner(PlannerKind.IMPROVED), scenario.value,
                                   progress)
    matched, limit = _jerk_matched_improved(matched_guard, problem, comparison, repeat)
    crashes = tuple(c for g in (*guards.values(), matched_guard) for c in g.crashes)
    bound = problem_lower_bound(problem) if problem.starts_at_rest and problem.ends_at_rest \
        else None
    return ScenarioRun(scenario, problem, comparison, bound,
                       crashes, progress.elapsed_s - start, matched, limit)


def _jerk_matched_improved(guard: GuardedPlanner, problem: PlanningProblem,
                           comparison: Comparison, repeat: int,
                           ) -> tuple[ComparisonRow | None, float | None]:
    """The improved CTC with the traditional CTC's peak jerk [rad/s^3] as a jerk limit."""
    traditional = next((r for r in comparison.rows
                        if r.planner == PlannerKind.TRADITIONAL.value and r.succeeded), None)
    improved = next((r for r in comparison.rows
                     if r.planner == PlannerKind.IMPROVED.value), None)
    if traditional is None or improved is None or traditional.peak_jerk_rad_s3 is None:
        return None, None
    limit = float(traditional.peak_jerk_rad_s3)
    matched = PlanningProblem(problem.waypoints,
                              problem.spec.with_overrides(jerk_max_rad_s3=limit))
    guard.progress.line(f"{guard.scenario}: improved again, with the traditional CTC's peak "
                        f"jerk {limit:.4g} rad/s^3 as its jerk limit")
    row = compare(matched, (PlannerKind.IMPROVED,), repeat=repeat,
                  planners={PlannerKind.IMPROVED: guard}).rows[0]
    best = next((r for r in comparison.rows if r.label == comparison.best_label), None)
    best_s = None if best is None else best.duration_s
    ratio = row.duration_s / best_s if best_s is not None and row.duration_s else None
    # its ratio against the scenario's best row, not against itself
    row = replace(row, label=f"improved [own, jerk <= {limit:.4g}]", ratio_to_best=ratio)
    guard.progress.line(f"{guard.scenario}: {_row_line(row)}")
    return row, limit


def _row_line(row: ComparisonRow) -> str:
    if not row.succeeded:
        return f"{row.label} FAILED ({row.status}): {row.error}"
    verdict = "passes verification" if row.passed else \
        f"FAILS verification ({len(row.violations)} violations)"
    planned = row.planned
    return (f"{row.label} {planned.duration_s:.4f} s motion, solved in "
            f"{1e3 * planned.solve_time_s:.0f} ms, {verdict}")
