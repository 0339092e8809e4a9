"""``ctc report``: every planner on each shipped scenario, verified and simulated, written
as one self-contained HTML report with summaries, JUnit XML and Meshcat animations.

Plotting and HTML live only here (the reporting layer); planners and checks return data.
"""

from verification.report.claims import Claim, Verdict, check_claims
from verification.report.content import ReportContent, RunInfo
from verification.report.figures import FigureImage
from verification.report.progress import Progress
from verification.report.run import ReportOutcome, ReportSettings, build_report
from verification.report.scenarios import SCENARIOS, PlannerCrash, ScenarioRun, run_scenario
from verification.report.tracking import LimitTrace, SimulationSection, TrackingRun

__all__: list[str] = [
    "SCENARIOS",
    "Claim",
    "FigureImage",
    "LimitTrace",
    "PlannerCrash",
    "Progress",
    "ReportContent",
    "ReportOutcome",
    "ReportSettings",
    "RunInfo",
    "ScenarioRun",
    "SimulationSection",
    "TrackingRun",
    "Verdict",
    "build_report",
    "check_claims",
    "run_scenario",
]
