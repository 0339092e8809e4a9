"""Reading a trajectory file as text, once, with one message per way it can fail (missing,
a folder, not UTF-8 text, unreadable, empty) naming the file. ``-`` is standard input; a
pipe or FIFO is read once, so the format is detected from the text already read."""

from __future__ import annotations

from pathlib import Path

from ctc.core.files import read_text_file
from ctc.errors import InputFileError


def read_text(path: str | Path) -> str:
    """The text of ``path``; :class:`InputFileError` when it cannot be read or is empty."""
    text = read_text_file(path)
    if not text.strip():
        raise InputFileError("file is empty", path=str(path))
    return text
