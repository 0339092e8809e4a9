"""JUnit XML of a verification: one testcase per check and joint, so CI shows failures.

Failed results become ``<failure>`` elements whose message says the worst value, the limit,
the margin and the time; checks that did not apply become skipped testcases.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence

from verification.checks.base import CheckResult
from verification.suite import VerificationReport

SUITE_NAME = "ctc verify"
# What XML 1.0 cannot hold (its Char production): C0 controls but tab, newline and carriage
# return, lone surrogates (a file name that is not UTF-8), U+FFFE and U+FFFF.
_NOT_XML_CHAR = re.compile("[^\t\n\r\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def xml_safe(text: str) -> str:
    """``text`` with every character XML 1.0 cannot hold written as its escape
    (``\\x01``, ``\\udcff``), so the document parses and the name stays recognisable."""
    return _NOT_XML_CHAR.sub(lambda m: m.group().encode("unicode_escape").decode("ascii"),
                             text)


def xml_document(root: ET.Element) -> str:
    """The XML text of ``root`` with its declaration, every character XML 1.0 allows."""
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + xml_safe(
        ET.tostring(root, encoding="unicode")) + "\n"


def result_message(result: CheckResult) -> str:
    """One line: worst value against the limit, margin, time and method."""
    unit = f" {result.unit}" if result.unit else ""
    when = "" if result.time_s is None else f" at t={result.time_s:.4f} s"
    relation = "within" if result.passed else "exceeds"
    return (f"{result.check} {result.subject}: worst {result.worst_value:.7g}{unit} "
            f"{relation} limit {result.limit:.7g}{unit} (margin {100 * result.margin:.4g}%)"
            f"{when}; method {result.method.value}")


def testcase_name(result: CheckResult) -> str:
    return f"{result.check}[{result.subject}]"


def report_to_junit_xml(report: VerificationReport, source: str = "") -> str:
    """The report as a JUnit XML document (one ``testsuite``)."""
    return reports_to_junit_xml([(report, source, "")])


def reports_to_junit_xml(reports: Sequence[tuple[VerificationReport, str, str]]) -> str:
    """Several reports as one JUnit XML document, one ``testsuite`` each.

    Each entry is (report, source file, part): ``part`` names the trajectory within the
    file (a bag's message by index and stamp; empty when the file holds one).
    """
    suites = [_testsuite(report, source, part) for report, source, part in reports]
    total = sum(int(suite.get("tests", "0")) for suite in suites)
    failures = sum(len(report.violations) for report, _, _ in reports)
    root = ET.Element("testsuites", {"name": SUITE_NAME, "tests": str(total),
                                     "failures": str(failures), "errors": "0"})
    root.extend(suites)
    return xml_document(root)


def _testsuite(report: VerificationReport, source: str, part: str) -> ET.Element:
    suite = ET.Element("testsuite", {
        "name": " ".join(x for x in (SUITE_NAME, source, part) if x),
        "tests": str(len(report.results) + len(report.skipped)),
        "failures": str(len(report.violations)),
        "errors": "0",
        "skipped": str(len(report.skipped)),
    })
    props = ET.SubElement(suite, "properties")
    tolerance = report.spec.tolerance
    for name, value in (("spec", report.spec.name), ("file", source), ("part", part),
                        ("payload_kg", repr(report.spec.payload_kg)),
                        ("input", str(report.input_summary.get("kind", ""))),
                        ("tolerance_rel", repr(tolerance.relative)),
                        *((f"tolerance_{key}", repr(value))
                          for key, value in tolerance.absolute.items())):
        if name != "part" or part:
            ET.SubElement(props, "property", {"name": name, "value": value})
    for result in report.results:
        case = ET.SubElement(suite, "testcase", {
            "classname": f"ctc.verify.{result.check}", "name": testcase_name(result),
            "time": "0"})
        if not result.passed:
            failure = ET.SubElement(case, "failure", {"message": result_message(result),
                                                      "type": "LimitViolation"})
            failure.text = result_message(result)
        out = ET.SubElement(case, "system-out")
        out.text = result_message(result)
    for skipped in report.skipped:
        case = ET.SubElement(suite, "testcase", {
            "classname": f"ctc.verify.{skipped.check}", "name": skipped.check, "time": "0"})
        ET.SubElement(case, "skipped", {"message": skipped.reason})
    return suite
