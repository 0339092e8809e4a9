"""``ctc verify FILE``: check a trajectory file against a spec; exit 1 on any violation."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from verification.cli.commands._common import add_tolerance_argument, positive_int

HELP = ("verify a trajectory file (exact JSON, CSV samples, UR RTDE log, ROS 2 YAML, ROS bag, "
        "URScript) against a spec")
ORDER = 20


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("paths", nargs="+", metavar="PATH",
                        help="trajectory: exact .json, CSV t,q1..qn[,qd..][,qdd..], "
                             "a UR RTDE recorder log, a ROS 2 JointTrajectory as "
                             "YAML, a ROS bag, or a URScript servo program; several files "
                             "or directories (searched recursively) are verified one by one")
    parser.add_argument("--jobs", type=positive_int, default=1, metavar="N",
                        help="several files: verify them on N local processes (default: 1)")
    parser.add_argument("--spec", default="table2",
                        help="built-in spec (table2, table2-derated, payload5) or a .toml "
                             "file (default: table2)")
    parser.add_argument("--format", dest="file_format", default="auto",
                        choices=["auto", "json", "csv", "rtde", "ros-yaml", "rosbag",
                                 "urscript"],
                        help="file format (default: auto, by extension and header)")
    parser.add_argument("--topic", metavar="NAME",
                        help="ROS bags: the topic to verify, JointState or JointTrajectory "
                             "(default: the bag's only topic of those types)")
    add_tolerance_argument(parser)
    parser.add_argument("--signal", choices=["target", "actual"], default=None,
                        help="RTDE logs: verify the target (default) or the actual signal")
    parser.add_argument("--waypoints", metavar="table1|FILE.csv",
                        help="also check that these waypoints are reached, in order")
    parser.add_argument("--require-rest", action="store_true",
                        help="also check zero velocity at the start and the end")
    parser.add_argument("--json", metavar="OUT", help="write every result as JSON")
    parser.add_argument("--junit", metavar="OUT",
                        help="write JUnit XML, one testcase per check and joint")
    parser.add_argument("--all", action="store_true",
                        help="print every result, not only the worst joint of each check")


def run(args: argparse.Namespace) -> int:
    if len(args.paths) > 1 or (Path(args.paths[0]).is_dir() and not _is_bag(args.paths[0])):
        from verification.cli.commands._verify_many import run_many

        return run_many(args)
    args.file = args.paths[0]
    return _run_one(args)


def _is_bag(path: str) -> bool:
    from verification.inputs.exchange import recognised_by_path

    return recognised_by_path(path) is not None


def _run_one(args: argparse.Namespace) -> int:
    import json

    from ctc.core.files import write_text_atomic
    from verification.batch.files import FileChecker
    from verification.cli.commands._common import require_safe_outputs
    from verification.cli.commands._verify_many import file_check_of
    from verification.junit import reports_to_junit_xml

    require_safe_outputs({"--json": args.json, "--junit": args.junit},
                         {"trajectory": args.file, "--spec": args.spec,
                          "--waypoints": args.waypoints})
    verified = FileChecker(file_check_of(args)).verify_file(args.file, strict_options=True)
    source, parts, reports = verified.source, verified.parts, verified.reports
    outputs = []
    if args.json:
        outputs.append((args.json, json.dumps(_json_document(source, parts, reports),
                                              indent=1) + "\n"))
    if args.junit:
        outputs.append((args.junit, reports_to_junit_xml(
            [(report, args.file, part.label) for part, report in zip(parts, reports)])))
    for part, report in zip(parts, reports):
        sys.stdout.write(format_report(report, args.file, {**source, "part": part.label,
                                                           "notes": part.notes},
                                       every=args.all))
    if len(parts) > 1:
        sys.stdout.write(_overall_verdict(parts, reports))
    for path, text in outputs:
        write_text_atomic(path, text)
    return 0 if all(report.passed for report in reports) else 1


def _json_document(source: dict, parts, reports) -> object:
    """One report as before (with the reader's notes); several as a list of messages."""
    from ctc.core.files import to_jsonable
    from verification.batch.file_results import file_document

    return to_jsonable(file_document(source, parts, reports))


def _overall_verdict(parts, reports) -> str:
    failed = [p.label for p, r in zip(parts, reports) if not r.passed]
    if not failed:
        return f"PASS: all {len(parts)} messages within spec {reports[0].spec.name!r}\n"
    return (f"FAIL: {len(failed)} of {len(parts)} messages violate spec "
            f"{reports[0].spec.name!r}: {'; '.join(failed)}\n")


def _finite(x: float | None) -> bool:
    return x is not None and x == x and x not in (float("inf"), float("-inf"))


def _number(x: float | None) -> str:
    return f"{x:.7g}" if _finite(x) else "-"


def _time(x: float | None) -> str:
    return f"{x:.4f}" if _finite(x) else "-"


def _percent(margin: float) -> str:
    if not _finite(margin):
        return "-"
    value = 100.0 * margin
    if value != 0.0 and (abs(value) >= 1e4 or abs(value) < 0.01):
        return f"{value:.2e}%"
    return f"{value:.2f}%"


def rows_to_print(report, every: bool) -> list:
    """The worst result of each check, then every other failed one (all with ``every``)."""
    if every:
        return list(report.results)
    rows = []
    for name in report.check_names:
        results = report.results_for(name)
        worst = min(results, key=lambda r: r.margin)
        rows.append(worst)
        rows.extend(r for r in results if not r.passed and r is not worst)
    return rows


def _describe_input(report) -> str:
    s = report.input_summary
    span = f"t {s['start_time_s']:.4f}..{s['end_time_s']:.4f} s"
    if s.get("kind") == "samples":
        sources = s.get("derivative_sources", {})
        deriv = "; ".join(f"{k}: {v}" for k, v in sources.items() if k != "jerk")
        return f"{s['samples']} samples at {s['mean_rate_hz']:.4g} Hz mean, {span}; {deriv}"
    return (f"piecewise polynomial, {s['segments']} segments of degree {s['degree']}, "
            f"{span}")


_TOLERANCE_UNITS = {"position_rad": "rad", "velocity_rad_s": "rad/s",
                    "acceleration_rad_s2": "rad/s^2", "jerk_rad_s3": "rad/s^3",
                    "torque_Nm": "N m", "waypoint_rad": "rad"}


def _describe_tolerance(tolerance) -> str:
    relative = ("strict (relative 0)" if tolerance.relative == 0.0
                else f"relative {tolerance.relative:g} of each limit")
    absolute = ", ".join(f"{key.split('_')[0]} {value:g} {_TOLERANCE_UNITS[key]}"
                         for key, value in tolerance.absolute.items())
    return f"{relative}, on top of the spec's absolute {absolute}"


def _describe_impact(report) -> str:
    impact = report.impact
    j = int(impact.peak_jerk_rad_s3.argmax())
    text = (f"impact: peak jerk {impact.peak_jerk_rad_s3[j]:.4g} rad/s^3 "
            f"({impact.joint_names[j]}, t={impact.peak_jerk_time_s[j]:.4f} s, "
            f"{impact.method.value})")
    if impact.jump_times_s.size == 0:
        return text + "; no breaks, so no acceleration jumps"
    jumps = impact.max_acceleration_jump_rad_s2
    k = int(jumps.argmax())
    return (text + f"; largest acceleration jump at a break {jumps[k]:.4g} rad/s^2 "
            f"({impact.joint_names[k]}, {impact.jump_times_s.size} breaks)")


def format_report(report, path: str, source: dict, every: bool = False) -> str:
    """The short table ``ctc verify`` prints, with the verdict on the last line."""
    signal = f", signal {source['signal']}" if "signal" in source else ""
    topic = f", topic {source['topic']}" if "topic" in source else ""
    part = f": {source['part']}" if source.get("part") else ""
    lines = [f"ctc verify {path} ({source['format']}{signal}{topic}){part} against spec "
             f"{report.spec.name!r}", f"input: {_describe_input(report)}"]
    lines.extend(f"note: {note}" for note in source.get("notes", ()))
    lines.append(f"tolerance: {_describe_tolerance(report.spec.tolerance)}")
    from verification.checks.consistency import consistency_tolerances

    lines.extend(f"consistency: {rule}" for rule in consistency_tolerances(report.results))
    header = ("check", "joint", "result", "worst", "limit", "unit", "margin", "t [s]", "method")
    table = [header]
    for r in rows_to_print(report, every):
        table.append((r.check, r.subject, "PASS" if r.passed else "FAIL", _number(r.worst_value),
                      _number(r.limit), r.unit, _percent(r.margin), _time(r.time_s),
                      r.method.value))
    widths = [max(len(row[c]) for row in table) for c in range(len(header))]
    for row in table:
        lines.append("  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip())
    for skipped in report.skipped:
        lines.append(f"skipped {skipped.check}: {skipped.reason}")
    lines.append(_describe_impact(report))
    lines.append(_verdict(report))
    return "\n".join(lines) + "\n"


_LIMIT_CHECKS = ("position", "velocity", "acceleration", "acceleration_derated", "jerk",
                 "torque")


def _verdict(report) -> str:
    if report.passed:
        util = ", ".join(f"{name} {value:.4g}" for name, value in report.utilisation().items()
                         if name in _LIMIT_CHECKS)
        return (f"PASS: {len(report.results)} results within spec {report.spec.name!r} "
                f"(peak utilisation: {util})")
    by_check: dict[str, list[str]] = {}
    for r in report.violations:
        when = "" if r.time_s is None else f" t={r.time_s:.6g} s"
        by_check.setdefault(r.check, []).append(f"{r.subject}{when}")
    parts = "; ".join(f"{check}: {', '.join(items)}" for check, items in by_check.items())
    return f"FAIL: {len(report.violations)} violations of spec {report.spec.name!r} ({parts})"
