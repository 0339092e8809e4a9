"""Files: outputs written whole or not at all, text read once with clear errors (``-`` is
standard input; pipes and FIFOs are read once), CSV rows, JSON values."""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

from ctc.errors import InputFileError


def _umask_mode() -> int:
    """The mode a plain open() would give a new file (0666 minus the umask)."""
    current = os.umask(0)
    os.umask(current)
    return 0o666 & ~current


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename.

    A reader never sees a half-written file, and a failure leaves any earlier file as it was.
    """
    # a lone surrogate (a name that was not UTF-8) goes back out as the byte it came from
    write_bytes_atomic(path, text.encode("utf-8", "surrogateescape"))


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Binary form of :func:`write_text_atomic`.

    A device or pipe (``/dev/stdout``, a FIFO) cannot be replaced by a rename: it is
    written directly. Any failure is an :class:`InputFileError` naming the path.
    """
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise InputFileError("output directory does not exist", path=str(target))
    if target.exists() and not target.is_file() and not target.is_dir():
        _write_stream(target, data)
        return
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    except OSError as exc:
        raise InputFileError(f"cannot write here ({exc.strerror})", path=str(target)) from exc
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.chmod(tmp, _umask_mode())  # mkstemp creates 0600; outputs are ordinary files
        os.replace(tmp, target)
    except OSError as exc:
        _remove(tmp)
        raise InputFileError(f"cannot write ({exc.strerror})", path=str(target)) from exc
    except BaseException:
        _remove(tmp)
        raise


def _remove(path: str) -> None:
    if os.path.exists(path):
        os.unlink(path)


def _write_stream(target: Path, data: bytes) -> None:
    try:
        with open(target, "wb") as handle:
            handle.write(data)
    except OSError as exc:
        raise InputFileError(f"cannot write ({exc.strerror})", path=str(target)) from exc


STDIN_NAME = "-"
# A decimal integer longer than this is beyond every float (1.8e308 has 309 digits).
MAX_INTEGER_DIGITS = 309


def read_bytes(path: str | Path) -> bytes:
    """Every byte of ``path``, read once (``-`` is standard input); errors name the file."""
    p = str(path)
    if p == STDIN_NAME:
        return sys.stdin.buffer.read()
    try:
        with open(path, "rb") as handle:  # one open: a pipe or FIFO can be read only once
            return handle.read()
    except FileNotFoundError:
        raise InputFileError("file not found", path=p) from None
    except IsADirectoryError:
        raise InputFileError("is a directory, not a file", path=p) from None
    except OSError as exc:
        raise InputFileError(f"cannot read ({exc.strerror})", path=p) from exc


def decode_text(data: bytes, path: str) -> str:
    """UTF-8 text of ``data``; a byte that is not UTF-8 names its row."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        row = data.count(b"\n", 0, exc.start) + 1
        raise InputFileError(f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                             f"{exc.start})", path=path, row=row) from None


def read_text_file(path: str | Path) -> str:
    """The UTF-8 text of ``path``, read once (see :func:`read_bytes`)."""
    return decode_text(read_bytes(path), str(path))


def _json_integer(text: str) -> int | float:
    if len(text.lstrip("-")) > MAX_INTEGER_DIGITS:
        raise ValueError(f"an integer of {len(text.lstrip('-'))} digits (more than "
                         f"{MAX_INTEGER_DIGITS}: beyond every float)")
    return int(text)


def parse_json_text(text: str, path: str) -> object:
    """The JSON value of ``text``; bad syntax, integers beyond every float and nesting
    deeper than the parser's recursion limit are :class:`InputFileError` naming the file."""
    try:
        return json.loads(text, parse_int=_json_integer)
    except json.JSONDecodeError as exc:
        raise InputFileError(f"invalid JSON: {exc.msg}", path=path, row=exc.lineno) from None
    except ValueError as exc:
        raise InputFileError(f"invalid JSON: {exc}", path=path) from None
    except RecursionError:
        raise InputFileError("JSON nested too deep to read (beyond the parser's recursion "
                             "limit)", path=path) from None


def iter_csv_rows(text: str, path: str, first_row: int = 1) -> Iterator[list[str]]:
    """The rows of CSV text one by one; malformed CSV (a lone carriage return inside a
    field, a NUL) is an :class:`InputFileError` naming the row."""
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        yield from reader
    except csv.Error as exc:
        raise InputFileError(f"malformed CSV ({exc})", path=path,
                             row=first_row + reader.line_num - 1) from None


def csv_rows(text: str, path: str, first_row: int = 1) -> list[list[str]]:
    """Every row of CSV text (see :func:`iter_csv_rows`)."""
    return list(iter_csv_rows(text, path, first_row))


def read_csv_rows(path: str | Path) -> list[list[str]]:
    """The non-blank rows of a CSV file; a missing, unreadable or empty file is an error."""
    p = str(path)
    text = read_text_file(path)
    rows = [row for row in csv_rows(text, p) if any(c.strip() for c in row)]
    if not rows:
        raise InputFileError("file is empty", path=p)
    return rows


def to_jsonable(value: object) -> object:
    """Plain JSON values: numpy to Python, non-finite floats to None, mappings to dicts,
    anything else to its string."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)
