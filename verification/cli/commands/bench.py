"""``ctc bench``: speed, optimality and scaling of every planner, side by side in one run."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from verification.bench.sections import SECTION_NAMES, BenchSection, parse_sections
from verification.cli.commands._common import non_negative_int, seed_int
from verification.errors import ToolkitError

if TYPE_CHECKING:
    from verification.bench.config import BenchConfig

HELP = "benchmark every planner: planning time, optimality, scaling, verification speed"
ORDER = 70
DEFAULT_PLOT = "reports/bench.png"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", metavar="OUT", help="write every figure as JSON")
    parser.add_argument("--plot", metavar="OUT.png", default=DEFAULT_PLOT,
                        help=f"the figure (default: {DEFAULT_PLOT})")
    parser.add_argument("--quick", action="store_true",
                        help="few repeats, few problems, small sweeps (a smoke run; its "
                             "p99 is the largest of a few calls)")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress lines on stderr")
    parser.add_argument("--only", metavar="SECTION[,SECTION]", type=_sections,
                        help="measure only these parts: " + ", ".join(SECTION_NAMES))
    parser.add_argument("--random-tasks", metavar="N", type=non_negative_int,
                        help="how many random tasks (default: the preset's)")
    parser.add_argument("--random-seed", metavar="SEED", type=seed_int,
                        help="the first random task's seed (default 8000)")


def _sections(text: str) -> frozenset[BenchSection]:
    """argparse type: comma-separated bench section names."""
    try:
        return parse_sections(text)
    except ToolkitError:
        raise argparse.ArgumentTypeError(
            f"unknown section in {text!r}; the sections are "
            + ", ".join(SECTION_NAMES)) from None


def _config(args: argparse.Namespace) -> BenchConfig:
    """The preset (full or ``--quick``) with the flags' changes."""
    import dataclasses

    from verification.bench.config import BenchConfig

    config = BenchConfig.quick() if args.quick else BenchConfig()
    changes = {name: value for name, value in (("sections", args.only),
                                               ("random_tasks", args.random_tasks),
                                               ("random_seed", args.random_seed))
               if value is not None}
    return dataclasses.replace(config, **changes)


def run(args: argparse.Namespace) -> int:
    import json

    from ctc.core.files import write_text_atomic
    from verification.bench.report import format_report, plot_report
    from verification.bench.run import run_bench
    from verification.cli.commands._common import require_output_directory

    require_output_directory(args.json)
    require_output_directory(args.plot)
    config = _config(args)

    def progress(line: str) -> None:
        sys.stderr.write(line + "\n")
        sys.stderr.flush()

    result = run_bench(config, None if args.quiet else progress)
    sys.stdout.write(format_report(result))
    if args.json:
        write_text_atomic(args.json, json.dumps(result.to_dict(), indent=1,
                                                allow_nan=False) + "\n")
    plot_report(result, args.plot)
    written = ", ".join(x for x in (args.json, args.plot) if x)
    sys.stdout.write(f"wrote {written}\n")
    if result.crashes:
        sys.stderr.write(f"ctc bench: {len(result.crashes)} planner run(s) crashed (see "
                         "above)\n")
        return 1
    return 0
