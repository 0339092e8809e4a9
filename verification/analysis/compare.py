"""Every planner on one problem, each output verified exactly, side by side.

:func:`compare` plans one :class:`PlanningProblem` with each planner kind asked for
(default: traditional, improved, drake, toppra), verifies every trajectory with the
verification suite and returns a :class:`Comparison`: one :class:`ComparisonRow` per
planner and path with the duration and its ratio to the best, the solve time, the peak
utilisation of each limit, peak jerk and acceleration jumps, the violations (count and
worst, never rounded), and the distance from the waypoints.

The path-following baselines (drake, toppra) run on the problem's stated path, or on the
cubic spline a toppra user would pick: the shortest of the four (clamped or not-a-knot,
knots uniform or by chord length) that stays inside the position range, which the row's
details and a line under the table name (or say that none stays inside); when the
improved CTC returns its own geometric path they also run on that path, as extra rows, so
baselines and CTC are compared on the same geometry. A planner that fails gives a row with
its status and reason, never a silent gap.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ctc.core.polynomial import real_roots_in_interval
from ctc.core.problem import PlanningProblem
from ctc.core.trajectory import JointTrajectory
from ctc.errors import ConfigError
from ctc.planners.base import Planner, PlannerKind, PlanResult, PlanStatus
from ctc.planners.baselines.spline_choice import fastest_in_range, user_spline_candidates
from ctc.planners.registry import make_planner
from ur5e.errors import ToolkitError
from verification.analysis.planning import timed_plan
from verification.checks.base import CheckResult, jsonable_dict
from verification.errors import NoResultError, UnknownRowError
from verification.suite import VerificationReport, verify

ALL_PLANNERS: tuple[PlannerKind, ...] = (PlannerKind.TRADITIONAL, PlannerKind.IMPROVED,
                                         PlannerKind.DRAKE, PlannerKind.TOPPRA)
PATH_FOLLOWERS = frozenset({PlannerKind.DRAKE, PlannerKind.TOPPRA, PlannerKind.DRAKE_TOPPRA})
# Limits whose peak utilisation the table shows, in this order, when the report has them.
UTILISATION_CHECKS = ("position", "velocity", "acceleration", "acceleration_derated",
                      "jerk", "torque")

# Row path labels.
OWN_PATH = "own"              # the CTC planners build their own path through the waypoints
SPLINE_PATH = "spline"        # the shortest user cubic spline inside the range (spline_choice)
STATED_PATH = "stated"        # problem.path
IMPROVED_PATH = "improved"    # the improved CTC's path (PlanResult.path)


@dataclass(frozen=True, eq=False)
class PlannedRow:
    """What a row whose planner succeeded always has (:attr:`ComparisonRow.planned`)."""

    result: PlanResult
    report: VerificationReport
    duration_s: float
    solve_time_s: float
    peak_jerk_rad_s3: float

    @property
    def trajectory(self) -> JointTrajectory:
        return self.result.trajectory


@dataclass(frozen=True, eq=False)
class ComparisonRow:
    """One planner on one path; figures are None when the planner failed.

    ``utilisation`` check name -> peak fraction of its limit (above 1 when violated);
    ``violations`` the failed results (check, joint, margin) of the verification;
    ``worst_violation_excess`` how far past its limit the worst one is (0.0015 = 0.15%);
    ``waypoint_distance_rad`` max over waypoints of the min over the trajectory of the
    joint-space distance to it (exact, from polynomial roots).
    """

    label: str
    planner: str
    path: str
    status: str
    duration_s: float | None = None
    ratio_to_best: float | None = None
    solve_time_s: float | None = None
    utilisation: Mapping[str, float] = field(default_factory=dict)
    peak_jerk_rad_s3: float | None = None
    max_acceleration_jump_rad_s2: float | None = None
    violations: tuple[Mapping[str, object], ...] = ()
    worst_violation: Mapping[str, object] | None = None
    worst_violation_excess: float | None = None
    waypoint_distance_rad: float | None = None
    error: str | None = None
    notes: tuple[str, ...] = ()
    details: Mapping[str, object] = field(default_factory=dict)
    result: PlanResult | None = field(default=None, repr=False)
    report: VerificationReport | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "utilisation", MappingProxyType(dict(self.utilisation)))
        object.__setattr__(self, "details", MappingProxyType(dict(self.details)))
        object.__setattr__(self, "violations", tuple(self.violations))
        object.__setattr__(self, "notes", tuple(self.notes))

    @property
    def succeeded(self) -> bool:
        return self.status == PlanStatus.SUCCESS.value

    @property
    def passed(self) -> bool:
        return self.succeeded and not self.violations

    @property
    def planned(self) -> PlannedRow:
        """The result, report and figures of a row whose planner succeeded;
        :class:`NoResultError` on a row that has none."""
        if (self.result is None or self.report is None or self.duration_s is None
                or self.solve_time_s is None or self.peak_jerk_rad_s3 is None):
            raise NoResultError(f"comparison row {self.label!r}", "trajectory")
        return PlannedRow(self.result, self.report, self.duration_s, self.solve_time_s,
                          self.peak_jerk_rad_s3)

    def to_dict(self) -> dict[str, object]:
        return jsonable_dict({
            "label": self.label, "planner": self.planner, "path": self.path,
            "status": self.status, "duration_s": self.duration_s,
            "ratio_to_best": self.ratio_to_best, "solve_time_s": self.solve_time_s,
            "utilisation": dict(self.utilisation), "peak_jerk_rad_s3": self.peak_jerk_rad_s3,
            "max_acceleration_jump_rad_s2": self.max_acceleration_jump_rad_s2,
            "violations": len(self.violations) if self.succeeded else None,
            "violation_list": list(self.violations),
            "worst_violation": self.worst_violation,
            "worst_violation_excess": self.worst_violation_excess,
            "waypoint_distance_rad": self.waypoint_distance_rad, "error": self.error,
            "notes": list(self.notes), "details": dict(self.details),
        })


@dataclass(frozen=True, eq=False)
class Comparison:
    """All rows of one comparison; ``best_label`` the row the ratios are taken against.

    The best is the shortest duration among the rows that pass verification
    (``best_basis`` "passing"), or among all that produced a trajectory when none passes
    ("all").
    """

    rows: tuple[ComparisonRow, ...]
    problem_summary: Mapping[str, object]
    best_label: str | None
    best_basis: str
    repeat: int

    def row(self, label: str) -> ComparisonRow:
        """The row labelled ``label``; :class:`UnknownRowError` when there is none."""
        for r in self.rows:
            if r.label == label:
                return r
        raise UnknownRowError(label, [r.label for r in self.rows])

    @property
    def failed(self) -> tuple[ComparisonRow, ...]:
        return tuple(r for r in self.rows if not r.succeeded)

    def to_dict(self) -> dict[str, object]:
        return jsonable_dict({
            "problem": dict(self.problem_summary), "best": self.best_label,
            "best_basis": self.best_basis,
            "solve_time": f"median of {self.repeat} timed run(s) after one warm-up run",
            "rows": [r.to_dict() for r in self.rows],
        })


def closest_distance(trajectory: JointTrajectory, waypoint_rad: np.ndarray) -> float:
    """min over t of ||q(t) - w|| [rad], exact: on each segment D(u) = ||q - w||^2 is a
    polynomial, so its minimum is at a segment end or a real root of D'."""
    c = trajectory.coefficients.copy()                     # (M, K+1, n), local powers
    c[:, 0, :] -= np.asarray(waypoint_rad, dtype=float)[None, :]
    M, K1, n = c.shape
    dist_sq = np.zeros((M, 2 * K1 - 1))
    for j in range(n):
        for k in range(K1):
            dist_sq[:, k: k + K1] += c[:, k: k + 1, j] * c[:, :, j]
    slope = dist_sq[:, 1:] * np.arange(1, 2 * K1 - 1)[None, :]
    h = np.diff(trajectory.breaks_s)
    best = np.inf
    for m, roots in enumerate(real_roots_in_interval(slope, h)):
        u = np.concatenate([[0.0, h[m]], roots])
        # The distance itself from the joint errors: sqrt of D's rounding would be ~1e-8.
        errors = np.polynomial.polynomial.polyval(u, c[m])   # (n, len(u))
        best = min(best, float(np.min(np.sqrt(np.sum(errors**2, axis=0)))))
    return best


def waypoint_distance(trajectory: JointTrajectory, waypoints_rad: np.ndarray) -> float:
    """max over waypoints of min over t of ||q(t) - w|| [rad] (exact)."""
    return max(closest_distance(trajectory, w) for w in waypoints_rad)


def _violation_entry(result: CheckResult) -> dict[str, object]:
    return {"check": result.check, "joint": result.joint_name,
            "subject": result.subject, "worst_value": result.worst_value,
            "limit": result.limit, "margin": result.margin, "time_s": result.time_s,
            "unit": result.unit, "method": result.method.value}


def _verified_row(label: str, planner: str, path: str, result: PlanResult,
                  problem: PlanningProblem) -> ComparisonRow:
    report = verify(result.trajectory, problem.spec, waypoints=problem.waypoints)
    utilisation = report.utilisation()
    worst = report.worst_violation
    impact = report.impact
    return ComparisonRow(
        label=label, planner=planner, path=path, status=result.status.value,
        duration_s=result.trajectory.duration_s, solve_time_s=result.solve_time_s,
        utilisation={k: utilisation[k] for k in UTILISATION_CHECKS if k in utilisation},
        peak_jerk_rad_s3=float(np.max(impact.peak_jerk_rad_s3)),
        max_acceleration_jump_rad_s2=float(np.max(impact.max_acceleration_jump_rad_s2)),
        violations=tuple(_violation_entry(v) for v in report.violations),
        worst_violation=_violation_entry(worst) if worst is not None else None,
        worst_violation_excess=-worst.margin if worst is not None else None,
        waypoint_distance_rad=waypoint_distance(result.trajectory,
                                                problem.waypoints.positions_rad),
        notes=result.notes, details=dict(result.details), result=result, report=report)


def _run_row(planner: Planner, path: str, problem: PlanningProblem,
             repeat: int) -> ComparisonRow:
    label = f"{planner.name} [{path}]"
    try:
        # one warm-up plan (model loading, imports) whatever the repeat count
        result, times = timed_plan(planner, problem, repeat, warm_up=True)
    except ToolkitError as exc:
        # PlanningError carries its status; an input error (e.g. a boundary velocity a
        # path-following planner cannot follow) is that planner's failure on this problem.
        status = getattr(exc, "status", PlanStatus.INVALID_INPUT)
        return ComparisonRow(label=label, planner=planner.name, path=path,
                             status=status.value, error=str(exc),
                             details=dict(getattr(exc, "details", {}) or {}))
    result = dataclasses.replace(result, solve_time_s=statistics.median(times))
    return _verified_row(label, planner.name, path, result, problem)


def _spline_row(planner: Planner, problem: PlanningProblem, repeat: int) -> ComparisonRow:
    """The planner on the shortest user spline inside the range (a toppra user's choice),
    or the shortest of all, said so, when none stays inside."""
    choice = fastest_in_range(user_spline_candidates(problem),
                              lambda c: _run_row(planner, SPLINE_PATH, c.problem, repeat),
                              lambda row: row.duration_s)
    row = choice.outcome
    return dataclasses.replace(
        row, details={**row.details,
                      "spline_choice": {**choice.summary(lambda r: r.duration_s),
                                        "description": choice.describe()}},
        notes=(*row.notes, f"spline: {choice.describe()}"))


def compare(problem: PlanningProblem, kinds: Sequence[PlannerKind] = ALL_PLANNERS, *,
            repeat: int = 1, planners: Mapping[PlannerKind, Planner] | None = None,
            extra_planners: Sequence[Planner] = ()) -> Comparison:
    """Plan ``problem`` with each of ``kinds``, verify each output, and tabulate.

    ``planners`` replaces the default planner of a kind (e.g. another grid size);
    ``extra_planners`` adds rows (e.g. Drake's own Toppra), labelled by their name;
    ``repeat`` timed runs per row after one warm-up (solve time is their median).
    """
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise ConfigError("compare", "repeat", repeat, "an integer >= 1")
    kinds = tuple(PlannerKind(k) for k in kinds)
    chosen = [(planners or {}).get(k) or make_planner(k) for k in dict.fromkeys(kinds)]
    chosen += list(extra_planners)
    rows: list[ComparisonRow] = []
    for planner in chosen:
        if planner.kind not in PATH_FOLLOWERS:
            rows.append(_run_row(planner, OWN_PATH, problem, repeat))
        elif problem.path is not None:
            rows.append(_run_row(planner, STATED_PATH, problem, repeat))
        else:
            rows.append(_spline_row(planner, problem, repeat))
    improved_path = next((r.result.path for r in rows if r.planner == PlannerKind.IMPROVED.value
                          and r.result is not None and r.result.path is not None), None)
    if improved_path is not None:
        on_improved = dataclasses.replace(problem, path=improved_path)
        for planner in chosen:
            if planner.kind in PATH_FOLLOWERS:
                rows.append(_run_row(planner, IMPROVED_PATH, on_improved, repeat))
    return _with_ratios(rows, problem, repeat)


def _with_ratios(rows: list[ComparisonRow], problem: PlanningProblem,
                 repeat: int) -> Comparison:
    # (row, duration) of the rows that have a trajectory
    done = [(r, r.duration_s) for r in rows if r.duration_s is not None]
    passing = [(r, d) for r, d in done if r.passed]
    pool, basis = (passing, "passing") if passing else (done, "all")
    best, best_s = min(pool, key=lambda pair: pair[1]) if pool else (None, None)
    out = [dataclasses.replace(r, ratio_to_best=r.duration_s / best_s)
           if best_s is not None and r.duration_s is not None else r for r in rows]
    spec = problem.spec
    summary = {"waypoints": problem.waypoints.name, "waypoint_count": problem.waypoints.count,
               "spec": spec.name, "payload_kg": spec.payload_kg,
               "stated_path": problem.path is not None}
    return Comparison(tuple(out), summary, best.label if best else None, basis, repeat)


# -- text table ---------------------------------------------------------------------------
_SHORT = {"position": "pos", "velocity": "vel", "acceleration": "acc",
          "acceleration_derated": "acc9", "jerk": "jerk", "torque": "trq"}


def _fmt(x: float | None, spec: str) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec)


def _worst_text(row: ComparisonRow) -> str:
    if not row.succeeded:
        return "-"
    w, excess = row.worst_violation, row.worst_violation_excess
    if w is None or excess is None:  # set together, from the report's worst violation
        return "none"
    subject = w["joint"] or w["subject"]
    # %.3g keeps a 1e-7 overshoot visible as 1e-05%; nothing is rounded to zero.
    return f"{w['check']} {subject} +{100.0 * excess:.3g}%"


def format_comparison(comparison: Comparison) -> str:
    """The table ``ctc compare`` prints: one line per row, failures with their reason."""
    present = [c for c in UTILISATION_CHECKS
               if any(c in r.utilisation for r in comparison.rows)]
    header = ["planner [path]", "duration_s", "ratio", "solve_ms",
              *[f"util_{_SHORT[c]}" for c in present], "peak_jerk", "acc_jump", "viol",
              "worst violation", "wp_dist_rad"]
    lines_data = [header]
    for r in comparison.rows:
        lines_data.append([
            r.label, _fmt(r.duration_s, ".6f"), _fmt(r.ratio_to_best, ".6f"),
            _fmt(None if r.solve_time_s is None else 1e3 * r.solve_time_s, ".1f"),
            *[_fmt(r.utilisation.get(c), ".6f") for c in present],
            _fmt(r.peak_jerk_rad_s3, ".4g"), _fmt(r.max_acceleration_jump_rad_s2, ".4g"),
            str(len(r.violations)) if r.succeeded else r.status, _worst_text(r),
            _fmt(r.waypoint_distance_rad, ".3g")])
    widths = [max(len(row[i]) for row in lines_data) for i in range(len(header))]
    s = comparison.problem_summary
    out = [f"ctc compare: waypoints {s['waypoints']!r} ({s['waypoint_count']}), spec "
           f"{s['spec']!r}, payload {s['payload_kg']:g} kg"]
    for row in lines_data:
        out.append("  ".join(cell.ljust(w) if i == 0 else cell.rjust(w)
                             for i, (cell, w) in enumerate(zip(row, widths))).rstrip())
    best = comparison.best_label or "-"
    among = ("rows passing verification" if comparison.best_basis == "passing"
             else "all rows: none passes")
    out.append(f"ratio: duration / best ({best}, shortest among {among}); "
               f"solve_ms: median of {comparison.repeat} run(s) after a warm-up; "
               "peak_jerk within segments [rad/s^3], acc_jump at breaks [rad/s^2]")
    for r in comparison.rows:
        spline = r.details.get("spline_choice")
        if isinstance(spline, Mapping):
            out.append(f"{r.label}: {spline['description']}")
    for r in comparison.failed:
        out.append(f"{r.label} failed ({r.status}): {r.error}")
    return "\n".join(out) + "\n"
