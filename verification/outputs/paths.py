"""Where outputs may be written: checked before any work, so a run never destroys an input
or fails at the end after printing its verdict.

An output is refused when it is a directory, its parent is missing or not a directory,
the place cannot be written, it is one of the inputs (after resolving links), or two
outputs name one file. Standard input (``-``) and the built-in names (``table1``,
``table2``) are not files and never clash.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from ctc.errors import InputFileError

STDIO_NAME = "-"


def _identity(path: str) -> tuple[str, tuple[int, int] | None]:
    """The resolved path and, when it exists, its (device, inode): two names of one file
    (a hard link, a symbolic link, ``./x`` and ``x``) have the same identity."""
    resolved = os.path.realpath(path)
    try:
        st = os.stat(resolved)
    except OSError:
        return resolved, None
    return resolved, (st.st_dev, st.st_ino)


def _same_file(a: str, b: str) -> bool:
    (path_a, inode_a), (path_b, inode_b) = _identity(a), _identity(b)
    if inode_a is not None and inode_b is not None:
        return inode_a == inode_b
    return path_a == path_b


def check_writable_place(path: str) -> None:
    """``path`` can be written as a file: not a directory, its parent an existing writable
    directory, an existing file writable."""
    target = Path(path)
    if target.is_dir():
        raise InputFileError("is a directory; give a file name for the output", path=path)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.exists():
        raise InputFileError("output directory does not exist", path=path)
    if not parent.is_dir():
        raise InputFileError(f"output directory {str(parent)!r} is not a directory",
                             path=path)
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputFileError("cannot write here (the directory is not writable)", path=path)
    if target.exists() and not os.access(target, os.W_OK):
        raise InputFileError("cannot write here (the file is not writable)", path=path)


def check_output_paths(outputs: Mapping[str, str | None],
                       inputs: Mapping[str, str | None]) -> None:
    """Every output (option name -> path) writable, none an input, none named twice."""
    given = {flag: path for flag, path in outputs.items() if path is not None}
    for path in given.values():
        check_writable_place(path)
    files = {flag: path for flag, path in inputs.items()
             if path is not None and path != STDIO_NAME and os.path.exists(path)}
    for flag, path in given.items():
        for source, source_path in files.items():
            if _same_file(path, source_path):
                raise InputFileError(f"{flag} would overwrite the {source} input; give "
                                     f"another output path", path=path)
    flags = list(given)
    for i, first in enumerate(flags):
        for second in flags[i + 1:]:
            if _same_file(given[first], given[second]):
                raise InputFileError(f"{first} and {second} name the same file",
                                     path=given[first])


__all__ = ["check_output_paths", "check_writable_place"]
