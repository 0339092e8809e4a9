"""``ctc plan``: one planner on one problem; the trajectory to a file, a summary as JSON."""

from __future__ import annotations

import argparse
import sys

from verification.cli.commands._common import (
    add_problem_arguments,
    positive_float,
    positive_int,
    problem_from_args,
    rate_hz,
    require_safe_outputs,
)

HELP = ("plan a trajectory with one planner, verify it, write it as JSON (exact), CSV, a ROS 2 "
        "JointTrajectory (YAML) or a URScript servo program")
ORDER = 10
PLANNERS = ("traditional", "improved", "drake", "toppra")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--planner", choices=PLANNERS, default="improved",
                        help="which planner (default: improved)")
    add_problem_arguments(parser)
    parser.add_argument("--out", required=True,
                        metavar="FILE.json|FILE.csv|FILE.yaml|FILE.script",
                        help="trajectory output: .json exact polynomial, .csv samples, .yaml "
                             "a ROS 2 JointTrajectory of every sample, .script a URScript "
                             "servoj program")
    parser.add_argument("--rate", type=rate_hz, default=500.0, metavar="HZ",
                        help="sample rate of a CSV, YAML or URScript output, last instant "
                             "included (default: 500)")
    parser.add_argument("--servoj-lookahead", type=positive_float, default=None, metavar="S",
                        help="URScript: servoj lookahead_time in [0.03, 0.2] s (default: 0.1)")
    parser.add_argument("--servoj-gain", type=positive_float, default=None, metavar="G",
                        help="URScript: servoj gain in [100, 2000] (default: 300)")
    parser.add_argument("--json", metavar="OUT", help="write the summary as JSON")
    parser.add_argument("--repeat", type=positive_int, default=1, metavar="N",
                        help="timed runs after one warm-up; solve_time_s is their median "
                             "(default: 1, no warm-up)")


def run(args: argparse.Namespace) -> int:
    import json

    from ctc.core.files import write_text_atomic
    from ctc.errors import PlanningError
    from ctc.planners.registry import make_planner
    from verification.analysis.planning import plan_summary, timed_plan
    from verification.outputs.writers import output_format, write_plan

    fmt = output_format(args.out)
    servoj = _servoj_settings(args, fmt)
    require_safe_outputs({"--out": args.out, "--json": args.json},
                         {"--waypoints": args.waypoints, "--spec": args.spec})
    problem = problem_from_args(args)
    planner = make_planner(args.planner)
    try:
        result, solve_times = timed_plan(planner, problem, args.repeat)
    except PlanningError as exc:
        if args.json:
            write_text_atomic(args.json, json.dumps(plan_summary(problem, None, [], exc),
                                                    indent=1) + "\n")
        raise
    summary = plan_summary(problem, result, solve_times)
    write_plan(result.trajectory, args.out, args.rate, servoj,
               [f"ctc plan: planner {result.planner}, spec {problem.spec.name!r}, waypoints "
                f"{problem.waypoints.name!r} ({args.waypoints})"])
    if args.json:
        write_text_atomic(args.json, json.dumps(summary, indent=1) + "\n")
    verdict = "PASS" if summary["verification"]["passed"] else "FAIL"
    sys.stdout.write(
        f"{summary['planner']}: {summary['status']}, duration {summary['duration_s']:.6f} s, "
        f"solve {summary['solve_time_s'] * 1e3:.2f} ms, verification {verdict}"
        f" ({summary['verification']['violations']} violations) -> {args.out}\n")
    for note in summary["notes"]:
        sys.stdout.write(f"  note: {note}\n")
    return 0 if summary["verification"]["passed"] else 1


def _servoj_settings(args: argparse.Namespace, fmt):
    """The URScript settings (None for the other outputs); the servoj options apply to a
    .script output only."""
    from ctc.errors import InputFileError
    from verification.outputs.urscript import ServojSettings
    from verification.outputs.writers import PlanOutputFormat

    given = {k: v for k, v in (("lookahead_time_s", args.servoj_lookahead),
                               ("gain", args.servoj_gain)) if v is not None}
    if fmt is not PlanOutputFormat.URSCRIPT:
        if given:
            raise InputFileError("--servoj-lookahead and --servoj-gain apply to a URScript "
                                 "output (.script) only", path=args.out)
        return None
    return ServojSettings(rate_hz=args.rate, **given)
