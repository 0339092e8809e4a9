"""Arguments and helpers shared by the subcommands that take a planning problem."""

from __future__ import annotations

import argparse
import math
import signal
import threading
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ctc.core.problem import PlanningProblem


def _int_at_least(text: str, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or value < minimum:
        raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _int_at_least(text, 1)


def non_negative_int(text: str) -> int:
    """argparse type: an integer >= 0."""
    return _int_at_least(text, 0)


def relative_tolerance(text: str) -> float:
    """argparse type: a fraction in [0, 1)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1), e.g. 1e-6, got "
                                         f"{text!r}") from None
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1), e.g. 1e-6, got "
                                         f"{text!r}")
    return value


def add_tolerance_argument(parser: argparse.ArgumentParser) -> None:
    """``--tolerance-rel X``: the relative slack on every limit the verification allows."""
    parser.add_argument("--tolerance-rel", type=relative_tolerance, default=None, metavar="X",
                        help="accept a relative slack X (a fraction, e.g. 1e-6) on every "
                             "limit on top of the spec's absolute tolerance (default: the "
                             "spec's, strict 0 for the built-in specs)")


def restore_interrupt() -> None:
    """Let Ctrl-C (SIGINT) raise KeyboardInterrupt here even when the command was started
    in the background: a shell starts background jobs with SIGINT ignored, and Python
    then installs no handler. Workers ignore it; this process stops them."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.default_int_handler)


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not value > 0.0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def non_negative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not value >= 0.0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


# Sane bounds of the options: beyond them a value is a typo, not a request (and would ask
# for more memory or precision than there is).
MAX_SEED = 2**32 - 1  # Drake's RandomGenerator takes a 32-bit seed
MAX_RATE_HZ = 1e6
MAX_PAYLOAD_KG = 1e3


def _bounded_float(text: str, low: float, high: float, unit: str, *,
                   open_low: bool) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    inside = (value > low if open_low else value >= low) and value <= high
    if not inside:
        bracket = "(" if open_low else "["
        raise argparse.ArgumentTypeError(f"expected a number in {bracket}{low:g}, {high:g}]"
                                         f"{unit}, got {text!r}")
    return value


def seed_int(text: str) -> int:
    """argparse type: a random seed in [0, 2**32 - 1]."""
    value = _int_at_least(text, 0)
    if value > MAX_SEED:
        raise argparse.ArgumentTypeError(f"expected an integer in [0, {MAX_SEED}], got "
                                         f"{text!r}")
    return value


def rate_hz(text: str) -> float:
    """argparse type: a sample rate in (0, 1e6] Hz."""
    return _bounded_float(text, 0.0, MAX_RATE_HZ, " Hz", open_low=True)


def payload_kg(text: str) -> float:
    """argparse type: a flange payload in [0, 1000] kg."""
    return _bounded_float(text, 0.0, MAX_PAYLOAD_KG, " kg", open_low=False)


def add_problem_arguments(parser: argparse.ArgumentParser) -> None:
    """--waypoints, --spec, --payload and --jerk-max."""
    parser.add_argument("--waypoints", default="table1", metavar="table1|FILE.csv",
                        help="waypoints: the seed's table1 (default) or a q1..qn CSV [rad]")
    parser.add_argument("--spec", default="table2",
                        help="built-in spec (table2, table2-derated, payload5) or a .toml "
                             "file (default: table2)")
    parser.add_argument("--payload", type=payload_kg, metavar="KG",
                        help="override the spec's flange payload [kg]")
    parser.add_argument("--jerk-max", type=positive_float, metavar="X",
                        help="override the spec's jerk limit, every joint [rad/s^3]")


def problem_from_args(args: argparse.Namespace) -> PlanningProblem:
    """The planning problem the problem arguments describe."""
    # imported here: the problem's path module loads scipy, which every other command
    # (``ctc verify`` on a log first) would pay for at start-up
    from ctc.core.problem import PlanningProblem
    from ctc.core.spec import load_spec
    from ctc.core.waypoints import load_waypoints

    spec = load_spec(args.spec).with_overrides(payload_kg=args.payload,
                                                jerk_max_rad_s3=args.jerk_max)
    return PlanningProblem(load_waypoints(args.waypoints), spec)


def require_output_directory(path: str | None) -> None:
    """Fail before any work when an output file cannot be written where it is asked for
    (a directory, a missing or unwritable directory)."""
    from verification.outputs.paths import check_writable_place

    if path is not None:
        check_writable_place(path)


def require_safe_outputs(outputs: dict[str, str | None], inputs: dict[str, str | None],
                         ) -> None:
    """Fail before any work when an output cannot be written, is one of the inputs (after
    resolving links) or is named twice."""
    from verification.outputs.paths import check_output_paths

    check_output_paths(outputs, inputs)
