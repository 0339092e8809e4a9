"""``ctc verify PATH...`` on several files or directories: one line per file and a summary.

Exit 0 when every file passes, 1 when any violates its spec, 2 when any could not be read
(the others are still verified and reported).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterable

from verification.batch.file_results import FileOutcome, FileStatus
from verification.batch.files import FileCheck


def run_many(args: argparse.Namespace) -> int:
    from ctc.core.files import write_text_atomic
    from verification.batch.engine import EngineKind, make_engine
    from verification.batch.files import FileItem, collect_files
    from verification.cli.commands._common import require_output_directory, restore_interrupt

    restore_interrupt()
    require_output_directory(args.json)
    require_output_directory(args.junit)
    check = dataclasses.replace(file_check_of(args), json_entries=bool(args.json),
                                junit_suites=bool(args.junit))
    check.build()  # a bad spec or waypoints file is refused before any worker starts
    items = [FileItem(i, p) for i, p in enumerate(collect_files(list(args.paths)))]
    with make_engine(EngineKind.LOCAL, min(args.jobs, len(items))) as engine:
        engine.start(check)
        outcomes = print_in_order(engine.results(items))
    summary = summarise(outcomes)
    sys.stdout.write(summary_line(summary, args.spec))
    if args.json:
        document = {"passed": summary["fail"] == 0 and summary["errors"] == 0,
                    "summary": summary, "files": [o.document for o in outcomes]}
        write_text_atomic(args.json, json.dumps(document, indent=1) + "\n")
    if args.junit:
        write_text_atomic(args.junit, outcomes_to_junit_xml(outcomes))
    if summary["errors"]:
        return 2
    return 1 if summary["fail"] else 0


def print_in_order(results: Iterable[FileOutcome]) -> list[FileOutcome]:
    """Every outcome in file order, each line printed as soon as those before it are (the
    workers finish files out of order)."""
    outcomes: list[FileOutcome] = []
    waiting: dict[int, FileOutcome] = {}

    def emit(outcome: FileOutcome) -> None:
        outcomes.append(outcome)
        sys.stdout.write(f"{outcome.line}\n")

    for outcome in results:
        waiting[outcome.index] = outcome
        while len(outcomes) in waiting:
            emit(waiting.pop(len(outcomes)))
        sys.stdout.flush()
    for index in sorted(waiting):  # none when every file was answered, as engines do
        emit(waiting[index])
    return outcomes


def file_check_of(args: argparse.Namespace) -> FileCheck:
    """How ``ctc verify``'s options read and check every file."""
    return FileCheck(spec=args.spec, tolerance_rel=args.tolerance_rel,
                     file_format=args.file_format, signal=args.signal, topic=args.topic,
                     waypoints=args.waypoints, require_rest=args.require_rest)


def summarise(outcomes: list[FileOutcome]) -> dict[str, int]:
    """Files per status, and ``errors``: unreadable plus crashed."""
    counts = {status.value: 0 for status in FileStatus}
    for outcome in outcomes:
        counts[outcome.status.value] += 1
    return {"files": len(outcomes), **counts, "errors": sum(o.is_error for o in outcomes)}


def summary_line(summary: dict[str, int], spec: str) -> str:
    return (f"{summary['files']} files against spec {spec!r}: {summary['pass']} pass, "
            f"{summary['fail']} fail, {summary['unreadable']} unreadable, "
            f"{summary['crashed']} crashed\n")


def outcomes_to_junit_xml(outcomes: list[FileOutcome]) -> str:
    """Every file as one JUnit XML document, one testsuite per file."""
    from verification.junit import SUITE_NAME

    root = ET.Element("testsuites", {"name": SUITE_NAME})
    root.extend(ET.fromstring(o.junit_suite) for o in outcomes)
    for key in ("tests", "failures", "errors"):
        root.set(key, str(sum(int(s.get(key, "0")) for s in root)))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") \
        + "\n"
