"""The report's figures, drawn with matplotlib's Agg canvas into PNG bytes.

Each function takes data (trajectories, comparison rows, planner details, simulation
series) and returns a :class:`FigureImage`; nothing here plans, verifies or simulates.
Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot, so no global
figure state), every axis says its unit, and every limit the data is held against is drawn.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TypedDict

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ctc.core.spec import ConstraintSpec
from ctc.core.trajectory import JointTrajectory
from verification.analysis.compare import ComparisonRow
from verification.analysis.impact import JointImpact
from verification.analysis.lower_bound import LowerBound
from verification.report.measures import boundary_acceleration_steps_rad_s2
from verification.report.tracking import AXES, LimitTrace, SimulationSection, TrackingRun

DPI = 96
SAMPLES_PER_CURVE = 1500


class LineStyle(TypedDict):
    """Keyword arguments of a matplotlib line."""

    color: str
    linestyle: str
    linewidth: float


LIMIT_STYLE: LineStyle = {"color": "#d62728", "linestyle": "--", "linewidth": 1.1}
PLANNER_COLORS = {"traditional": "#ff7f0e", "improved": "#1f77b4", "drake": "#2ca02c",
                  "toppra": "#9467bd"}
PLANNER_TITLES = {"traditional": "traditional CTC", "improved": "improved CTC",
                  "drake": "Drake SOCP", "toppra": "toppra"}
JOINT_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
GRID_COLUMNS = 12  # a row of k panels spans 12 / k grid columns each (k = 1, 2, 3, 4, 6)
AXIS_COLORS = {"x": "#d62728", "y": "#2ca02c", "z": "#1f77b4"}


@dataclass(frozen=True, eq=False)
class FigureImage:
    """One rendered figure: ``name`` (unique, file-safe), title, caption and PNG bytes."""

    name: str
    title: str
    caption: str
    png: bytes = field(repr=False)

    def data_uri(self) -> str:
        """The PNG as a ``data:`` URI, for embedding in HTML."""
        return "data:image/png;base64," + base64.b64encode(self.png).decode("ascii")

    def __repr__(self) -> str:
        return f"FigureImage({self.name!r}, {len(self.png) / 1e3:.0f} kB)"


@dataclass(frozen=True, eq=False)
class PlannedMotion:
    """A trajectory to draw, with the planner that made it (colour) and an optional
    ``variant`` (e.g. "jerk ≤ 28.7 rad/s³"), drawn hatched and named in the legend, and
    the jerk limit [rad/s^3] it was planned under, if any (drawn in the impact figure)."""

    planner: str
    trajectory: JointTrajectory
    variant: str = ""
    jerk_limit_rad_s3: float | None = None

    @property
    def display_name(self) -> str:
        name = PLANNER_TITLES.get(self.planner, self.planner)
        return f"{name}, {self.variant}" if self.variant else name

    @property
    def label(self) -> str:
        return f"{self.display_name} ({self.trajectory.duration_s:.3f} s)"

    @property
    def color(self) -> str:
        return PLANNER_COLORS.get(self.planner, "#333333")

    @property
    def hatch(self) -> str | None:
        return "//" if self.variant else None


def _render(fig: Figure) -> bytes:
    buffer = io.BytesIO()
    FigureCanvasAgg(fig).print_png(buffer)
    return buffer.getvalue()


def _sample(trajectory: JointTrajectory, count: int = SAMPLES_PER_CURVE,
            ) -> tuple[np.ndarray, np.ndarray]:
    """Absolute sample times (K,) [s] and the same times from the start (K,) [s]."""
    t = np.linspace(trajectory.start_time_s, trajectory.end_time_s, count)
    return t, t - trajectory.start_time_s


def _new_figure(width_in: float, height_in: float) -> Figure:
    return Figure(figsize=(width_in, height_in), dpi=DPI, layout="constrained")


# -- Figs. 6-8: joint angles, velocities, accelerations with the limits --------------------
def kinematics_figure(scenario: str, spec: ConstraintSpec,
                      motions: Sequence[PlannedMotion]) -> FigureImage:
    """Angles, velocities and accelerations of every joint against time (the seed's Figs.
    6-8), one column per joint, with the spec's limits as red dashed lines and the Eq. 9
    derated acceleration limit along each motion as a dotted line in its colour."""
    n = spec.num_joints
    fig = _new_figure(2.55 * n, 7.6)
    axes = fig.subplots(3, n, sharex=True, squeeze=False)
    rows = (("angle q [rad]", 0), ("velocity q̇ [rad/s]", 1), ("acceleration q̈ [rad/s²]", 2))
    for motion in motions:
        t, tau = _sample(motion.trajectory)
        values = [motion.trajectory.evaluate(t, k) for _, k in rows]
        derated = spec.acceleration_limit(values[1]) if spec.has_derating else None
        for j in range(n):
            for r in range(3):
                axes[r, j].plot(tau, values[r][:, j], color=motion.color, linewidth=1.4,
                                label=motion.label)
            if derated is not None:
                for sign in (1.0, -1.0):
                    axes[2, j].plot(tau, sign * derated[:, j], color=motion.color,
                                    linestyle=":", linewidth=1.1,
                                    label=f"Eq. 9 derated limit along {motion.planner}"
                                    if sign > 0 else None)
    limits = ((spec.position_min_rad, spec.position_max_rad),
              (-spec.velocity_max_rad_s, spec.velocity_max_rad_s),
              (-spec.acceleration_max_rad_s2, spec.acceleration_max_rad_s2))
    for j in range(n):
        axes[0, j].set_title(f"joint {j + 1} ({spec.joint_names[j]})", fontsize=9)
        for r in range(3):
            ax = axes[r, j]
            low, high = limits[r]
            ax.axhline(high[j], label=f"{spec.name} limit" if (r, j) == (0, 0) else None,
                       **LIMIT_STYLE)
            ax.axhline(low[j], **LIMIT_STYLE)
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=8)
            if j == 0:
                ax.set_ylabel(rows[r][0], fontsize=9)
        axes[2, j].set_xlabel("time from start [s]", fontsize=9)
    handles, labels = _unique_legend(axes)
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 4),
               fontsize=9, frameon=False)
    fig.suptitle(f"{scenario}: joint angles, velocities and accelerations (paper Figs. 6-8)",
                 fontsize=11)
    names = " and ".join(PLANNER_TITLES.get(m.planner, m.planner) for m in motions)
    caption = (f"{names} on Table 1 under {scenario}. Red dashed: the spec's position range, "
               f"±{_vector_text(spec.velocity_max_rad_s)} rad/s and "
               f"±{_vector_text(spec.acceleration_max_rad_s2)} rad/s² (rated)."
               + (" Dotted: the velocity-derated acceleration limit of Eq. 9, "
                  "a₀ − k‖q̇(t)‖, along each motion." if spec.has_derating else ""))
    return FigureImage(f"kinematics_{scenario}", f"{scenario}: joint angles, velocities, "
                       "accelerations", caption, _render(fig))


def _vector_text(values: np.ndarray) -> str:
    unique = np.unique(values)
    return f"{unique[0]:g}" if unique.size == 1 else "/".join(f"{v:g}" for v in values)


def _unique_legend(axes: np.ndarray) -> tuple[list, list[str]]:
    seen: dict[str, object] = {}
    for ax in np.ravel(axes):
        for handle, label in zip(*ax.get_legend_handles_labels()):
            if label and not label.startswith("_"):
                seen.setdefault(label, handle)
    return list(seen.values()), list(seen.keys())


# -- Fig. 4: joint impact -----------------------------------------------------------------
def impact_figure(scenario: str, spec: ConstraintSpec,
                  entries: Sequence[tuple[PlannedMotion, JointImpact]]) -> FigureImage:
    """Joint impact (the seed's Fig. 4): |jerk| against time per joint for each motion,
    the acceleration jumps at its breaks marked, and per-joint bars of peak jerk, RMS jerk,
    the largest acceleration jump at a break and the acceleration step at start and stop."""
    n = spec.num_joints
    fig = _new_figure(15.5, 8.6)
    grid = fig.add_gridspec(2, GRID_COLUMNS)
    for k, (motion, impact) in enumerate(entries):
        ax = fig.add_subplot(grid[0, _span(k, len(entries), GRID_COLUMNS)])
        t, tau = _sample(motion.trajectory, 4000)
        jerk = np.abs(motion.trajectory.jerk(t))
        for j in range(n):
            ax.plot(tau, jerk[:, j], color=JOINT_COLORS[j % len(JOINT_COLORS)], linewidth=1.1,
                    label=f"joint {j + 1}")
        _mark_jumps(ax, motion.trajectory, impact)
        if motion.jerk_limit_rad_s3 is not None:
            ax.axhline(motion.jerk_limit_rad_s3,
                       label=f"jerk limit {motion.jerk_limit_rad_s3:.4g}", **LIMIT_STYLE)
        ax.set_title(f"{motion.display_name} ({motion.trajectory.duration_s:.3f} s)\n"
                     f"peak |jerk| {impact.peak_jerk_rad_s3.max():.4g} rad/s³, largest "
                     f"acceleration jump {impact.max_acceleration_jump_rad_s2.max():.3g} "
                     "rad/s²", fontsize=9)
        ax.set_xlabel("time from start [s]", fontsize=9)
        ax.set_ylabel("|jerk| [rad/s³]", fontsize=9)
        ax.set_ylim(bottom=0.0)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2, loc="upper right")
    bars = (("peak |jerk| in segments [rad/s³]", lambda m, i: i.peak_jerk_rad_s3, True),
            ("RMS jerk over the motion [rad/s³]", lambda m, i: i.rms_jerk_rad_s3, True),
            ("largest |Δq̈| at a break [rad/s²]",
             lambda m, i: i.max_acceleration_jump_rad_s2, False),
            ("|q̈| step at start/stop [rad/s²]",
             lambda m, i: boundary_acceleration_steps_rad_s2(m.trajectory), False))
    for col, (label, values_of, log) in enumerate(bars):
        ax = fig.add_subplot(grid[1, _span(col, len(bars), GRID_COLUMNS)])
        width = 0.8 / max(len(entries), 1)
        x = np.arange(n)
        for k, (motion, impact) in enumerate(entries):
            values = np.asarray(values_of(motion, impact), dtype=float)
            shown = np.maximum(values, 1e-3) if log else values
            drawn = ax.bar(x + (k - (len(entries) - 1) / 2) * width, shown, width,
                           color=motion.color, hatch=motion.hatch, edgecolor="white",
                           label=motion.display_name)
            ax.bar_label(drawn, labels=[f"{v:.3g}" for v in values], fontsize=6,
                         rotation=90, padding=2)
        if log:
            ax.set_yscale("log")
        ax.margins(y=0.3)
        ax.set_xticks(x, [f"J{j + 1}" for j in range(n)], fontsize=8)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("joint", fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    handles, labels = _unique_legend(np.array(fig.axes[len(entries):]))
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=9,
               frameon=False)
    fig.suptitle(f"{scenario}: joint impact (paper Fig. 4)", fontsize=11)
    caption = ("Top: |jerk| of every joint against time; grey dotted lines mark breaks where "
               "the acceleration jumps (a jump is an impulse of jerk, so it is given by its "
               "size, not drawn as a curve). Bottom, per joint, exact figures from the "
               "piecewise polynomials: peak and RMS jerk, the largest acceleration jump at an "
               "interior break (right minus left limit), and |q̈| at the first and last "
               "instant, which is the step from and to standstill.")
    return FigureImage(f"impact_{scenario}", f"{scenario}: joint impact", caption,
                       _render(fig))


def _span(index: int, count: int, columns: int) -> slice:
    """The grid columns of panel ``index`` of ``count`` panels spread over ``columns``."""
    edges = np.linspace(0, columns, count + 1).round().astype(int)
    return slice(int(edges[index]), int(max(edges[index + 1], edges[index] + 1)))


def _mark_jumps(ax, trajectory: JointTrajectory, impact: JointImpact) -> None:
    """Grey dotted vertical lines at breaks where some joint's acceleration jumps."""
    if impact.jump_times_s.size == 0:
        return
    sizes = np.max(np.abs(impact.acceleration_jumps_rad_s2), axis=1)
    visible = sizes > 1e-6 * max(float(sizes.max()), 1.0)
    for time_s, size in zip(impact.jump_times_s[visible], sizes[visible]):
        ax.axvline(time_s - trajectory.start_time_s, color="#7f7f7f", linestyle=":",
                   linewidth=1.0)
        ax.annotate(f"Δq̈ {size:.3g} rad/s²", (time_s - trajectory.start_time_s, 0.02),
                    xycoords=("data", "axes fraction"), fontsize=7, color="#333333",
                    ha="center", va="bottom", rotation=90,
                    bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1})


# -- durations and solve times across planners ---------------------------------------------
def planner_bars_figure(scenario: str, rows: Sequence[ComparisonRow],
                        bound: LowerBound | None) -> FigureImage:
    """Duration [s] and solve time [ms] of every comparison row, with the rest-to-rest
    lower bound; rows that fail verification are hatched, failed plans are named."""
    fig = _new_figure(13.0, 0.42 * len(rows) + 1.9)
    ax_duration, ax_solve = fig.subplots(1, 2, sharey=True)
    y = np.arange(len(rows))[::-1]
    for yi, row in zip(y, rows):
        color = PLANNER_COLORS.get(row.planner, "#333333")
        hatch = None if row.passed else "//"
        if row.duration_s is None:
            for ax in (ax_duration, ax_solve):
                ax.text(0.02, yi, f"failed ({row.status})", va="center", fontsize=8,
                        color="#d62728", transform=ax.get_yaxis_transform())
            continue
        ax_duration.barh(yi, row.duration_s, color=color, hatch=hatch, edgecolor="black",
                         linewidth=0.4)
        ratio = "" if bound is None else f"  ×{row.duration_s / bound.duration_s:.4f} of bound"
        verdict = "" if row.passed else f"  {len(row.violations)} violations"
        ax_duration.text(row.duration_s, yi, f" {row.duration_s:.4f} s{ratio}{verdict}",
                         va="center", fontsize=8)
        solve_ms = 1e3 * row.planned.solve_time_s  # a row with a duration has its figures
        ax_solve.barh(yi, solve_ms, color=color, hatch=hatch, edgecolor="black",
                      linewidth=0.4)
        ax_solve.text(solve_ms, yi, f" {solve_ms:.1f} ms", va="center", fontsize=8)
    if bound is not None:
        ax_duration.axvline(bound.duration_s, color="black", linestyle="--", linewidth=1.0,
                            label=f"rest-to-rest lower bound {bound.duration_s:.6f} s")
        ax_duration.legend(fontsize=8, loc="lower right")
    ax_duration.set_yticks(y, [r.label for r in rows], fontsize=9)
    ax_duration.set_xlabel("trajectory duration [s]", fontsize=9)
    ax_solve.set_xlabel("solve time [ms] (median of the timed runs)", fontsize=9)
    for ax in (ax_duration, ax_solve):
        ax.margins(x=0.45)
        ax.set_xlim(left=0.0)
        ax.grid(True, axis="x", alpha=0.3)
    fig.suptitle(f"{scenario}: duration and solve time across planners", fontsize=11)
    caption = ("Each planner on Table 1; [own] the CTC planners' own paths, [spline] the "
               "baselines on the shortest user cubic spline (clamped or not-a-knot, uniform "
               "or chord-length knots) that stays inside the position range, [improved] the "
               "baselines on the improved CTC's path. Hatched: the trajectory fails verification."
               + ("" if bound is None else
                  f" Dashed: no trajectory from rest to rest through these waypoints can be "
                  f"shorter than {bound.duration_s:.6f} s under these velocity and "
                  "acceleration limits."))
    return FigureImage(f"planners_{scenario}", f"{scenario}: duration and solve time",
                       caption, _render(fig))


# -- the QPSO convergence ------------------------------------------------------------------
def qpso_figure(histories: Mapping[str, Mapping[str, object]]) -> FigureImage:
    """Best critical duration [s] against QPSO iteration, one panel per scenario.

    ``histories`` scenario -> the improved CTC's details (``qpso_history_s`` and
    ``reference_candidates``).
    """
    count = max(len(histories), 1)
    fig = _new_figure(max(4.6 * count, 8.0), 4.1)
    axes = np.atleast_1d(fig.subplots(1, count, squeeze=False)[0])
    for ax, (scenario, details) in zip(axes, histories.items()):
        history = np.asarray(details.get("qpso_history_s", []), dtype=float)
        ax.plot(np.arange(history.size), history, marker="o", markersize=3,
                color=PLANNER_COLORS["improved"], label="QPSO best so far")
        candidates = details.get("reference_candidates")
        if not isinstance(candidates, Mapping):  # None when the planner kept no candidates
            candidates = {}
        for k, (label, figures) in enumerate(candidates.items()):
            value = float(figures["critical_duration_s"])
            if label == "qpso" or not np.isfinite(value):  # a spline or line: not a reference
                continue
            ax.axhline(value, color=JOINT_COLORS[(k + 2) % len(JOINT_COLORS)],
                       linestyle="--", linewidth=1.0, label=f"{label}: {value:.6f} s")
        gain = (history[0] - history[-1]) if history.size else 0.0
        change = (f"{1e3 * gain:.3g} ms better than the best seed" if gain > 0.0
                  else "no particle beat the best seed")
        ax.set_title(f"{scenario}: {max(history.size - 1, 0)} iterations, {change}",
                     fontsize=9)
        ax.set_xlabel("iteration (0 = initial swarm with the seeds)", fontsize=9)
        ax.set_ylabel("critical duration of the reference [s]", fontsize=9)
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Improved CTC: QPSO convergence (Eq. 12-13)\nover segment durations and "
                 "waypoint velocities", fontsize=11)
    caption = ("The swarm minimises the critical duration of the C2 quintic reference (the "
               "duration at which the dynamic critical function of Eq. 12 just touches zero). "
               "Dashed: the seeds it starts from. A flat line means no particle beat the best "
               "seed.")
    return FigureImage("qpso", "QPSO convergence", caption, _render(fig))


# -- Fig. 5 and the EKF: from the closed-loop simulation ------------------------------------
PAPER_Z_MIN_MM = {"traditional": -2.5, "improved": -1.32}  # the seed's Fig. 5, quoted
FIG5_SCENARIO = "table1"  # the seed's Fig. 5 is its Table 1 motion
_PLANNER_ORDER = ("traditional", "improved", "toppra", "drake")


def ee_error_figure(scenario: str, runs: Sequence[TrackingRun],
                    paper_reference: bool = False) -> FigureImage:
    """End-effector error X/Y/Z [mm] against time, one panel per planner (the seed's Fig.
    5: (a) unoptimised = traditional CTC, (b) optimised = improved CTC), same y scale;
    ``paper_reference`` draws the lowest Z errors the paper reports (for Table 1)."""
    ordered = sorted(runs, key=lambda r: (_PLANNER_ORDER.index(r.planner)
                                          if r.planner in _PLANNER_ORDER else 99, r.planner))
    fig = _new_figure(max(4.3 * len(ordered), 7.5), 4.4)
    axes = np.atleast_1d(fig.subplots(1, max(len(ordered), 1), sharey=True, squeeze=False)[0])
    for ax, run in zip(axes, ordered):
        for i, axis in enumerate(AXES):
            ax.plot(run.time_s, run.ee_error_mm[:, i], color=AXIS_COLORS[axis],
                    linewidth=1.1, label=f"{axis.upper()} error")
        paper = PAPER_Z_MIN_MM.get(run.planner) if paper_reference else None
        if paper is not None:
            ax.axhline(paper, color="#555555", linestyle=":", linewidth=1.0,
                       label=f"paper's lowest Z: {paper:g} mm")
        ax.set_title(f"{PLANNER_TITLES.get(run.planner, run.planner)} "
                     f"({run.duration_s:.3f} s motion)\nZ min {run.min_error_mm[2]:.3f} mm, "
                     f"peak 3D {run.peak_error_norm_mm:.3f} mm", fontsize=9)
        ax.set_xlabel("time [s]", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    axes[0].set_ylabel("end-effector error [mm] (commanded − actual, base frame)",
                       fontsize=9)
    fig.suptitle(f"{scenario}: end-effector tracking error in closed loop"
                 + (" (paper Fig. 5)" if paper_reference else ""), fontsize=11)
    who = ("Each planner's motion executed by the same simulated controller" if len(ordered) > 1
           else f"The {PLANNER_TITLES.get(ordered[0].planner, ordered[0].planner)}'s motion "
                "executed by the simulated controller" if ordered else "")
    caption = (f"{who} (described above); error = commanded minus actual tool0 position."
               + (" Dotted: the lowest Z error the paper reports for its unoptimised and "
                  "optimised arm, for orientation only (its controller is not given)."
                  if paper_reference else ""))
    return FigureImage(f"ee_error_{scenario}", f"{scenario}: end-effector error", caption,
                       _render(fig))


def ekf_figure(trace: LimitTrace) -> FigureImage:
    """The EKF's acceleration-limit estimate against the true limit [rad/s^2] per joint,
    with its ±3σ band and the limit the planner used."""
    n = len(trace.joint_names)
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig = _new_figure(4.6 * cols, 3.1 * rows + 0.6)
    axes = np.atleast_2d(fig.subplots(rows, cols, sharex=True, squeeze=False))
    for j in range(rows * cols):
        ax = axes[j // cols, j % cols]
        if j >= n:
            ax.set_visible(False)
            continue
        ax.plot(trace.time_s, trace.true_limit_rad_s2[:, j], color="black", linestyle="--",
                linewidth=1.3, label="true limit")
        ax.plot(trace.time_s, trace.estimate_rad_s2[:, j], color=PLANNER_COLORS["improved"],
                linewidth=1.2, label="EKF estimate")
        if trace.std_rad_s2 is not None:
            ax.fill_between(trace.time_s, trace.estimate_rad_s2[:, j] - 3 * trace.std_rad_s2[:, j],
                            trace.estimate_rad_s2[:, j] + 3 * trace.std_rad_s2[:, j],
                            color=PLANNER_COLORS["improved"], alpha=0.2, label="±3σ")
        if trace.planning_limit_rad_s2 is not None:
            ax.plot(trace.time_s, trace.planning_limit_rad_s2[:, j], color="#ff7f0e",
                    linestyle=":", linewidth=1.2, label="limit planned against")
        ax.set_title(f"joint {j + 1} ({trace.joint_names[j]})", fontsize=9)
        ax.set_ylabel("acceleration limit [rad/s²]", fontsize=9)
        ax.grid(True, alpha=0.3)
        if j // cols == rows - 1:
            ax.set_xlabel("time [s]", fontsize=9)
    handles, labels = _unique_legend(axes)
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=9,
               frameon=False)
    fig.suptitle(f"{trace.scenario}: EKF estimate of the acceleration limits (Eq. 10-11) "
                 f"against the true limits, {PLANNER_TITLES.get(trace.planner, trace.planner)}",
                 fontsize=11)
    caption = ("The true limit drops mid-motion (a payload picked up); the filter sees only "
               "noisy observations of the acceleration the arm can deliver.")
    return FigureImage(f"ekf_{trace.scenario}_{trace.planner}", f"{trace.scenario}: EKF "
                       "estimate against the true limit", caption, _render(fig))


def simulation_figures(section: SimulationSection) -> list[FigureImage]:
    """Fig. 5 per simulated scenario and the EKF figure per limit trace (none when the
    simulation is not available)."""
    if not section.available:
        return []
    out = []
    for scenario in dict.fromkeys(r.scenario for r in section.runs):
        out.append(ee_error_figure(scenario, section.runs_for(scenario),
                                   paper_reference=scenario == FIG5_SCENARIO))
    out.extend(ekf_figure(trace) for trace in section.limit_traces)
    return out
