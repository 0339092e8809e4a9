"""The ``ctc`` command line: one subcommand per module in :mod:`verification.cli.commands`.

Exit codes: 0 success; 1 a verdict or plan failed (limits violated, infeasible); 2 the input
could not be read or is invalid; 3 an internal error (a bug). Errors print one line on
stderr, never a traceback unless ``--debug`` asks for one.
"""

from __future__ import annotations

import argparse
import importlib
import io
import os
import pkgutil
import sys
import traceback
from collections.abc import Sequence
from types import ModuleType

from ctc.errors import PlanningError
from ur5e.errors import ToolkitError
from verification.cli import commands

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a reader that quit early
DEBUG_HELP = "print the traceback of an internal error"


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line and exits 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def command_modules() -> list[ModuleType]:
    """Every subcommand module, in the order its ``ORDER`` constant gives."""
    modules = [importlib.import_module(f"{commands.__name__}.{info.name}")
               for info in pkgutil.iter_modules(commands.__path__) if not info.name.startswith("_")]
    return sorted(modules, key=lambda m: (getattr(m, "ORDER", 99), m.__name__))


def build_parser() -> OneLineParser:
    parser = OneLineParser(
        prog="ctc",
        description="Time-optimal trajectory planning for the UR5e, verified against limits.",
    )
    parser.add_argument("--debug", action="store_true", help=DEBUG_HELP)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    for module in command_modules():
        name = module.__name__.rsplit(".", 1)[-1]
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        # also after the subcommand; SUPPRESS keeps a --debug given before it
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help=DEBUG_HELP)
        p.set_defaults(run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ctc`` console script; returns the exit code.

    The one guard of every subcommand: a toolkit error (bad input, a failed plan) is one
    line and exit 2 (1 for a failed plan); anything else is a bug: one line naming it, a
    hint, exit 3 (``--debug`` adds the traceback).
    """
    _tolerate_unencodable_output()
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = int(args.run(args))
    except ToolkitError as exc:
        sys.stderr.write(f"ctc {args.command}: error: {one_line(exc)}\n")
        code = exit_code_for(exc)
    except KeyboardInterrupt:
        sys.stderr.write(f"ctc {args.command}: interrupted\n")
        code = EXIT_INTERRUPTED
    except BrokenPipeError:  # ``ctc verify ... | head``: the reader has what it wanted
        _silence_stdout()
        code = EXIT_BROKEN_PIPE
    except Exception as exc:  # the guard: a bug, never a traceback unless asked
        if args.debug:
            traceback.print_exc(file=sys.stderr)
        sys.stderr.write(f"ctc {args.command}: internal error: {type(exc).__name__}: "
                         f"{one_line(exc)} (a bug; run with --debug for the traceback)\n")
        code = EXIT_INTERNAL
    return code


def one_line(exc: BaseException, limit: int = 500) -> str:
    """The exception's message on one line, shortened to ``limit`` characters."""
    text = " ".join(str(exc).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, io.UnsupportedOperation):
        pass  # not a real file (a test's capture): nothing will be flushed to a pipe


def _tolerate_unencodable_output() -> None:
    """File names that are not UTF-8 reach the messages as lone surrogates: print them
    escaped instead of failing on them."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            reconfigure(errors="backslashreplace")


def exit_code_for(exc: ToolkitError) -> int:
    """1 when valid input led to a failed plan, 2 when the input itself is bad."""
    return EXIT_FAILED if isinstance(exc, PlanningError) else EXIT_BAD_INPUT


def run() -> None:
    raise SystemExit(main())


if __name__ == "__main__":
    run()
