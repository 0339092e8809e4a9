"""junit.xml of a report: one testsuite per scenario and planner row, as ``ctc verify``
writes them (one testcase per check and joint), plus the simulation.

A planner that produced no trajectory is one failed testcase (``PlanningError``), or an
errored one when it crashed; a simulated run that commanded a setpoint outside the limits
is a failed testcase, and a simulation that crashed an errored one.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from verification.analysis.compare import ComparisonRow
from verification.errors import VerificationError
from verification.junit import report_to_junit_xml, xml_document
from verification.report.content import ReportContent

ROOT_NAME = "ctc report"


def _row_suite(scenario: str, row: ComparisonRow) -> ET.Element:
    name = f"{ROOT_NAME} {scenario} {row.label}"
    if row.report is not None:
        found = ET.fromstring(report_to_junit_xml(row.report, source=f"{scenario} "
                                                  f"{row.label}")).find("testsuite")
        if found is None:  # report_to_junit_xml writes one testsuite
            raise VerificationError("the report's JUnit XML has no testsuite", name="junit",
                                    value=row.label)
        found.set("name", name)
        return found
    crashed = bool(row.details.get("crashed"))
    suite = ET.Element("testsuite", {"name": name, "tests": "1",
                                     "failures": "0" if crashed else "1",
                                     "errors": "1" if crashed else "0"})
    case = ET.SubElement(suite, "testcase", {"classname": f"ctc.report.{scenario}",
                                             "name": f"plan[{row.label}]", "time": "0"})
    ET.SubElement(case, "error" if crashed else "failure",
                  {"message": row.error or row.status,
                   "type": "Crash" if crashed else "PlanningError"}).text = row.error
    return suite


def _simulation_suite(content: ReportContent) -> ET.Element | None:
    sim = content.simulation
    if not sim.available:
        return None
    suite = ET.Element("testsuite", {"name": f"{ROOT_NAME} simulation"})
    failures = 0
    for run in sim.runs:
        case = ET.SubElement(suite, "testcase", {
            "classname": f"ctc.report.simulation.{run.scenario}",
            "name": f"commanded_within_limits[{run.planner}]", "time": "0"})
        message = (f"{run.commanded_violations} commanded setpoints outside the limits; "
                   f"peak end-effector error {run.peak_error_norm_mm:.3f} mm")
        if run.commanded_violations:
            failures += 1
            ET.SubElement(case, "failure", {"message": message,
                                            "type": "LimitViolation"}).text = message
        ET.SubElement(case, "system-out").text = message
    for k, crash in enumerate(sim.crashes):
        case = ET.SubElement(suite, "testcase", {"classname": "ctc.report.simulation",
                                                 "name": f"crash[{k}]", "time": "0"})
        ET.SubElement(case, "error", {"message": crash.splitlines()[-1] if crash else "",
                                      "type": "Crash"}).text = crash
    suite.set("tests", str(len(sim.runs) + len(sim.crashes)))
    suite.set("failures", str(failures))
    suite.set("errors", str(len(sim.crashes)))
    return suite


def render_junit(content: ReportContent) -> str:
    """The whole report as one JUnit XML document."""
    root = ET.Element("testsuites", {"name": ROOT_NAME})
    for run in content.runs:
        rows = list(run.comparison.rows) + ([run.jerk_matched] if run.jerk_matched else [])
        for row in rows:
            root.append(_row_suite(run.name, row))
    simulation = _simulation_suite(content)
    if simulation is not None:
        root.append(simulation)
    for key in ("tests", "failures", "errors"):
        root.set(key, str(sum(int(s.get(key, "0")) for s in root)))
    return xml_document(root)
