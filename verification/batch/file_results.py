"""One verified file's outcome as plain data: its verdict, its printed line, its ``--json``
entry and its JUnit testsuite (one per file, named by its path), built where the file was
verified so only text and plain data travel back from a worker."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import cast

from ctc.core.files import to_jsonable
from verification.inputs.parts import TrajectoryPart
from verification.junit import SUITE_NAME, reports_to_junit_xml
from verification.suite import VerificationReport

# Violations named on a file's line (the rest are counted).
VIOLATIONS_SHOWN = 5


class FileStatus(Enum):
    """A file's verdict: within the spec, violating it, unreadable, or its check crashed."""

    PASS = "pass"
    FAIL = "fail"
    UNREADABLE = "unreadable"
    CRASHED = "crashed"


@dataclass(frozen=True, eq=False)
class FileOutcome:
    """One file's result: ``line`` what ``ctc verify`` prints for it, ``document`` its
    ``--json`` entry (for a readable file as a single ``ctc verify FILE`` writes it),
    ``junit_suite`` its JUnit testsuite (XML text), ``error`` why it was not verified."""

    index: int
    path: str
    status: FileStatus
    line: str
    document: dict = field(default_factory=dict)
    junit_suite: str = ""
    error: str | None = None

    @property
    def is_error(self) -> bool:
        return self.status in (FileStatus.UNREADABLE, FileStatus.CRASHED)


def error_outcome(index: int, path: str, status: FileStatus, error: str) -> FileOutcome:
    """A file that could not be verified: an ERROR line, one errored testcase."""
    suite = ET.Element("testsuite", {"name": f"{SUITE_NAME} {path}", "tests": "1",
                                     "failures": "0", "errors": "1", "skipped": "0"})
    case = ET.SubElement(suite, "testcase", {"classname": "ctc.verify.read", "name": "read",
                                             "time": "0"})
    ET.SubElement(case, "error", {"message": error, "type": status.value}).text = error
    said = error.removeprefix(f"{path}: ")  # the path starts the line already
    return FileOutcome(index, path, status, f"ERROR {path}: {status.value}: {said}",
                       {"file": path, "status": status.value, "error": error},
                       ET.tostring(suite, encoding="unicode"), error)


def outcome_of_reports(index: int, path: str, source: dict, parts: Sequence[TrajectoryPart],
                       reports: Sequence[VerificationReport], *, with_document: bool = True,
                       with_junit: bool = True) -> FileOutcome:
    """A verified file: PASS or FAIL, its line, JSON entry and testsuite (the last two
    left empty when not asked for)."""
    status = FileStatus.PASS if all(r.passed for r in reports) else FileStatus.FAIL
    labels = [p.label for p in parts]
    document = (cast(dict, to_jsonable({"status": status.value,
                                        **file_document(source, parts, reports)}))
                if with_document else {})
    return FileOutcome(index, path, status, _line(path, source["format"], status, reports),
                       document, _file_suite(path, reports, labels) if with_junit else "")


def file_document(source: dict, parts: Sequence[TrajectoryPart],
                  reports: Sequence[VerificationReport]) -> dict:
    """A verified file as ``ctc verify FILE --json`` writes it: what was read and its one
    report, or (several trajectories) the verdict over all and one entry per message."""
    entries = [{"label": p.label, "details": dict(p.details), "notes": list(p.notes),
                **r.to_dict()} for p, r in zip(parts, reports)]
    if len(entries) == 1:
        return {**source, **entries[0]}
    return {**source, "passed": all(r.passed for r in reports), "messages": entries}


def _line(path: str, file_format: object, status: FileStatus,
          reports: Sequence[VerificationReport]) -> str:
    """PASS with the worst margin, or FAIL with the violations."""
    results = [r for report in reports for r in report.results]
    several = f", {len(reports)} trajectories" if len(reports) > 1 else ""
    head = f"{status.value.upper()} {path} ({file_format}{several})"
    if status is FileStatus.FAIL:
        bad = [r for r in results if not r.passed]
        named = "; ".join(f"{r.check} {r.subject}" + ("" if r.time_s is None else
                                                       f" t={r.time_s:.6g} s")
                          for r in bad[:VIOLATIONS_SHOWN])
        more = f"; {len(bad) - VIOLATIONS_SHOWN} more" if len(bad) > VIOLATIONS_SHOWN else ""
        return f"{head}: {len(bad)} violations of spec {reports[0].spec.name!r} ({named}{more})"
    limited = [r for r in results if r.limit is not None and r.margin is not None]
    if not limited:
        return f"{head}: {len(results)} results within spec {reports[0].spec.name!r}"
    worst = min(limited, key=lambda r: r.margin)
    return (f"{head}: {len(results)} results within spec {reports[0].spec.name!r}, worst "
            f"margin {100.0 * worst.margin:.4g}% ({worst.check} {worst.subject})")


def _file_suite(path: str, reports: Sequence[VerificationReport], labels: list[str]) -> str:
    """One testsuite named by the path; a file of several trajectories has every one's
    testcases, each name prefixed by its part."""
    document = ET.fromstring(reports_to_junit_xml([(r, path, label)
                                                   for r, label in zip(reports, labels)]))
    suites = document.findall("testsuite")
    if len(suites) == 1:
        return ET.tostring(suites[0], encoding="unicode")
    merged = ET.Element("testsuite", {"name": f"{SUITE_NAME} {path}"})
    properties = suites[0].find("properties")
    if properties is not None:
        for prop in properties.findall("property"):
            if prop.get("name") == "part":  # each testcase names its part instead
                properties.remove(prop)
        merged.append(properties)
    for suite, label in zip(suites, labels):
        for case in suite.findall("testcase"):
            case.set("name", f"{label}: {case.get('name')}")
            merged.append(case)
    for key in ("tests", "failures", "errors", "skipped"):
        merged.set(key, str(sum(int(s.get(key, "0")) for s in suites)))
    return ET.tostring(merged, encoding="unicode")
