"""The report's tables as plain cells, shared by index.html and summary.md.

Each function returns a :class:`Table` (header and rows of strings); the HTML and Markdown
writers only render them, so both show the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from verification.analysis.compare import UTILISATION_CHECKS, ComparisonRow
from verification.report.claims import Claim
from verification.report.scenarios import ScenarioRun
from verification.report.tracking import SimulationSection

_SHORT = {"position": "pos", "velocity": "vel", "acceleration": "acc",
          "acceleration_derated": "acc Eq.9", "jerk": "jerk", "torque": "torque"}


@dataclass(frozen=True)
class Table:
    """A header and rows of cells (strings); ``status`` per row: "pass", "fail" or ""."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    status: tuple[str, ...] = ()


def fmt(value: float | None, spec: str, unit: str = "") -> str:
    """A number, or "-" when missing or not finite."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec) + (f" {unit}" if unit else "")


def verdict_text(row: ComparisonRow) -> str:
    """PASS, FAIL (n violations) or the failed status."""
    if not row.succeeded:
        return f"no trajectory ({row.status})"
    return "PASS" if row.passed else f"FAIL ({len(row.violations)} violations)"


def _row_status(row: ComparisonRow) -> str:
    return "pass" if row.passed else "fail"


def worst_violation_text(row: ComparisonRow) -> str:
    """The worst violation as check, joint and excess in % (never rounded to zero)."""
    if not row.succeeded:
        return row.error or "-"
    w, excess = row.worst_violation, row.worst_violation_excess
    if w is None or excess is None:  # set together, from the report's worst violation
        return "none"
    subject = w["joint"] or w["subject"]
    return f"{w['check']} {subject} +{100.0 * excess:.3g}%"


def overview_table(runs: Sequence[ScenarioRun],
                   animations: Mapping[tuple[str, str], str]) -> Table:
    """One line per scenario and planner (its default path): the verdicts at a glance.

    ``animations`` (scenario, planner) -> file name of its Meshcat HTML.
    """
    header = ("scenario", "planner [path]", "duration", "× lower bound", "solve time",
              "verification", "peak jerk", "animation")
    rows, status = [], []
    for run in runs:
        for row in run.primary_rows():
            bound = None if run.bound is None or row.duration_s is None \
                else row.duration_s / run.bound.duration_s
            rows.append((run.name, row.label, fmt(row.duration_s, ".4f", "s"),
                         fmt(bound, ".4f"),
                         fmt(None if row.solve_time_s is None else 1e3 * row.solve_time_s,
                             ".1f", "ms"),
                         verdict_text(row), fmt(row.peak_jerk_rad_s3, ".4g", "rad/s³"),
                         animations.get((run.name, row.planner), "")))
            status.append(_row_status(row))
    return Table(header, tuple(rows), tuple(status))


def row_label(row: ComparisonRow) -> str:
    """The row's label, with the user spline a baseline ran on (and when it leaves the
    position range, that it does)."""
    choice = row.details.get("spline_choice")
    if not isinstance(choice, Mapping):
        return row.label
    outside = "" if choice.get("in_range") else ", none in range"
    return f"{row.label} {choice.get('spline')}{outside}"


def comparison_table(run: ScenarioRun) -> Table:
    """Every row of one scenario's comparison, as ``ctc compare`` prints it, plus the
    jerk-matched improved CTC."""
    rows_in = list(run.comparison.rows)
    if run.jerk_matched is not None:
        rows_in.append(run.jerk_matched)
    present = [c for c in UTILISATION_CHECKS if any(c in r.utilisation for r in rows_in)]
    header = ("planner [path]", "duration [s]", "ratio to best", "solve [ms]",
              *[f"util {_SHORT[c]}" for c in present], "peak jerk [rad/s³]",
              "max Δq̈ at break [rad/s²]", "violations", "worst violation",
              "waypoint dist. [rad]")
    rows, status = [], []
    for r in rows_in:
        rows.append((
            row_label(r), fmt(r.duration_s, ".6f"), fmt(r.ratio_to_best, ".6f"),
            fmt(None if r.solve_time_s is None else 1e3 * r.solve_time_s, ".1f"),
            *[fmt(r.utilisation.get(c), ".6f") for c in present],
            fmt(r.peak_jerk_rad_s3, ".4g"), fmt(r.max_acceleration_jump_rad_s2, ".4g"),
            str(len(r.violations)) if r.succeeded else r.status, worst_violation_text(r),
            fmt(r.waypoint_distance_rad, ".3g")))
        status.append(_row_status(r))
    return Table(header, tuple(rows), tuple(status))


def violations_table(run: ScenarioRun) -> Table:
    """Every failed check of every row: check, joint, worst value, limit, margin, time."""
    header = ("planner [path]", "check", "joint", "worst value", "limit", "past the limit",
              "time [s]", "method")
    rows_in = list(run.comparison.rows) + ([run.jerk_matched] if run.jerk_matched else [])
    rows = []
    for r in rows_in:
        for v in r.violations:
            unit = str(v.get("unit") or "")
            margin = _number(v["margin"])
            rows.append((r.label, str(v["check"]), str(v["joint"] or v["subject"]),
                         fmt(_number(v["worst_value"]), ".7g", unit),
                         fmt(_number(v["limit"]), ".7g", unit),
                         fmt(None if margin is None else -100.0 * margin, ".3g", "%"),
                         fmt(_number(v["time_s"]), ".4f"), str(v["method"])))
    return Table(header, tuple(rows), tuple("fail" for _ in rows))


def _number(value: object) -> float | None:
    """A violation entry's figure (a float, or None for a result without a time)."""
    return float(value) if isinstance(value, (int, float)) else None


def claims_table(claims: Sequence[Claim]) -> Table:
    """The seed's claims beside ours: topic, paper, measured, verdict, why."""
    header = ("claim", "the paper says", "this run measured", "verdict", "why")
    rows = tuple((c.topic, c.paper, c.measured, c.verdict.value, c.why) for c in claims)
    return Table(header, rows, tuple(c.verdict.name.lower() for c in claims))


def spec_lines(run: ScenarioRun) -> tuple[str, ...]:
    """The scenario's limits in words, one line each."""
    spec = run.problem.spec
    lines = [spec.description or spec.name,
             "velocity ≤ " + _vec(spec.velocity_max_rad_s) + " rad/s; acceleration ≤ "
             + _vec(spec.acceleration_max_rad_s2) + " rad/s² (rated)"]
    if spec.has_derating:
        lines.append("Eq. 9 derating k = " + _vec(spec.velocity_derating_per_s)
                     + " 1/s: acceleration limit a₀ − k‖q̇‖")
    if spec.torque_max_Nm is not None:
        lines.append("torque ≤ " + _vec(spec.torque_max_Nm) + f" N m with a "
                     f"{spec.payload_kg:g} kg payload")
    if spec.jerk_max_rad_s3 is not None:
        lines.append("jerk ≤ " + _vec(spec.jerk_max_rad_s3) + " rad/s³")
    if run.bound is not None:
        lines.append(f"rest-to-rest lower bound through the waypoints: "
                     f"{run.bound.duration_s:.6f} s (static velocity and rated acceleration "
                     f"limits; joint {run.bound.binding_joint + 1} binds)")
    return tuple(lines)


def _vec(values: np.ndarray) -> str:
    unique = sorted(set(float(v) for v in values))
    return f"{unique[0]:g}" if len(unique) == 1 else "/".join(f"{float(v):g}" for v in values)


def _latency_ms(summary: Mapping[str, object], key: str, stat: str) -> float | None:
    stats = summary.get(key)
    if not isinstance(stats, Mapping) or stats.get(stat) is None:
        return None
    return 1e3 * float(stats[stat])


def tracking_table(section: SimulationSection) -> Table:
    """One line per simulated scenario and planner: end-effector error, violations,
    replans and latencies."""
    header = ("scenario", "planner", "motion [s]", "peak |error| [mm]", "X min/max [mm]",
              "Y min/max [mm]", "Z min/max [mm]", "commanded violations", "replans",
              "step p99 [ms]", "replans' max latency [ms]")
    rows, status = [], []
    for run in section.runs:
        lo, hi = run.min_error_mm, run.max_error_mm
        rows.append((run.scenario, run.planner, fmt(run.duration_s, ".3f"),
                     fmt(run.peak_error_norm_mm, ".3f"),
                     *[f"{lo[i]:.3f} / {hi[i]:.3f}" for i in range(3)],
                     str(run.commanded_violations), str(run.replans),
                     fmt(_latency_ms(run.summary, "step_latency_s", "p99"), ".3f"),
                     fmt(_latency_ms(run.summary, "actual_replan_latency_s", "max"), ".3f")))
        status.append("pass" if run.commanded_violations == 0 else "fail")
    return Table(header, tuple(rows), tuple(status))
