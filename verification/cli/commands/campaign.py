"""``ctc campaign``: plan and verify N seeded random tasks, one JSON line each."""

from __future__ import annotations

import argparse
import sys
import time

from verification.cli.commands._common import (
    add_tolerance_argument,
    non_negative_int,
    positive_int,
)

HELP = ("plan and verify N seeded random tasks on local processes or a Ray cluster, one JSON "
        "line per task")
ORDER = 25
PLANNERS = ("traditional", "improved", "drake", "toppra")
# Seconds between two progress lines on stderr.
PROGRESS_PERIOD_S = 2.0


def fraction(text: str) -> float:
    """argparse type: a number in [0, 1]."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1], got {text!r}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--tasks", type=positive_int, required=True, metavar="N",
                        help="how many tasks")
    parser.add_argument("--seed", type=non_negative_int, default=0, metavar="S",
                        help="the campaign's seed; task i's seed is drawn from S and i only "
                             "(default: 0)")
    parser.add_argument("--spec", default="random",
                        help="random (limits drawn per task, default), a built-in spec "
                             "(table2, table2-derated, payload5) or a .toml file")
    parser.add_argument("--planner", choices=PLANNERS, default="improved",
                        help="which planner (default: improved)")
    parser.add_argument("--waypoints-min", type=positive_int, default=2, metavar="N",
                        help="fewest waypoints of a task (default: 2)")
    parser.add_argument("--waypoints-max", type=positive_int, default=8, metavar="N",
                        help="most waypoints of a task (default: 8)")
    parser.add_argument("--near-limits", type=fraction, default=0.0, metavar="FRACTION",
                        help="share of tasks whose waypoints have two or three joints within "
                             "1-8%% of a range end (default: 0)")
    add_tolerance_argument(parser)
    parser.add_argument("--jobs", type=positive_int, default=1, metavar="N",
                        help="workers: local processes, or Ray actors (default: 1)")
    parser.add_argument("--engine", choices=["local", "ray"], default="local",
                        help="local process pool (default) or Ray")
    parser.add_argument("--address", metavar="ADDR",
                        help="Ray: the cluster to join (auto, ray://host:10001); default: a "
                             "local cluster of --jobs workers")
    parser.add_argument("--out", required=True, metavar="FILE.jsonl",
                        help="the records, one JSON line per task, appended as they complete")
    parser.add_argument("--resume", action="store_true",
                        help="finish the campaign in --out: skip the seeds already there")


def run(args: argparse.Namespace) -> int:
    from ctc.errors import InputFileError
    from verification.batch.campaign import run_campaign
    from verification.batch.engine import EngineKind, make_engine
    from verification.batch.summary import format_tally
    from verification.batch.tasks import CampaignSettings
    from verification.cli.commands._common import require_output_directory, restore_interrupt

    restore_interrupt()
    require_output_directory(args.out)
    if args.address is not None and args.engine != "ray":
        raise InputFileError("--address applies to --engine ray only", path=args.address)
    settings = CampaignSettings(tasks=args.tasks, seed=args.seed, spec=args.spec,
                                planner=args.planner, waypoints_min=args.waypoints_min,
                                waypoints_max=args.waypoints_max,
                                near_limits_fraction=args.near_limits,
                                tolerance_rel=args.tolerance_rel)
    if settings.spec != "random":
        from verification.batch.tasks import fixed_spec

        fixed_spec(settings.spec)  # a bad spec is refused before any worker starts
    with make_engine(EngineKind(args.engine), args.jobs, args.address) as engine:
        outcome = run_campaign(settings, args.out, engine, resume=args.resume,
                               progress=_progress_printer())
    if outcome.dropped_partial_line:
        sys.stderr.write(f"campaign: dropped a partial last line of {args.out} (redone)\n")
    lines = format_tally(outcome.tally, outcome.ran, outcome.elapsed_s)
    lines.append(f"workers: {args.jobs} ({args.engine}), start-up {outcome.start_up_s:.2f} s")
    if args.tolerance_rel is not None:
        lines.append(f"verified with a relative tolerance of {args.tolerance_rel:g} of each "
                     f"limit")
    verdict = ("FAIL: a plan broke a limit or a task crashed" if outcome.tally.failed else
               "PASS: every planned task within its limits (refusals counted above)")
    sys.stdout.write("\n".join([*lines, verdict]) + f"\n-> {args.out}\n")
    return 1 if outcome.tally.failed else 0


def _progress_printer():
    """A progress callback that prints one line on stderr every few seconds and at the end."""
    last = [time.monotonic()]
    begin = time.monotonic()

    def progress(done: int, total: int, tally) -> None:
        now = time.monotonic()
        if done < total and now - last[0] < PROGRESS_PERIOD_S:
            return
        last[0] = now
        rate = done / (now - begin) if now > begin else 0.0
        sys.stderr.write(f"campaign: {done}/{total} tasks, {tally.violations} violations, "
                         f"{tally.refused} refused, {tally.crashed} crashed, "
                         f"{rate:.3g} tasks/s\n")
        sys.stderr.flush()

    return progress
