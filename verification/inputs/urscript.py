"""URScript servo programs read back as the stream of joint targets the robot is sent.

What is read: an optional ``movej(q, ...)`` to the first point, then consecutive
``servoj(q, a, v, t=0.002, lookahead_time=0.1, gain=300)`` lines (keyword or positional
arguments, ``q`` a literal list of six joint positions [rad]), then optionally ``stopj`` or
``stopl``. The movej target is the first sample at t = 0 (the arm is at rest there when
the stream starts) and each servoj target is reached ``t`` after the previous one, so the
samples are what the controller is told to follow; their velocities and accelerations are
estimated by finite differences.

Anything that would make the stream depend on more than the text is refused with its line:
loops and conditions (``while``, ``if``, ``for``, ``thread``), another motion or timing
command inside the stream (``movel``, ``speedj``, ``sleep``, ``sync``, ...), a target that is
a variable or a pose, a servoj ``lookahead_time`` outside [0.03, 0.2] s or ``gain`` outside
[100, 2000] (the controller refuses those), more than one ``def``. Other statements
(``textmsg``, ``set_digital_out``, assignments) do not move the arm and are passed over.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ctc.core.samples import TrajectorySamples
from ctc.errors import InputFileError
from verification.inputs.parts import DEFAULT_READ_OPTIONS, ReadOptions, TrajectoryPart
from verification.inputs.text_files import read_text

UR_JOINTS = 6
LOOKAHEAD_RANGE_S = (0.03, 0.2)
GAIN_RANGE = (100.0, 2000.0)
SERVOJ_DEFAULTS = {"t": 0.002, "lookahead_time": 0.1, "gain": 300.0}
SERVOJ_PARAMETERS = ("q", "a", "v", "t", "lookahead_time", "gain")
MOVEJ_PARAMETERS = ("q", "a", "v", "t", "r")
SCRIPT_SUFFIXES = (".script", ".urscript")
STOPS = ("stopj", "stopl")
# commands that move the arm or take time: inside the servoj stream they change its timing
MOTION_COMMANDS = ("movel", "movep", "movec", "speedj", "speedl", "servoc", "servol",
                   "sleep", "sync", "force_mode", "freedrive_mode", "teach_mode",
                   "position_deviation_warning", "movej")
FLOW_KEYWORDS = ("while", "if", "elif", "else", "for", "thread", "run", "join", "kill",
                 "return", "break", "continue")
_CALL = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\s*\((.*)\)\s*$")
_WORD = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\b")


def recognises_path(path: Path) -> bool:
    """A ``.script`` or ``.urscript`` file."""
    return path.suffix.lower() in SCRIPT_SUFFIXES


def recognises_text(text: str) -> bool:
    """Text that calls ``servoj(``."""
    return re.search(r"^\s*servoj\s*\(", text, flags=re.MULTILINE) is not None


@dataclass(frozen=True)
class ServoStream:
    """What a servo program commands: targets (K, 6) [rad] at times (K,) [s], the servoj
    lines' lookahead_time [s] and gain as written, and the number of servoj lines."""

    time_s: np.ndarray
    position_rad: np.ndarray
    servoj_lines: int
    starts_with_movej: bool
    lookahead_time_s: tuple[float, ...]
    gain: tuple[float, ...]


def read_urscript(path: str | Path, options: ReadOptions = DEFAULT_READ_OPTIONS,
                  ) -> tuple[TrajectoryPart, ...]:
    """The q stream of a servo program (see the module docstring) as one trajectory."""
    return parse_urscript(read_text(path), str(path), options)


def parse_urscript(text: str, source: str, options: ReadOptions = DEFAULT_READ_OPTIONS,
                   ) -> tuple[TrajectoryPart, ...]:
    """:func:`read_urscript` on text already read (``source`` names it in errors)."""
    return (stream_part(parse_servo_stream(text, source)),)


def stream_part(stream: ServoStream) -> TrajectoryPart:
    """The stream as samples with estimated derivatives, and what the report should say."""
    samples = TrajectorySamples(stream.time_s, stream.position_rad)
    start = "the movej target and " if stream.starts_with_movej else ""
    periods = sorted(set(np.round(np.diff(stream.time_s), 12).tolist()))
    notes = (f"q stream of {stream.time_s.size} targets: {start}{stream.servoj_lines} servoj "
             f"targets, each reached its t after the previous (t = "
             f"{', '.join(f'{x:g}' for x in periods[:3])} s); velocities and accelerations "
             f"estimated",)
    details = {"servoj_lines": stream.servoj_lines, "starts_with_movej":
               stream.starts_with_movej, "servoj_t_s": periods[:3],
               "lookahead_time_s": sorted(set(stream.lookahead_time_s)),
               "gain": sorted(set(stream.gain))}
    return TrajectoryPart(samples, "", details, notes)


def _strip_comment(line: str) -> str:
    quoted = False
    for k, ch in enumerate(line):
        if ch == '"':
            quoted = not quoted
        elif ch == "#" and not quoted:
            return line[:k].strip()
    return line.strip()


def _split_arguments(text: str) -> list[str]:
    """Top-level comma-separated arguments (commas inside brackets stay)."""
    parts: list[str] = []
    current: list[str] = []
    depth = 0
    for ch in text:
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append("".join(current).strip())
            current = []
        else:
            current.append(ch)
    if "".join(current).strip():
        parts.append("".join(current).strip())
    return parts


def _arguments(text: str, names: tuple[str, ...], where: str, path: str,
               row: int) -> dict[str, str]:
    out: dict[str, str] = {}
    for k, argument in enumerate(_split_arguments(text)):
        key, sep, value = argument.partition("=")
        if sep and _WORD.fullmatch(key.strip()):
            name = key.strip()
            if name not in names:
                raise InputFileError(f"{where} has no argument {name!r} (it takes "
                                     f"{', '.join(names)})", path=path, row=row)
        elif k < len(names):
            name, value = names[k], argument
        else:
            raise InputFileError(f"{where} takes at most {len(names)} arguments", path=path,
                                 row=row)
        out[name] = value.strip()
    return out


def _number(text: str, what: str, path: str, row: int) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputFileError(f"{what} is not a number: {text!r}", path=path, row=row) from None
    if not np.isfinite(value):
        raise InputFileError(f"{what} is {value} (must be finite)", path=path, row=row)
    return value


def _joint_list(text: str | None, what: str, path: str, row: int) -> list[float]:
    if text is None:
        raise InputFileError(f"{what} has no target q", path=path, row=row)
    body = text.strip()
    if body.startswith("p["):
        raise InputFileError(f"{what} target is a pose (p[...]); the gate reads joint "
                             f"positions", path=path, row=row)
    if not (body.startswith("[") and body.endswith("]")):
        raise InputFileError(f"{what} target must be a literal list of {UR_JOINTS} joint "
                             f"positions, got {body[:40]!r}", path=path, row=row)
    cells = _split_arguments(body[1:-1])
    if len(cells) != UR_JOINTS:
        raise InputFileError(f"{what} target has {len(cells)} values, expected {UR_JOINTS}",
                             path=path, row=row)
    return [_number(c, f"{what} q[{j}]", path, row) for j, c in enumerate(cells)]


def _in_range(value: float, bounds: tuple[float, float], what: str, path: str,
              row: int) -> float:
    if not bounds[0] <= value <= bounds[1]:
        raise InputFileError(f"{what} {value:g} is outside [{bounds[0]:g}, {bounds[1]:g}] "
                             f"(the controller refuses it)", path=path, row=row)
    return value


class _StreamBuilder:
    """Collects the stream line by line and refuses what it cannot read."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.start: list[float] | None = None
        self.targets: list[list[float]] = []
        self.periods: list[float] = []
        self.lookahead: list[float] = []
        self.gains: list[float] = []
        self.stopped_at: int | None = None
        self.defs = 0

    def statement(self, line: str, row: int) -> None:
        word = _WORD.match(line)
        if word is None:
            return
        name = word.group(1)
        if name == "def":
            self.defs += 1
            if self.defs > 1:
                raise InputFileError("a second def: the gate reads a program of one function",
                                     path=self.path, row=row)
            return
        if name in FLOW_KEYWORDS:
            raise InputFileError(f"{name!r}: the gate reads straight-line servo programs "
                                 f"only (no loops, conditions or threads)", path=self.path,
                                 row=row)
        call = _CALL.match(line)
        if call is None:
            return
        self.call(name, call.group(2), row)

    def call(self, name: str, args: str, row: int) -> None:
        if name == "servoj":
            self.servoj(args, row)
        elif name == "movej" and not self.targets:
            values = _arguments(args, MOVEJ_PARAMETERS, "movej", self.path, row)
            self.start = _joint_list(values.get("q"), "movej", self.path, row)
        elif name in STOPS:
            if self.targets and self.stopped_at is None:
                self.stopped_at = row
        elif name in MOTION_COMMANDS:
            where = "inside the servoj stream" if self.targets else "before the servoj stream"
            raise InputFileError(f"{name} {where}: the gate reads one movej, then servoj "
                                 f"lines, then an optional stopj", path=self.path, row=row)

    def servoj(self, args: str, row: int) -> None:
        if self.stopped_at is not None:
            raise InputFileError(f"servoj after the stop at line {self.stopped_at}",
                                 path=self.path, row=row)
        values = _arguments(args, SERVOJ_PARAMETERS, "servoj", self.path, row)
        self.targets.append(_joint_list(values.get("q"), "servoj", self.path, row))
        given = {k: _number(values[k], f"servoj {k}", self.path, row)
                 if k in values else v for k, v in SERVOJ_DEFAULTS.items()}
        if not given["t"] > 0.0:
            raise InputFileError(f"servoj t {given['t']:g} must be > 0", path=self.path,
                                 row=row)
        self.periods.append(given["t"])
        self.lookahead.append(_in_range(given["lookahead_time"], LOOKAHEAD_RANGE_S,
                                        "servoj lookahead_time", self.path, row))
        self.gains.append(_in_range(given["gain"], GAIN_RANGE, "servoj gain", self.path, row))

    def stream(self) -> ServoStream:
        if not self.targets:
            raise InputFileError("no servoj lines: nothing the robot is sent to verify",
                                 path=self.path)
        targets = ([self.start] if self.start is not None else []) + self.targets
        steps = self.periods if self.start is not None else self.periods[1:]
        if len(targets) < 2:
            raise InputFileError("one target only (one servoj and no movej): need two to "
                                 "verify a motion", path=self.path)
        time_s = np.concatenate([[0.0], np.cumsum(steps)])
        return ServoStream(time_s, np.array(targets), len(self.targets),
                           self.start is not None, tuple(self.lookahead), tuple(self.gains))


def parse_servo_stream(text: str, source: str) -> ServoStream:
    """The servo stream of a program's text (``source`` names it in errors)."""
    if not text.strip():
        raise InputFileError("file is empty", path=source)
    builder = _StreamBuilder(source)
    for row, raw in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw)
        if line:
            builder.statement(line, row)
    return builder.stream()
