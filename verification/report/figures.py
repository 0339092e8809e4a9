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

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ctc.spec import ConstraintSpec
from ctc.trajectory import JointTrajectory
from verification.compare import ComparisonRow
from verification.impact import JointImpact
from verification.report.bounds import RestToRestBound

DPI = 96
SAMPLES_PER_CURVE = 1500
LIMIT_STYLE = {"color": "#d62728", "linestyle": "--", "linewidth": 1.1}
PLANNER_COLORS = {"traditional": "#ff7f0e", "improved": "#1f77b4", "drake": "#2ca02c",
                  "toppra": "#9467bd"}
PLANNER_TITLES = {"traditional": "traditional CTC", "improved": "improved CTC",
                  "drake": "Drake SOCP", "toppra": "toppra"}
JOINT_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
GRID_COLUMNS = 6  # panels of a row span 6 / count grid columns (2 and 3 panels share a grid)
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
    """A trajectory to draw, with the planner name that made it (for colour and legend)."""

    planner: str
    trajectory: JointTrajectory

    @property
    def label(self) -> str:
        return f"{PLANNER_TITLES.get(self.planner, self.planner)} " \
               f"({self.trajectory.duration_s:.3f} s)"

    @property
    def color(self) -> str:
        return PLANNER_COLORS.get(self.planner, "#333333")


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
    fig.legend(handles, labels, loc="outside upper center", ncol=min(len(labels), 4),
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
    the acceleration jumps at its breaks marked, and per-joint bars of peak jerk, RMS jerk
    and the largest acceleration jump."""
    n = spec.num_joints
    fig = _new_figure(15.0, 8.4)
    grid = fig.add_gridspec(2, GRID_COLUMNS)
    for k, (motion, impact) in enumerate(entries):
        ax = fig.add_subplot(grid[0, _span(k, len(entries), GRID_COLUMNS)])
        t, tau = _sample(motion.trajectory, 3000)
        jerk = np.abs(motion.trajectory.jerk(t))
        for j in range(n):
            ax.plot(tau, jerk[:, j], color=JOINT_COLORS[j % len(JOINT_COLORS)], linewidth=1.1,
                    label=f"joint {j + 1}")
        _mark_jumps(ax, motion.trajectory, impact)
        if spec.jerk_max_rad_s3 is not None:
            ax.axhline(float(np.max(spec.jerk_max_rad_s3)), label="jerk limit", **LIMIT_STYLE)
        ax.set_title(f"{motion.label}: peak |jerk| {impact.peak_jerk_rad_s3.max():.4g} "
                     f"rad/s³, largest acceleration jump "
                     f"{impact.max_acceleration_jump_rad_s2.max():.3g} rad/s²", fontsize=9)
        ax.set_xlabel("time from start [s]", fontsize=9)
        ax.set_ylabel("|jerk| [rad/s³]", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2, loc="upper right")
    bar_specs = (("peak |jerk| within segments [rad/s³]", "peak_jerk_rad_s3", True),
                 ("RMS jerk over the motion [rad/s³]", "rms_jerk_rad_s3", True),
                 ("largest acceleration jump at a break [rad/s²]",
                  "max_acceleration_jump_rad_s2", False))
    for col, (label, attribute, log) in enumerate(bar_specs):
        ax = fig.add_subplot(grid[1, _span(col, len(bar_specs), GRID_COLUMNS)])
        width = 0.8 / max(len(entries), 1)
        x = np.arange(n)
        for k, (motion, impact) in enumerate(entries):
            values = np.asarray(getattr(impact, attribute), dtype=float)
            bars = ax.bar(x + (k - (len(entries) - 1) / 2) * width, values, width,
                          color=motion.color, label=PLANNER_TITLES.get(motion.planner,
                                                                       motion.planner))
            ax.bar_label(bars, labels=[f"{v:.3g}" for v in values], fontsize=6, rotation=90,
                         padding=2)
        if log:
            ax.set_yscale("log")
        ax.margins(y=0.25)
        ax.set_xticks(x, [f"J{j + 1}" for j in range(n)], fontsize=8)
        ax.set_ylabel(label, fontsize=9)
        ax.set_xlabel("joint", fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{scenario}: joint impact (paper Fig. 4)", fontsize=11)
    caption = ("Top: |jerk| of every joint against time; grey dotted lines mark breaks where "
               "the acceleration jumps (an acceleration jump is an impulse of jerk, drawn "
               "as its size in the title, not as a curve). Bottom: per joint, exact figures "
               "from the piecewise polynomials (jerk extrema from polynomial roots, RMS from "
               "the integral of jerk², jumps as right minus left limit at each break).")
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
        ax.annotate(f"Δq̈ {size:.3g}", (time_s - trajectory.start_time_s, 1.0),
                    xycoords=("data", "axes fraction"), fontsize=7, color="#555555",
                    ha="center", va="bottom")


# -- durations and solve times across planners ---------------------------------------------
def planner_bars_figure(scenario: str, rows: Sequence[ComparisonRow],
                        bound: RestToRestBound | None) -> FigureImage:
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
        ax_solve.barh(yi, 1e3 * row.solve_time_s, color=color, hatch=hatch,
                      edgecolor="black", linewidth=0.4)
        ax_solve.text(1e3 * row.solve_time_s, yi, f" {1e3 * row.solve_time_s:.1f} ms",
                      va="center", fontsize=8)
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
               "baselines on the spline through the waypoints, [improved] the baselines on "
               "the improved CTC's path. Hatched: the trajectory fails verification."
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
    fig = _new_figure(4.6 * count, 3.9)
    axes = np.atleast_1d(fig.subplots(1, count, squeeze=False)[0])
    for ax, (scenario, details) in zip(axes, histories.items()):
        history = np.asarray(details.get("qpso_history_s", []), dtype=float)
        ax.plot(np.arange(history.size), history, marker="o", markersize=3,
                color=PLANNER_COLORS["improved"], label="QPSO best so far")
        candidates = details.get("reference_candidates", {}) or {}
        for k, (label, figures) in enumerate(candidates.items()):
            if label == "qpso":
                continue
            value = float(figures["critical_duration_s"])
            ax.axhline(value, color=JOINT_COLORS[(k + 2) % len(JOINT_COLORS)],
                       linestyle="--", linewidth=1.0, label=f"{label}: {value:.6f} s")
        gain = (history[0] - history[-1]) if history.size else 0.0
        ax.set_title(f"{scenario}: {history.size - 1} iterations, improved by "
                     f"{1e3 * gain:.3g} ms", fontsize=9)
        ax.set_xlabel("iteration (0 = initial swarm with the seeds)", fontsize=9)
        ax.set_ylabel("critical duration of the reference [s]", fontsize=9)
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Improved CTC: QPSO convergence over segment durations and waypoint "
                 "velocities (Eq. 12-13)", fontsize=11)
    caption = ("The swarm minimises the critical duration of the C2 quintic reference (the "
               "duration at which the dynamic critical function of Eq. 12 just touches zero). "
               "Dashed: the seeds it starts from. A flat line means no particle beat the best "
               "seed.")
    return FigureImage("qpso", "QPSO convergence", caption, _render(fig))
