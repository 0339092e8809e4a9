"""``ctc report``'s engine: plan, verify, simulate, draw, then write every file.

:func:`build_report` runs every planner on each scenario (:mod:`.scenarios`), the tracking
simulation (:mod:`.tracking`), checks the seed's claims (:mod:`.claims`), draws the figures
(:mod:`.figures`) and records one Meshcat animation per planner and scenario, all in
memory; only then does it write the files, each whole or not at all, ``index.html`` last.
A failure before the writing leaves ``out_dir`` as it was.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from ctc.core.files import write_text_atomic
from ctc.core.spec import BuiltinSpec
from ctc.core.validate import Rule, check_fields, require
from ctc.planners.base import PlannerKind
from verification.analysis.compare import ALL_PLANNERS
from verification.errors import ReportError
from verification.report import figures as fig
from verification.report.claims import check_claims
from verification.report.content import (
    INDEX_HTML,
    JUNIT_XML,
    SUMMARY_JSON,
    SUMMARY_MD,
    ReportContent,
    RunInfo,
    animation_file_name,
)
from verification.report.equal_pace import EqualPace, with_equal_pace_runs
from verification.report.html import render_index
from verification.report.junit_xml import render_junit
from verification.report.progress import Progress
from verification.report.scenarios import SCENARIOS, ScenarioRun, run_scenario
from verification.report.summary import render_json, render_markdown
from verification.report.tracking import SimulationSection, run_simulations


@dataclass(frozen=True)
class ReportSettings:
    """What to run and where to write: output directory, scenarios, animations on/off,
    simulation on/off, timed runs per planner (solve time is their median) and the
    animations' frame rate [1/s]."""

    out_dir: Path
    scenarios: tuple[BuiltinSpec, ...] = SCENARIOS
    animation: bool = True
    simulation: bool = True
    repeat: int = 1
    animation_fps: int = 60

    def __post_init__(self) -> None:
        object.__setattr__(self, "out_dir", Path(self.out_dir))
        scenarios = tuple(dict.fromkeys(BuiltinSpec(s) for s in self.scenarios))
        object.__setattr__(self, "scenarios", scenarios)
        require(bool(scenarios), self, "scenarios", "at least one scenario")
        check_fields(self, Rule.INTEGER_AT_LEAST, "repeat", minimum=1)

    def to_dict(self) -> dict:
        return {"out": str(self.out_dir), "scenarios": [s.value for s in self.scenarios],
                "animation": self.animation, "simulation": self.simulation,
                "repeat": self.repeat}


@dataclass(frozen=True, eq=False)
class ReportOutcome:
    """The written report: its content and every file written, in writing order.

    ``exit_code`` 0 when the report was written and nothing crashed (violations are
    content), 1 when a planner or a simulation raised an unexpected exception (the report
    is still written and shows it).
    """

    content: ReportContent
    files: tuple[Path, ...]
    sizes_bytes: Mapping[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "sizes_bytes", MappingProxyType(dict(self.sizes_bytes)))

    @property
    def exit_code(self) -> int:
        return 1 if self.content.crashed else 0


def check_output_directory(out_dir: Path) -> None:
    """Fail before any work when ``out_dir`` is a file or cannot be created or written."""
    path = Path(out_dir)
    if path.exists() and not path.is_dir():
        raise ReportError("the output path exists and is not a directory", path=str(path))
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
        raise ReportError("cannot write the report here (no write permission)",
                          path=str(existing))


def build_report(settings: ReportSettings, progress: Progress | None = None) -> ReportOutcome:
    """Run everything, then write the report into ``settings.out_dir``."""
    progress = progress or Progress()
    check_output_directory(settings.out_dir)
    info = RunInfo.now(settings.to_dict())
    progress.line(f"ctc report: {len(settings.scenarios)} scenario(s) x "
                  f"{len(ALL_PLANNERS)} planners -> {settings.out_dir}")
    runs = tuple(run_scenario(s, progress, repeat=settings.repeat) for s in settings.scenarios)
    by_scenario = {run.scenario: run for run in runs}
    simulation = with_equal_pace_runs(_simulation(settings, progress),
                                      EqualPace.of(by_scenario.get(BuiltinSpec.TABLE2)),
                                      progress)
    claims = check_claims(by_scenario, simulation.runs_for("table1") if simulation.available
                          else None, simulation.reason or "the tracking simulation gave no "
                          "traditional and improved runs of table1")
    progress.line("drawing figures")
    figures = make_figures(runs, simulation)
    animations, note = record_animations(settings, runs, progress)
    content = ReportContent(info.finished(progress.elapsed_s), runs, claims, figures,
                            simulation, {k: name for k, (name, _) in animations.items()}, note)
    texts = {name: html_text for name, html_text in animations.values()}
    texts.update({SUMMARY_JSON: render_json(content), SUMMARY_MD: render_markdown(content),
                  JUNIT_XML: render_junit(content), INDEX_HTML: render_index(content)})
    files, sizes = _write_all(settings.out_dir, texts)
    progress.line(f"wrote {len(files)} files to {settings.out_dir} "
                  f"({sum(sizes.values()) / 1e6:.1f} MB); open "
                  f"{settings.out_dir / INDEX_HTML}")
    return ReportOutcome(content, tuple(files), sizes)


def _simulation(settings: ReportSettings, progress: Progress) -> SimulationSection:
    if not settings.simulation:
        return SimulationSection(False, "the simulation was switched off (--no-simulation)")
    return run_simulations(progress)


def make_figures(runs: tuple[ScenarioRun, ...],
                 simulation: SimulationSection) -> dict[str, fig.FigureImage]:
    """Every figure of the report, by name."""
    out: dict[str, fig.FigureImage] = {}

    def add(image: fig.FigureImage) -> None:
        out[image.name] = image

    histories = {}
    for run in runs:
        spec = run.problem.spec
        add(fig.planner_bars_figure(run.name, run.comparison.rows, run.bound))
        improved = run.primary_row(PlannerKind.IMPROVED)
        traditional = run.primary_row(PlannerKind.TRADITIONAL)
        motions = [fig.PlannedMotion(r.planner, r.planned.trajectory)
                   for r in (improved, traditional) if r is not None and r.succeeded]
        if motions:
            add(fig.kinematics_figure(run.name, spec, motions))
        impact = [(fig.PlannedMotion(r.planner, r.planned.trajectory), r.planned.report.impact)
                  for r in (traditional, improved) if r is not None and r.succeeded]
        matched = run.jerk_matched
        if matched is not None and matched.succeeded:
            limit = run.jerk_matched_limit_rad_s3
            impact.append((fig.PlannedMotion(matched.planner, matched.planned.trajectory,
                                             f"jerk ≤ {limit:.3g} rad/s³", limit),
                           matched.planned.report.impact))
        if impact:
            add(fig.impact_figure(run.name, spec, impact))
        if improved is not None and improved.succeeded and "qpso_history_s" in improved.details:
            histories[run.name] = improved.details
    if histories:
        add(fig.qpso_figure(histories))
    for image in fig.simulation_figures(simulation):
        add(image)
    return out




def record_animations(settings: ReportSettings, runs: tuple[ScenarioRun, ...], progress: Progress,
                ) -> tuple[dict[tuple[str, str], tuple[str, str]], str]:
    """(scenario, planner) -> (file name, HTML) for each planner's default-path row, and a
    note saying why any are missing."""
    if not settings.animation:
        return {}, "Animations were not written (--no-animation)."
    from verification.errors import AnimationError
    from verification.viz.meshcat import (
        AnimationSettings,
        animation_html,
        make_local_meshcat,
        quiet_drake_log,
    )

    out: dict[tuple[str, str], tuple[str, str]] = {}
    problems = []
    with quiet_drake_log():
        meshcat = make_local_meshcat()  # one for every export: creating one is slow
        for run in runs:
            anim_settings = AnimationSettings(frames_per_second=settings.animation_fps,
                                              payload_kg=run.problem.spec.payload_kg)
            for row in run.primary_rows():
                if not row.succeeded:
                    problems.append(f"{run.name} {row.planner}: no trajectory to animate")
                    continue
                name = animation_file_name(run.name, row.planner)
                try:
                    text, recording = animation_html(meshcat, row.planned.trajectory,
                                                     anim_settings)
                except AnimationError as exc:
                    problems.append(f"{run.name} {row.planner}: {exc}")
                    continue
                out[(run.name, row.planner)] = (name, text)
                progress.line(f"animation {name}: {recording.frame_count} frames")
    return out, "; ".join(problems)


def _file_mode() -> int:
    """0666 minus the process umask (what ``open`` would have created)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _write_all(out_dir: Path, texts: dict[str, str]) -> tuple[list[Path], dict[str, int]]:
    """Write every file (index.html last), each through a temporary file and a rename."""
    out_dir.mkdir(parents=True, exist_ok=True)
    order = sorted(texts, key=lambda name: (name == INDEX_HTML, name))
    mode = _file_mode()
    written, sizes = [], {}
    for name in order:
        path = out_dir / name
        write_text_atomic(path, texts[name])
        # The temporary file behind the atomic write is private (0600); a report is meant
        # to be read by others (a CI artefact, a shared folder), so apply the umask.
        path.chmod(mode)
        written.append(path)
        sizes[name] = len(texts[name].encode("utf-8"))
    return written, sizes
