"""Everything one report shows, gathered before any file is written."""

from __future__ import annotations

import datetime
import importlib.metadata
import os
import platform
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from verification.report.claims import Claim
from verification.report.figures import FigureImage
from verification.report.scenarios import PlannerCrash, ScenarioRun
from verification.report.tracking import SimulationSection

INDEX_HTML = "index.html"
SUMMARY_MD = "summary.md"
SUMMARY_JSON = "summary.json"
JUNIT_XML = "junit.xml"
# What each generated file is (also the body of reports/README.md).
FILE_DESCRIPTIONS: Mapping[str, str] = MappingProxyType({
    INDEX_HTML: "the report: tables, every figure embedded, the seed's claims checked; "
                "opens from disk with no server and no network",
    SUMMARY_MD: "the same tables and verdicts as text (Markdown), for a terminal or a PR",
    SUMMARY_JSON: "every figure of the run, machine-readable: the comparison rows of each "
                  "scenario, the claims, the simulation summaries",
    JUNIT_XML: "JUnit XML: one testsuite per scenario and planner, one testcase per check "
               "and joint, so CI shows limit violations natively",
    "anim_<scenario>_<planner>.html": "the UR5e animated along that planner's trajectory "
                                      "(Drake Meshcat static HTML, plays offline)",
})
_VERSIONED = ("ctc-toolkit", "drake", "toppra", "numpy", "scipy", "matplotlib", "filterpy")


def animation_file_name(scenario: str, planner: str) -> str:
    """``anim_<scenario>_<planner>.html``."""
    return f"anim_{scenario}_{planner}.html"


def _version(package: str) -> str:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _load_average() -> str:
    try:
        one, five, _ = os.getloadavg()
    except OSError:
        return "unknown"
    return f"{one:.2f} (1 min), {five:.2f} (5 min)"


@dataclass(frozen=True)
class RunInfo:
    """When, where and with what the report was made; ``settings`` as given."""

    generated_utc: str
    machine: str
    versions: Mapping[str, str]
    settings: Mapping[str, object]
    load_at_start: str
    load_at_end: str = ""
    wall_time_s: float | None = None

    @classmethod
    def now(cls, settings: Mapping[str, object]) -> RunInfo:
        stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
        machine = (f"{platform.system()} {platform.machine()}, {os.cpu_count()} CPU(s), "
                   f"Python {platform.python_version()}")
        return cls(stamp, machine, MappingProxyType({p: _version(p) for p in _VERSIONED}),
                   MappingProxyType(dict(settings)), _load_average())

    def finished(self, wall_time_s: float) -> RunInfo:
        return RunInfo(self.generated_utc, self.machine, self.versions, self.settings,
                       self.load_at_start, _load_average(), wall_time_s)

    def to_dict(self) -> dict:
        return {"generated_utc": self.generated_utc, "machine": self.machine,
                "versions": dict(self.versions), "settings": dict(self.settings),
                "load_average_at_start": self.load_at_start,
                "load_average_at_end": self.load_at_end, "wall_time_s": self.wall_time_s}


@dataclass(frozen=True, eq=False)
class ReportContent:
    """The report's whole content: scenario runs, claims, figures by name, animation file
    names by (scenario, planner), the simulation, and every crash.

    ``animation_note`` says why there are no animations when there are none.
    """

    info: RunInfo
    runs: tuple[ScenarioRun, ...]
    claims: tuple[Claim, ...]
    figures: Mapping[str, FigureImage]
    simulation: SimulationSection
    animations: Mapping[tuple[str, str], str] = field(default_factory=dict)
    animation_note: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "figures", MappingProxyType(dict(self.figures)))
        object.__setattr__(self, "animations", MappingProxyType(dict(self.animations)))

    @property
    def planner_crashes(self) -> tuple[PlannerCrash, ...]:
        return tuple(c for run in self.runs for c in run.crashes)

    @property
    def crashed(self) -> bool:
        """True when a planner or a simulation raised an unexpected exception."""
        return bool(self.planner_crashes or self.simulation.crashes)

    def figure(self, name: str) -> FigureImage | None:
        return self.figures.get(name)
