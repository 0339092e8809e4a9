"""The benchmark on the terminal and as a figure: tables and ``reports/bench.png``."""

from __future__ import annotations

import io
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from verification.bench.config import PLANNER_KINDS, RUCKIG, TOPPRA_NATIVE, TOPPRA_USER
from verification.bench.problems import ProblemGroup
from verification.bench.records import PlannerRun, ProblemRecord
from verification.bench.run import BenchResult
from verification.bench.sweeps import ScalingSeries

if TYPE_CHECKING:
    from matplotlib.axes import Axes

PLANNERS = tuple(k.value for k in PLANNER_KINDS)
COLOURS = {"traditional": "tab:gray", "improved": "tab:red", "drake": "tab:blue",
           "toppra": "tab:green", TOPPRA_NATIVE: "tab:olive", RUCKIG: "tab:purple"}


def _time(seconds: float | None) -> str:
    """A time with its unit: us below 0.1 ms, ms below 10 s."""
    if seconds is None:
        return "-"
    if seconds < 1e-4:
        return f"{seconds * 1e6:.2f} us"
    if seconds < 1e-2:
        return f"{seconds * 1e3:.2f} ms"
    if seconds < 10.0:
        return f"{seconds * 1e3:.1f} ms"
    return f"{seconds:.1f} s"


def _num(x: float | None, fmt: str = ".3f") -> str:
    return "-" if x is None else format(x, fmt)


def _failed_checks(verdict: Mapping[str, object] | None, sep: str) -> str:
    """The failed checks of a run's verdict (``session.verdict``), or "?" without them."""
    checks = None if verdict is None else verdict.get("failed_checks")
    if not isinstance(checks, (list, tuple)):
        return "?"
    return sep.join(str(c) for c in checks)


def _verdict(run: PlannerRun) -> str:
    v = run.verification
    if v is None:
        return "-"
    if v.get("passed"):
        return "PASS"
    worst = v.get("worst")
    if not worst or not isinstance(worst, Mapping):
        return f"FAIL ({v.get('error')})"
    return (f"FAIL {_failed_checks(v, ',')}; worst {worst['check']} {worst['subject']} "
            f"{worst['value']:.4g} vs {worst['limit']:.4g} {worst['unit']}")


def header(result: BenchResult) -> list[str]:
    env = result.environment
    versions = env["versions"]
    loads = ", ".join(f"{k} {v[0]:.2f}" for k, v in result.load_average.items())
    ruckig = (f"ruckig {versions['ruckig']}" if result.ruckig.get("available")
              else f"ruckig UNAVAILABLE ({result.ruckig.get('reason')})")
    return [
        f"ctc bench ({result.config.label}, {result.elapsed_s:.0f} s): {env['cpu_model']}, "
        f"{env['usable_cpus']} of {env['cpu_count']} CPUs, Python {env['python']}, numpy "
        f"{versions['numpy']}, drake {versions['drake']}, toppra {versions['toppra']}, "
        f"{ruckig}",
        f"load average (1 min), shared machine: {loads}",
        f"compiled kernels warmed up (compiled or loaded from the disk cache) before timing: "
        f"{sum((result.warm_up_s or {}).values()):.3f} s",
    ]


def problem_block(p: ProblemRecord) -> list[str]:
    lb = p.lower_bound
    best = p.best
    lines = [f"{p.name}: {p.description}; lower bound {lb.duration_s:.6f} s (joint "
             f"{lb.binding_joint + 1}); best verified: "
             f"{'none' if best is None else best.planner}",
             f"  {'planner':<18}{'median':>10}{'p99':>10}{'calls':>7}{'duration s':>12}"
             f"{'/bound':>8}{'/best':>8}  verification"]
    for r in p.runs:
        if not r.succeeded:
            lines.append(f"  {r.planner:<18}{r.status}: {r.error}")
            continue
        t = r.timing
        lines.append(
            f"  {r.planner:<18}{_time(None if t is None else t.median_s):>10}"
            f"{_time(None if t is None else t.p99_s):>10}"
            f"{t.repeats if t else 0:>7}{r.duration_s:>12.6f}"
            f"{_num(p.ratio_to_lower_bound(r.planner)):>8}{_num(p.ratio_to_best(r.planner)):>8}"
            f"  {_verdict(r)}")
    return lines


def _cell(p: ProblemRecord, planner: str) -> str:
    r = p.run(planner)
    if r is None:
        return "n/a"
    if not r.succeeded:
        return f"x {r.status}"[:16]
    flag = "" if r.verified else "*"
    return (f"{p.ratio_to_lower_bound(planner):.3f}{flag} "
            f"{_time(None if r.timing is None else r.timing.median_s).replace(' ', '')}")


def compact_table(title: str, problems: tuple[ProblemRecord, ...], planners: tuple[str, ...]
                  ) -> list[str]:
    if not problems:
        return []
    lines = [title, f"  {'problem':<13}{'N':>3} {'spec':<22}{'bound s':>8}  "
             + "".join(f"{name:<18}" for name in planners)]
    for p in problems:
        lines.append(f"  {p.name:<13}{p.waypoint_count:>3} {p.spec_name:<22}"
                     f"{p.lower_bound.duration_s:>8.3f}  "
                     + "".join(f"{_cell(p, name):<18}" for name in planners))
    for p in problems:
        failed = [f"{r.planner} ({_failed_checks(r.verification, ', ')})"
                  for r in p.runs if r.succeeded and not r.verified]
        errors = [f"{r.planner} {r.status}: {r.error}" for r in p.runs if not r.succeeded]
        if failed:
            lines.append(f"  {p.name} fails verification: {'; '.join(failed)}")
        for error in errors:
            lines.append(f"  {p.name} {error}")
    return lines


def scaling_table(title: str, series: list[ScalingSeries]) -> list[str]:
    if not series:
        return []
    sizes = series[0].sizes
    lines = [title, f"  {'planner':<13}" + "".join(f"{s:>10}" for s in sizes)
             + f"{'p(all)':>9}{'p(upper)':>10}"]
    for s in series:
        cells = "".join(f"{_time(r.timing.median_s) if r.succeeded and r.timing else 'x':>10}"
                        for r in s.runs)
        fit, upper = s.fit, s.upper_fit
        lines.append(f"  {s.planner:<13}{cells}"
                     f"{_num(None if fit is None else fit.exponent, '.2f'):>9}"
                     f"{_num(None if upper is None else upper.exponent, '.2f'):>10}")
    failures = [f"{s.planner} at {size}: {r.status}" for s in series
                for size, r in zip(s.sizes, s.runs) if not r.succeeded]
    if failures:
        lines.append("  failed: " + "; ".join(failures))
    return lines


def _speed_lines(result: BenchResult) -> list[str]:
    lines = ["verification speed (table2-derated + jerk limit; median and min of "
             f"{result.config.verify_repeats} calls after a warm-up)"]
    for c in result.verify_speed:
        verdict = "PASS" if c.passed else f"FAIL {', '.join(c.failed_checks)}"
        lines.append(f"  {c.label:<48}{c.checks:<10}{_time(c.timing.median_s):>10}"
                     f"{_time(c.timing.min_s):>10}  {verdict}")
    return lines


def _campaign_lines(result: BenchResult) -> list[str]:
    c = result.campaign
    if c is None:
        return []
    lines = ["campaign throughput (seeded random tasks, half near the limits; workers started "
             "and warm before the clock)",
             f"  {'engine':<8}{'workers':>8}{'tasks':>7}{'start-up':>11}{'tasks/s':>9}"
             f"{'CPU/wall':>9}{'CPU/task':>10}{'refused':>9}{'viol.':>7}  records"]
    for r in c.runs:
        lines.append(f"  {r.engine:<8}{r.jobs:>8}{r.tasks:>7}{_time(r.start_up_s):>11}"
                     f"{r.tasks_per_s:>9.3g}{_num(r.cpu_share, '.2f'):>9}"
                     f"{_time(r.cpu_per_task_s):>10}{r.refused:>9}"
                     f"{r.violations:>7}  "
                     f"{'same as 1 worker' if r.same_records else 'DIFFER from 1 worker'}")
    overhead = c.ray_overhead_per_task_s
    extra = "-" if overhead is None else f"{overhead * 1e3:+.1f} ms"
    lines.append(f"  local speed-up 2 vs 1 workers: {_num(c.local_speedup, '.3g')}; Ray per "
                 f"task: {extra} wall over local (2 workers), empty-call round trip "
                 f"{_time(c.ray_round_trip_s)}"
                 + (f"; Ray: {c.ray_error}" if c.ray_error else ""))
    return lines


def _verify_batch_lines(result: BenchResult) -> list[str]:
    b = result.verify_batch
    if b is None:
        return []
    lines = [f"verify-batch (ctc verify DIR --jobs N on RTDE logs of {b.log_duration_s:g} s "
             f"at 500 Hz, {b.log_bytes / 1e6:.1f} MB each; workers started before the clock)",
             f"  {'workers':>8}{'files':>7}{'start-up':>11}{'files/s':>9}{'CPU/wall':>9}"
             f"{'CPU/file':>10}{'pass':>6}  outcomes"]
    for r in b.runs:
        lines.append(f"  {r.jobs:>8}{r.files:>7}{_time(r.start_up_s):>11}"
                     f"{r.files_per_s:>9.3g}{_num(r.cpu_share, '.2f'):>9}"
                     f"{_time(r.cpu_per_file_s):>10}{r.passed:>6}  "
                     f"{'same as 1 worker' if r.same_outcomes else 'DIFFER from 1 worker'}")
    lines.append(f"  speed-up 2 vs 1 workers (files/s): {_num(b.speedup, '.3g')}")
    return lines


def _target_lines(result: BenchResult) -> list[str]:
    lines = ["targets (measured in this run)"]
    for t in result.targets():
        state = {True: "met", False: "NOT MET", None: "n/a"}[t.met]
        note = f"  ({t.note})" if t.note else ""
        unit = f" {t.unit}" if t.unit and t.unit != "ratio" else ""
        lines.append(f"  [{state:>7}] {t.name}: {_num(t.value, '.4g')} (target <= "
                     f"{t.limit:g}{unit}){note}")
    for name, run in result.crashes:
        lines.append(f"  CRASH {run.planner} on {name}: {run.error}")
    return lines


def format_report(result: BenchResult) -> str:
    """The whole benchmark as terminal text."""
    cell_help = "cells: duration / lower bound, median planning time; * fails verification"
    sections = [
        header(result),
        ["Table 1: planning time (after one warm-up, interleaved), duration, its ratio to "
         "the kinematic lower bound and to the best verified plan"],
        *(problem_block(p) for p in result.group(ProblemGroup.TABLE1)),
        compact_table(f"random tasks ({cell_help}; drake, toppra and {TOPPRA_USER} on the "
                      "shortest in-range user spline)", result.group(ProblemGroup.RANDOM),
                      (*PLANNERS, TOPPRA_USER)),
        compact_table(f"single rest-to-rest moves under table2 ({cell_help})",
                      result.group(ProblemGroup.SINGLE_MOVE), (*PLANNERS, RUCKIG)),
        scaling_table("scaling in waypoints (random walk, table2, default configs): median "
                      "planning time, exponent p of time ~ size^p",
                      [s for s in result.scaling if s.variable == "waypoints"]),
        scaling_table("scaling in grid intervals (Table 1, table2): median planning time, "
                      "exponent p",
                      [s for s in result.scaling if s.variable == "grid_intervals"]),
        _speed_lines(result),
        _campaign_lines(result),
        _verify_batch_lines(result),
        _target_lines(result),
    ]
    return "\n\n".join("\n".join(lines) for lines in sections if lines) + "\n"


# -- the figure ---------------------------------------------------------------------------
def _bars(ax: Axes, problems: tuple[ProblemRecord, ...], planners: tuple[str, ...],
          value: Callable[[ProblemRecord, str], float | None], ylabel: str, log: bool) -> None:
    width = 0.8 / len(planners)
    x = np.arange(len(problems))
    for i, name in enumerate(planners):
        vals = [value(p, name) for p in problems]
        heights = [np.nan if v is None else v for v in vals]
        bars = ax.bar(x + (i - (len(planners) - 1) / 2) * width, heights, width, label=name,
                      color=COLOURS.get(name))
        for patch, p in zip(bars.patches, problems):
            run = p.run(name)
            if run is not None and run.succeeded and not run.verified:
                patch.set_hatch("///")
                patch.set_alpha(0.5)
    ax.set_xticks(x, [p.name.removeprefix("table1/") for p in problems], rotation=20,
                  fontsize=7)
    ax.set_ylabel(ylabel)
    if log:
        ax.set_yscale("log")
    ax.legend(fontsize=6, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.18))


def _median_time(p: ProblemRecord, name: str) -> float | None:
    r = p.run(name)
    return None if r is None or r.timing is None else r.timing.median_s * 1e3


def _scaling_axes(ax: Axes, series: list[ScalingSeries], xlabel: str) -> None:
    from matplotlib.ticker import NullFormatter

    for s in series:
        pts = [(size, r.timing.median_s) for size, r in zip(s.sizes, s.runs)
               if r.succeeded and r.timing]
        if not pts:
            continue
        xs, ys = np.array(pts).T
        fit = s.fit
        label = s.planner if fit is None else f"{s.planner} (p={fit.exponent:.2f})"
        ax.loglog(xs, ys * 1e3, "o-", color=COLOURS.get(s.planner), label=label)
    sizes = sorted({size for s in series for size in s.sizes})
    ax.set_xticks(sizes, [str(size) for size in sizes], fontsize=7)
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(xlabel)
    ax.set_ylabel("median planning time [ms]")
    ax.legend(fontsize=6)
    ax.grid(True, which="both", alpha=0.3)


def plot_report(result: BenchResult, path: str | Path) -> None:
    """Six panels: Table 1 planning time and optimality, random tasks, both sweeps and the
    verification speed; written to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ctc.core.files import write_bytes_atomic

    table1 = result.group(ProblemGroup.TABLE1)
    planners = (*PLANNERS, TOPPRA_NATIVE, RUCKIG)
    fig, axes = plt.subplots(2, 3, figsize=(16, 9))
    _bars(axes[0, 0], table1, planners, _median_time, "median planning time [ms]", True)
    axes[0, 0].set_title("Table 1: planning time (hatched: fails verification)")
    _bars(axes[0, 1], table1, planners, lambda p, n: p.ratio_to_lower_bound(n),
          "duration / lower bound", False)
    axes[0, 1].set_ylim(0.9, None)
    axes[0, 1].set_title("Table 1: optimality")
    _random_panel(axes[0, 2], result.group(ProblemGroup.RANDOM))
    _scaling_axes(axes[1, 0], [s for s in result.scaling if s.variable == "waypoints"],
                  "waypoints (random walk, table2)")
    axes[1, 0].set_title("scaling in waypoints")
    _scaling_axes(axes[1, 1], [s for s in result.scaling if s.variable == "grid_intervals"],
                  "grid intervals (Table 1, table2)")
    axes[1, 1].set_title("scaling in grid intervals")
    _speed_panel(axes[1, 2], result)
    fig.suptitle(f"ctc bench ({result.config.label}): {result.environment['cpu_model']}, "
                 f"load {result.load_average['start'][0]:.2f} -> "
                 f"{result.load_average['end'][0]:.2f}", fontsize=10)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    write_bytes_atomic(path, buffer.getvalue())


def _ratio_points(problems: tuple[ProblemRecord, ...], name: str) -> list[tuple[float, bool]]:
    """(duration / lower bound, verified) of ``name`` on each problem it succeeded on."""
    points = []
    for p in problems:
        ratio, run = p.ratio_to_lower_bound(name), p.run(name)
        if ratio is not None and run is not None:  # a ratio needs a run
            points.append((ratio, run.verified))
    return points


def _random_panel(ax: Axes, problems: tuple[ProblemRecord, ...]) -> None:
    for i, name in enumerate(PLANNERS):
        points = _ratio_points(problems, name)
        if not points:
            continue
        ratios, verified = (np.array(x) for x in zip(*points))
        xs = i + np.linspace(-0.15, 0.15, len(ratios)) if len(ratios) > 1 else np.full(1, i)
        colour = COLOURS.get(name)
        ax.scatter(xs[verified], ratios[verified], s=14, color=colour)
        ax.scatter(xs[~verified], ratios[~verified], s=14, facecolors="none",
                   edgecolors=colour)
        ax.hlines(np.median(ratios), i - 0.3, i + 0.3, color="k")
    ax.set_xticks(range(len(PLANNERS)), PLANNERS, fontsize=8)
    ax.set_ylabel("duration / lower bound (line: median; hollow: fails verification)",
                  fontsize=8)
    ax.set_title(f"random tasks ({len(problems)})")


def _speed_panel(ax: Axes, result: BenchResult) -> None:
    cases = result.verify_speed
    ax.barh(range(len(cases)), [c.timing.median_s * 1e3 for c in cases],
            color=["tab:blue" if c.checks == "kinematic" else "tab:orange" for c in cases])
    ax.set_yticks(range(len(cases)), [f"{c.label} [{c.checks}]" for c in cases], fontsize=6)
    ax.set_xscale("log")
    ax.set_xlabel("median verification time [ms]")
    ax.axvline(1000.0, color="k", ls="--", lw=0.8)
    ax.set_title("verification speed (dashed: 1 s)")
