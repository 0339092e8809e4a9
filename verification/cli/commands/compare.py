"""``ctc compare``: every planner on one problem, each output verified, one table."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from verification.cli.commands._common import (
    add_problem_arguments,
    positive_int,
    problem_from_args,
    require_safe_outputs,
)

if TYPE_CHECKING:
    from ctc.planners.base import Planner, PlannerKind

HELP = "run every planner on one problem, verify each output, print and write a table"
ORDER = 30

_PLANNER_NAMES = ("traditional", "improved", "drake", "toppra")


def _planner_list(text: str) -> tuple[str, ...]:
    names = tuple(dict.fromkeys(x.strip() for x in text.split(",") if x.strip()))
    unknown = [x for x in names if x not in _PLANNER_NAMES]
    if not names or unknown:
        raise argparse.ArgumentTypeError(
            f"expected a comma-separated list of {', '.join(_PLANNER_NAMES)}; got {text!r}")
    return names


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_problem_arguments(parser)
    parser.add_argument("--planners", type=_planner_list, default=_PLANNER_NAMES,
                        metavar="LIST",
                        help="comma-separated planners to run (default: all four: "
                             + ",".join(_PLANNER_NAMES) + ")")
    parser.add_argument("--grid", type=positive_int, default=None, metavar="N",
                        help="grid intervals of the drake and toppra baselines "
                             "(default: their config's, 100)")
    parser.add_argument("--repeat", type=positive_int, default=1, metavar="N",
                        help="timed runs per planner after one warm-up; solve time is "
                             "their median (default: 1)")
    parser.add_argument("--drake-toppra", action="store_true",
                        help="add rows for Drake's own Toppra "
                             "(pydrake.multibody.optimization) on the same paths")
    parser.add_argument("--json", metavar="OUT", help="write the table and details as JSON")
    parser.add_argument("--strict", action="store_true",
                        help="exit 1 when any row violates a limit (default: only when a "
                             "planner fails)")


def run(args: argparse.Namespace) -> int:
    import json

    from ctc.core.files import write_text_atomic
    from ctc.planners.base import PlannerKind
    from ctc.planners.registry import make_planner
    from verification.analysis.compare import compare, format_comparison

    require_safe_outputs({"--json": args.json},
                         {"--waypoints": args.waypoints, "--spec": args.spec})
    problem = problem_from_args(args)
    configs = _grid_configs(args.grid) if args.grid is not None else {}
    planners: dict[PlannerKind, Planner] = {
        kind: make_planner(kind, configs[kind])
        for kind in (PlannerKind.DRAKE, PlannerKind.TOPPRA) if kind in configs}
    extras = []
    if args.drake_toppra:
        extras.append(make_planner(PlannerKind.DRAKE_TOPPRA,
                                   configs.get(PlannerKind.DRAKE_TOPPRA)))
    comparison = compare(problem, tuple(PlannerKind(x) for x in args.planners),
                         repeat=args.repeat, planners=planners, extra_planners=extras)
    sys.stdout.write(format_comparison(comparison))
    if args.json:
        write_text_atomic(args.json, json.dumps(comparison.to_dict(), indent=1) + "\n")
    if comparison.failed:
        return 1
    if args.strict and any(not r.passed for r in comparison.rows):
        return 1
    return 0


def _grid_configs(intervals: int) -> dict[PlannerKind, object]:
    """The configurations of the path-following baselines on ``intervals`` grid intervals."""
    from ctc.planners.base import PlannerKind
    from ctc.planners.baselines.drake_socp import DrakeToppConfig
    from ctc.planners.baselines.drake_toppra import DrakeToppraConfig
    from ctc.planners.baselines.toppra import ToppraConfig

    return {PlannerKind.DRAKE: DrakeToppConfig(grid_intervals=intervals),
            PlannerKind.TOPPRA: ToppraConfig(grid_intervals=intervals),
            PlannerKind.DRAKE_TOPPRA: DrakeToppraConfig(grid_intervals=intervals)}
